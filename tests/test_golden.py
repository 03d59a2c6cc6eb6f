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
BOOKKEEPING = ("mind.hold", "mind.reassess")  # the mind's, not the Intention Engine's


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
        names = [a["name"] for a in records[-1]["actions"] if a["name"] not in BOOKKEEPING]
        assert names == ["mind.constrain", "mind.alert", "body.set_stiffness"]  # Arm Resist
        # Sec. 4.1.3: the constraint a Future Pain recommended was held, not acted on, and
        # the reading that stops upholds it (Tables 6.35-6.36, 6.64-6.65)
        first = exp["first_future_pain"]
        if first is None:
            assert not any(r.get("reassessment") for r in records)
        else:
            assert [(n["held"], n["warning"]) for n in by_seq[first]["reassessment"]] == \
                [("constrained", "future_pain")]
            assert by_seq[first]["mind_state"] == "unconstrained"
            assert [(n["reassessed"], n["by"]) for n in records[-1]["reassessment"]] == \
                [("upheld", records[-1]["warning"])]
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


# the readings of the offline pushes whose Std D(σ) (Tables 6.14-6.18) the thesis's own
# definition, as docs/rules.md derives it, gives to its rounding; the others differ
STD_AGREES = {1: [5, 6, 7, 8, 9], 2: [7, 8, 11], 3: [6, 7, 8], 4: [6, 7, 8, 9, 10],
              5: [5, 6, 7, 8, 9, 10, 11, 12, 13, 14]}


@pytest.mark.parametrize("trial", [1, 2, 3, 4, 5])
def test_the_report_gives_the_offline_pushes_interval_joint_data_and_std_d(tmp_path, trial):
    """Interval Joint Data and Time (Tables 6.12-6.13) as the thesis prints it, every row;
    Std D(σ), the sample standard deviation of a reading's signed prediction errors in
    radians with its own cycle's 0, beside Tables 6.14-6.18: equal to the printed value on
    the readings docs/rules.md lists (26 of 34), and on no other."""
    from asaf_bdi.report import tables
    db = Database(tmp_path / "s.sqlite")
    result = replay(f"offline-push-{trial}", halt=False, db=db)
    by_title = {t.title: t for t in tables(db, db.run(str(result.run_id)))}
    joint = by_title["Interval joint data and time"]
    assert joint.header[3].startswith(f"thesis, Table 6.1{2 if trial <= 3 else 3}")
    assert len(joint.rows) == 19 and all(r[1:3] == r[3:5] for r in joint.rows)
    errors = by_title["Prediction error and predicted-time deviation by reading"]
    i = errors.header.index("Std D(σ)")
    assert errors.header[i + 1] == f"thesis, Table 6.{13 + trial}"
    printed = [r for r in errors.rows if r[i + 1] != ""]
    assert [r[0] for r in printed if r[i] == r[i + 1]] == STD_AGREES[trial]
    assert len(printed) - len(STD_AGREES[trial]) == {1: 1, 2: 3, 3: 3, 4: 0, 5: 1}[trial]
    db.close()
