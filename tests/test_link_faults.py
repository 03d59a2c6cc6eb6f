"""Link faults in the simulated NAO (robots/nao/faults.py, LinkFault): the link between the
mind and the robot freezes, drops or reboots, as the NAOqi backend meets it, and the
protective mind conditions its protection on what the robot reports it did."""

from __future__ import annotations

import json

import pytest

pytest.importorskip("pybullet")

from asaf_nao.faults import BACKOFF_S, CALL_TIMEOUT_S, MISSING, OK, SKIPPED, LinkFault  # noqa: E402
from asaf_nao.scenario import Context, Episode, run_episode  # noqa: E402

from asaf_bdi.cli import main  # noqa: E402


def _samples(fault: LinkFault, until: float, period: float = 0.01) -> list:
    return [(round(k * period, 6), fault.sample(round(k * period, 6)))
            for k in range(1, int(until / period) + 1)]


def test_a_drop_is_lost_at_once_and_back_on_the_reconnection_schedule():
    f = LinkFault("drop", 1.0, 0.5)
    got = dict(_samples(f, 2.0))
    assert got[0.99] == OK and got[1.0] == MISSING and f.lost_s == 1.0
    t, attempt = 1.0, 0  # the backend's waits: the first try at or after 1.5 s succeeds
    while t < 1.5 - 1e-9:
        t += BACKOFF_S[min(attempt, len(BACKOFF_S) - 1)]
        attempt += 1
    assert f.back_s == pytest.approx(t) and 1.5 <= f.back_s <= 1.5 + max(BACKOFF_S)
    assert all(s == MISSING for k, s in got.items() if 1.0 <= k < f.back_s - 1e-9)
    assert all(s == OK for k, s in got.items() if k >= f.back_s + 1e-9)
    assert not f.link_up(1.2) and not f.link_up(1.5 + 1e-4) and f.link_up(f.back_s + 1e-3)


def test_a_short_freeze_is_only_late_and_a_long_one_loses_the_link():
    short = LinkFault("freeze", 1.0, CALL_TIMEOUT_S - 0.1)
    got = _samples(short, 2.0)
    assert short.lost_s is None and MISSING not in {s for _, s in got}
    assert {t for t, s in got if s == SKIPPED} == {t for t, _ in got if 1.0 <= t < 1.4 - 1e-9}
    long = LinkFault("freeze", 1.0, 1.0)
    got = dict(_samples(long, 3.0))
    assert long.lost_s == pytest.approx(1.0 + CALL_TIMEOUT_S)  # the read timed out
    assert got[1.2] == SKIPPED and got[1.6] == MISSING
    assert long.back_s == pytest.approx(2.0)  # a hung reconnection completes as it thaws
    assert got[2.01] == OK


def test_link_faults_are_refused_with_a_reason():
    with pytest.raises(ValueError, match="unknown link fault 'unplug'"):
        LinkFault("unplug", 1.0, 1.0)
    with pytest.raises(ValueError, match="lasts more than 0 s"):
        LinkFault("drop", 1.0, 0.0)
    with pytest.raises(ValueError, match="starts at 0 s or later"):
        LinkFault("drop", float("nan"), 1.0)


@pytest.fixture(scope="module")
def ctx():
    c = Context()
    yield c
    c.close()


@pytest.mark.parametrize("kind", ["freeze", "drop", "reboot"])
def test_a_one_second_outage_as_the_push_begins_does_not_let_the_elbow_in(ctx, kind):
    """The outage of the safety finding: at 1.3 s for 1 s. The stiffening decided while
    the link is down fails; it is applied again once the link is back."""
    out = run_episode(Episode(seed=0, link_fault=kind, link_fault_at_s=1.3, link_fault_s=1.0),
                      ctx)
    s = out.summary
    back = s["link_fault"]["back_s"]
    assert s["link_fault"]["lost_s"] is not None and back is not None
    assert s["stiffen_failures"] >= 1 and s["stiffen_error"] is None
    assert s["stiffened_s"] >= back  # the stiffening that held came after the link
    assert not s["entered_faulty_region"], s["peak_elbow_rad"]
    said_after = [a for r in out.records for a in r["alerts"] if a["time"] >= back]
    assert any(a["level"] == "stop_now" for a in said_after)  # said again when it is heard


def test_a_reboot_after_the_arm_was_stiffened_is_stiffened_again(ctx):
    base = run_episode(Episode(seed=0), ctx).summary
    at = base["stiffened_s"] + 0.02
    out = run_episode(Episode(seed=0, link_fault="reboot", link_fault_at_s=at,
                              link_fault_s=0.3), ctx)
    s = out.summary
    assert s["stiffened_s"] == base["stiffened_s"]
    assert s["last_stiffened_s"] >= s["link_fault"]["back_s"]  # the motors came back limp


def test_a_stiffening_fails_only_while_the_link_is_down_and_is_tried_again_after(ctx):
    """The mind's stiffness is what the robot reports: the stiffening that failed while
    the link was down left it compliant, so the mind, constrained all along, stiffens
    again at the first reading after the link is back."""
    out = run_episode(Episode(seed=0, link_fault="drop", link_fault_at_s=1.3,
                              link_fault_s=1.0), ctx)
    lost, back = out.summary["link_fault"]["lost_s"], out.summary["link_fault"]["back_s"]
    sent = [(r["time"], a) for r in out.records for a in r["actions"]
            if a["name"] == "body.set_stiffness"]
    failed = [a for t, a in sent if a["status"] == "failed"]
    assert failed and all(lost <= a["time"] < back for a in failed)
    assert all(a["error"] == "the link to the NAO is down" for a in failed)
    # constrained once the sensor guard diagnosed the missing readings (SMP 3.2)
    assert all(r["mind_state"] == "constrained" for r in out.records
               if lost + 0.05 < r["time"] < back)
    again = [t for t, a in sent if a["status"] == "pending" and t >= back]
    assert again and again[0] <= back + 0.02


def test_a_link_down_through_the_whole_approach_says_so_and_cannot_protect(ctx):
    out = run_episode(Episode(seed=0, link_fault="drop", link_fault_at_s=0.5, link_fault_s=5.0),
                      ctx)
    s = out.summary
    assert s["entered_faulty_region"] and s["stiffened_s"] is None
    assert s["stiffen_error"] == "the link to the NAO is down"
    levels = {a["level"] for r in out.records for a in r["alerts"]}
    assert {"stop_now", "no_resist"} <= levels  # what the mind said, though nobody heard it


def test_run_prints_the_outage_and_refuses_link_options_without_a_fault(tmp_path, capsys):
    code = main(["run", "--no-db", "--out", str(tmp_path), "--link-fault", "drop"])
    out = capsys.readouterr().out
    assert code == 0
    assert "link fault drop at 1.3 s for 1 s" in out
    assert "the robot stopped answering at 1.30 s (drop); the link was lost at 1.30 s" in out
    assert "stiffening(s) failed, the first: the link to the NAO is down" in out
    assert "stayed out of the faulty region" in out
    code = main(["run", "--no-db", "--out", str(tmp_path), "--link-fault", "drop", "--json"])
    s = json.loads(capsys.readouterr().out.splitlines()[-1])
    assert code == 0 and s["link_fault"]["kind"] == "drop" and s["stiffen_failures"] >= 1
    assert main(["run", "--no-db", "--link-fault-at", "2"]) == 1
    assert "--link-fault-at and --link-fault-for need --link-fault" in capsys.readouterr().err


def test_bench_faults_link_rows_enter_never_where_the_link_was_back_in_time():
    from asaf_nao.bench import link_faults
    rows = link_faults(episodes=8, seed=0, model="spd", as_json=True,
                       stream=open("/dev/null", "w"))
    by = {r["link_fault"]: r for r in rows}
    assert set(by) == {"freeze", "drop", "reboot", "drop-through"}
    for kind in ("freeze", "drop", "reboot"):
        assert by[kind]["crashes"] == 0 and by[kind]["protectable"] >= 1
        assert by[kind]["protectable_entered"] == 0, by[kind]
    through = by["drop-through"]
    assert through["protectable"] == 0 and through["impossible_entered"] == 8
    assert through["impossible_alerts"].get("stop_now", 0) >= 8
