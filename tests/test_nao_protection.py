"""Protection on the simulated NAO: the defaults keep the elbow out of its faulty region,
alerts are paced, faults are injected and classified, and the run says what happened
(headless, seconds)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

pytest.importorskip("pybullet")

from asaf_nao.faults import FAULTS  # noqa: E402
from asaf_nao.scenario import Context, Episode, run_episode  # noqa: E402

from conftest import cli  # noqa: E402


@pytest.fixture(scope="module")
def ctx():
    c = Context()
    yield c
    c.close()


@pytest.mark.parametrize("model", ["spd", "pain_matrix"])
def test_the_defaults_keep_the_elbow_out_for_seeds_0_to_19(ctx, model):
    entered, alerts = [], []
    for seed in range(20):
        s = run_episode(Episode(seed=seed, model=model), ctx).summary
        assert s["profile"] == "protective" and s["sampling_s"] == 0.01
        if s["entered_faulty_region"]:
            entered.append(seed)
        alerts.append(s["alerts"])
        assert s["unhandled_failures"] == 0
    assert entered == []
    assert max(alerts) <= 2, "one warning and one Stop now at most, per push"


def test_the_thesis_profile_samples_at_0_52_s_and_lets_seed_7_in(ctx):
    s = run_episode(Episode(seed=7, profile="thesis"), ctx).summary
    assert s["profile"] == "thesis" and s["sampling_s"] == 0.52
    assert s["entered_faulty_region"]  # the thesis's mind, as the issue found it


def test_a_benign_push_stops_well_inside_the_safe_range(ctx):
    for seed in range(6):
        s = run_episode(Episode(scenario="benign-push", seed=seed, mind=False), ctx).summary
        assert s["push"]["target_rad"] is not None
        assert s["peak_elbow_rad"] < s["push"]["target_rad"] + 0.05 < 1.4
        assert s["person_let_go_s"] is not None


@pytest.mark.parametrize("fault", [f for f in FAULTS if f != "blip"])
def test_every_injected_fault_is_classified(ctx, fault):
    for seed in range(3):
        ep = Episode(seed=seed, fault=fault, fault_at_s=1.6, noise_std=0.002)
        s = run_episode(ep, ctx).summary
        assert s["fault"] == fault and s["fault_at_s"] == 1.6
        assert s["smp"], f"seed {seed}: {fault} not classified"
        first = min(s["smp"].values())
        assert first >= 1.6
        if fault in ("nan", "stuck", "noise"):
            assert "damaged" in s["smp"]
        if fault in ("spike", "dropout"):
            assert list(s["smp"]) == ["temporary"]


def test_a_blip_the_joint_could_have_made_is_not_special(ctx):
    """The blip (one reading 0.045 rad high) passes the special check: only the Pain
    Matrix's counter-feedback can tell it (tests/test_pain_matrix.py)."""
    for seed in range(3):
        s = run_episode(Episode(seed=seed, fault="blip", fault_at_s=1.6, noise_std=0.002),
                        ctx).summary
        assert s["smp"] == {} and s["special_readings"] == 0
        assert not s["entered_faulty_region"]


def test_a_stuck_sensor_during_a_push_is_diagnosed_within_half_a_second(ctx):
    for seed in range(5):
        onset = run_episode(Episode(seed=seed, mind=False), ctx).summary["push_start_s"]
        at = round(onset + 0.3, 2)
        s = run_episode(Episode(seed=seed, fault="stuck", fault_at_s=at), ctx).summary
        assert s["smp"]["damaged"] - at <= 0.5
        assert not s["entered_faulty_region"]  # the blind joint is held (sensor_guard.plan)


def test_the_stuck_check_needs_the_joint_to_move(ctx):
    s = run_episode(Episode(scenario="rest", fault="stuck", fault_at_s=0.5), ctx).summary
    assert s["smp"] == {}  # an arm at rest reads the same value: nothing is wrong


def test_actions_completing_between_readings_are_reported_where_they_completed(ctx):
    out = run_episode(Episode(seed=7, model="pain_matrix", period_s=0.52,
                              profile="protective"), ctx)
    completed = [(r["seq"], r["time"], c) for r in out.records for c in r.get("completed", ())]
    assert completed, "the stiffness handle completes after the reading that sent it"
    seq, rec_time, c = completed[0]
    assert c["name"] == "body.set_stiffness" and c["status"] == "succeeded"
    sent = next(a for r in out.records for a in r["actions"]
                if a["name"] == "body.set_stiffness")
    assert sent["status"] == "pending" and sent["time"] < c["time"] <= rec_time
    assert out.summary["stiffened_s"] == c["time"]


def test_the_summary_says_tried_when_stiffening_failed(tmp_path, capsys):
    plan = tmp_path / "nolimb.plan"
    plan.write_text('plan arm_resist(J) { body.set_stiffness("RTail", 1.0); }\n'
                    'include "asaf:spd.plan";\n')
    code, out, err = cli(capsys, "run", plan, "--seed", "7", "--no-db", "--out", tmp_path)
    assert code == 0
    assert "arm stiffened" not in out
    assert "the arm was never stiffened: no joint or chain 'RTail'" in out
    assert err.splitlines()[0].startswith(f"{plan}:1:22: unhandled failure of stop_now(")
    code, out, err = cli(capsys, "run", plan, "--seed", "7", "--no-db", "--out", tmp_path,
                         "--json", "--strict")
    assert code == 3
    summary = json.loads(out.splitlines()[-1])
    assert summary["stiffened_s"] is None and summary["stiffen_error"].startswith("no joint")
    # Stop Now is adopted again as the warning changes, and fails each time: reported once
    assert summary["unhandled_failures"] >= 2 and summary["profile"] == "custom"
    assert err.splitlines()[-1].endswith(
        f"... and {summary['unhandled_failures'] - 1} more like it [action_failed]")


def test_run_prints_its_profile_and_what_happened(tmp_path, capsys):
    code, out, _ = cli(capsys, "run", "--seed", "7", "--no-db", "--out", tmp_path)
    assert code == 0
    head = out.splitlines()[0]
    assert "profile protective (" in head and "protective_spd.plan" in head
    assert "sampling 0.01 s" in head
    assert "stayed out of the faulty region" in out and "arm stiffened at" in out
    code, out, _ = cli(capsys, "run", "--seed", "7", "--no-db", "--out", tmp_path,
                       "--profile", "thesis")
    assert "profile thesis (" in out and "sampling 0.52 s" in out
    assert "ENTERED the faulty region" in out


def test_run_with_a_fault_prints_the_diagnosis(tmp_path, capsys):
    code, out, _ = cli(capsys, "run", "--seed", "3", "--no-db", "--out", tmp_path,
                       "--fault", "nan", "--fault-at", "1.6")
    assert code == 0
    assert "fault nan at 1.6 s" in out.splitlines()[0]
    assert "the elbow sensor was diagnosed: temporary at 1.60 s, damaged at 1.62 s" in out


def test_bench_safety_and_faults_report_their_rows(tmp_path, capsys):
    code, out, _ = cli(capsys, "bench", "safety", "--episodes", "2", "--model", "spd",
                       "--margins", "0", "--out", tmp_path)
    assert code == 0
    rows = json.loads((tmp_path / "safety.json").read_text())
    kinds = {(r["sampling_s"], r["profile"]) for r in rows["rows"]}
    assert kinds == {(p, prof) for p in (0.52, 0.01) for prof in (None, "thesis", "protective")}
    assert all(r["benign"] == 2 and r["rests"] == 2 for r in rows["rows"])
    assert len(rows["margin_curve"]) == 2 and (tmp_path / "reflex_margin.png").exists()
    assert "| 0.01 s | protective | spd |" in out
    code, out, _ = cli(capsys, "bench", "faults", "--episodes", "1", "--model", "spd",
                       "--out", tmp_path)
    assert code == 0
    faults = json.loads((tmp_path / "faults.json").read_text())
    assert [r["fault"] for r in faults["sensor"]] == list(FAULTS)
    assert all(r["crashes"] == 0 and r["classified"] == (r["fault"] != "blip")
               for r in faults["sensor"])
    assert [r["link_fault"] for r in faults["link"]] == ["freeze", "drop", "reboot",
                                                          "drop-through"]
    assert all(r["crashes"] == 0 and r["episodes"] == 1 and r["protectable_entered"] == 0
               for r in faults["link"])
    assert "| spd | drop-through | 1 |" in out
    assert Path(tmp_path / "faults.md").exists()
