"""Every trial in golden.yaml comes out as docs/rules.md says, from the data in the repo:
prediction start, every prediction, first Future Pain, the Stop Now reading and warning,
and the Pain Matrix values. The rules are implemented; nothing here is read back."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from asaf_bdi.plugins.replay_episode import replay
from asaf_bdi.database import Database

GOLDEN = yaml.safe_load((Path(__file__).parent / "golden.yaml").read_text())
TOL = 1e-5


def run(trial_id, exp, db=None):
    return replay(trial_id, model=exp["model"], joint=exp["joint"],
                  exteroceptive=trial_id.startswith("empathy"), db=db).records


@pytest.mark.parametrize("trial_id", sorted(GOLDEN))
def test_trial_reproduces_the_thesis(trial_id):
    exp = GOLDEN[trial_id]
    records = run(trial_id, exp)
    by_seq = {r["seq"]: r for r in records}
    predicted = [r["seq"] for r in records if r["predictions"]]
    assert predicted[0] == exp["prediction_start"]
    assert predicted == sorted(exp["predictions"]), "predictions at exactly these readings"
    for seq, want in exp["predictions"].items():
        got = [p["value"] for p in by_seq[seq]["predictions"]]
        assert got == pytest.approx(want, abs=TOL), f"seq {seq}"
    future = [r["seq"] for r in records if r["warning"] == "future_pain"]
    assert (future[0] if future else None) == exp["first_future_pain"]
    stops = [r["seq"] for r in records if r["stop_now"]]
    assert (stops[0] if stops else None) == exp["stop"]
    if exp["stop"] is not None:
        assert records[-1]["seq"] == exp["stop"], "the replay halts after Stop Now"
        if exp.get("stop_warning"):
            assert records[-1]["warning"] == exp["stop_warning"]
        names = [a["name"] for a in records[-1]["actions"]]
        assert names == ["mind.constrain", "mind.alert", "body.set_stiffness"]  # Arm Resist
        assert records[-1]["mind_state"] == "constrained" and records[-1]["region"] == 1
    for seq, want in (exp.get("pain_matrix") or {}).items():
        pm = by_seq[seq]["pain_matrix"]
        assert pm["painorg"] == pytest.approx(want["painorg"], abs=TOL)
        assert pm["sigdist"] == pytest.approx(want["sigdist"], abs=TOL)
        assert pm["consciousness_modifier"] == want["cm"]
        danger = [None if p["danger"] == "none" else p["danger"]
                  for p in by_seq[seq]["predictions"]]
        assert danger == want["danger"], f"seq {seq}"


def test_the_database_copy_of_the_trials_gives_the_same_records(tmp_path):
    db = Database(tmp_path / "g.sqlite")
    for trial_id in ("online-push-1", "pm-push-up", "empathy-spd-down"):
        exp = GOLDEN[trial_id]
        assert run(trial_id, exp, db) == run(trial_id, exp)


@pytest.mark.parametrize("trial_id, booster", [("pm-push-up", 0.000856642),
                                               ("pm-rest", 0.001029),
                                               ("empathy-pm-up", 0.000343),
                                               ("empathy-pm-down", 0.000343)])
def test_each_pain_matrix_trial_replays_with_the_booster_the_thesis_printed_for_it(
        trial_id, booster):
    result = replay(trial_id, halt=False, exteroceptive=trial_id.startswith("empathy"))
    def boosts(res):  # of the readings the Pain Matrix assessed (not its idle ones)
        return [r["pain_matrix"]["booster"] for r in res.records
                if r.get("pain_matrix") and r["pain_matrix"]["painorg"] is not None]
    if trial_id == "empathy-pm-down":  # its projections are special: nothing is reasoned
        assert boosts(result) == []
        return
    assert boosts(result) and set(boosts(result)) == {booster}
    own = replay(trial_id, halt=False, booster="0.0005",
                 exteroceptive=trial_id.startswith("empathy"))
    assert set(boosts(own)) == {0.0005}


def test_the_report_lays_out_the_thesiss_timing_measures_beside_its_own_figures(tmp_path):
    """Table 6.10's interval times and Table 6.11's deviation of predicted times, measured
    from the replay of offline rest trial 1, next to what the thesis printed."""
    from asaf_bdi.report import tables
    db = Database(tmp_path / "t.sqlite")
    result = replay("offline-rest-1", halt=False, db=db)
    run = db.run(str(result.run_id))
    by_title = {t.title: t for t in tables(db, run)}
    intervals = by_title["Interval time"]
    assert intervals.header == ["N", "Interval time (s)", "thesis, Table 6.10"]
    assert all(row[1] == row[2] for row in intervals.rows)  # every interval, and the average
    assert intervals.rows[-1] == ["Average", "0.56", "0.56"]
    deviation = by_title["Prediction error and predicted-time deviation by reading"]
    ours = {row[0]: (row[-2], row[-1]) for row in deviation.rows}
    assert all(ours[n][0] == ours[n][1] for n in range(5, 12))  # 0.02 0.03 0.05 0.05 0.01 ...
    assert [ours[n][1] for n in range(5, 12)] == ["0.02", "0.03", "0.05", "0.05", "0.01",
                                                  "0.01", "0.02"]
    db.close()
