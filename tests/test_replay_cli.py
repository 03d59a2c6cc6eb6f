"""trials, replay, report, and the database behind them."""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path

import jsonschema
import pytest

from asaf_bdi.plugins.replay_episode import replay
from asaf_bdi.cli import main
from asaf_bdi.database import SCHEMA_VERSION, Database, DatabaseError, default_path
from asaf_bdi.resources import shipped

SCHEMA = json.loads(shipped("schema", "trace.schema.json").read_text())
READING = {"$ref": "#/$defs/reading", "$defs": SCHEMA["$defs"]}
REPO = Path(__file__).resolve().parents[1]


def cli(capsys, *argv):
    code = main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


def readings(out: str) -> list:
    """The reading records of ``replay --json``; its last line is the summary."""
    lines = [json.loads(line) for line in out.splitlines()]
    assert set(lines[-1]) == {"summary"}
    assert lines[-1]["summary"]["readings"] == len(lines) - 1
    return lines[:-1]


def test_trials_lists_every_recorded_trial(capsys):
    code, out, _ = cli(capsys, "trials")
    assert code == 0
    assert "online-push-1" in out and "empathy-pm-down" in out and "mediator-up" in out
    assert "28 trials in" in out.splitlines()[-1]


def test_replay_online_push_1_json(capsys):
    code, out, _ = cli(capsys, "replay", "online-push-1", "--json")
    assert code == 0
    recs = readings(out)
    for r in recs:
        jsonschema.validate(r, READING)
    assert [r["seq"] for r in recs if r["predictions"]][0] == 4
    assert [r["seq"] for r in recs if r["warning"] == "future_pain"][0] == 7
    last = recs[-1]
    assert last["seq"] == 8 and last["warning"] == "next_pain"
    assert {"name": "body.set_stiffness", "args": ["RArm", 1.0], "status": "succeeded",
            "time": last["time"]} in last["actions"]
    assert last["mind_state"] == "constrained" and (last["cdv"], last["region"]) == (24, 1)
    assert recs[0]["cdv"] == 6  # the thesis's initial CDV for trial 1


def test_replay_pain_matrix_prints_its_values(capsys):
    code, out, _ = cli(capsys, "replay", "pm-push-up", "--model", "pain-matrix", "--json")
    recs = readings(out)
    assert code == 0 and recs[-1]["seq"] == 13
    assert recs[-1]["pain_matrix"]["consciousness_modifier"] == "standard"
    assert recs[3]["pain_matrix"]["painorg"] == pytest.approx(0.2661966, abs=1e-7)


def test_replay_with_another_booster(capsys):
    # the predicted advance primes the Matrix one reading before the thesis's constant
    code, out, _ = cli(capsys, "replay", "pm-push-up", "--model", "pain-matrix", "--booster",
                       "predicted_advance", "--json", "--no-db")
    recs = readings(out)
    for r in recs:
        jsonschema.validate(r, READING)
    assert code == 0 and recs[-1]["seq"] == 12 and recs[-1]["warning"] == "next_pain"
    assert recs[-1]["pain_matrix"]["booster"] == pytest.approx(1.68276 - 1.4772, abs=1e-9)
    code, _, err = cli(capsys, "replay", "online-push-1", "--booster", "0.1", "--no-db")
    assert code == 1 and "belongs to the Pain Matrix model" in err
    code, _, err = cli(capsys, "replay", "pm-push-up", "--model", "pain-matrix", "--booster",
                       "lots", "--no-db")
    assert code == 1 and "a number, predicted_advance or attended" in err


def test_no_halt_goes_on_and_the_text_table(capsys):
    code, out, _ = cli(capsys, "replay", "offline-push-1", "--no-halt")
    assert code == 0 and "Stop Now at seq 8 (next pain)" in out
    assert "  20 " in out  # all 20 readings
    code, out, _ = cli(capsys, "replay", "online-rest-1")
    assert "no Stop Now in 6 reading(s)" in out


def test_predictor_and_exteroceptive_options(capsys):
    code, out, _ = cli(capsys, "replay", "empathy-spd-up", "--exteroceptive", "--json",
                       "--predictor", "velocity")
    recs = readings(out)
    assert code == 0 and recs[0]["exteroceptive"] is True and recs[0]["proprioceptive"] is False
    for r in recs:
        jsonschema.validate(r, READING)


def test_replay_stores_the_run_and_report_writes_tables_and_plot(capsys, tmp_path):
    db = tmp_path / "r.sqlite"
    assert cli(capsys, "replay", "online-push-1", "--db", db)[0] == 0
    out = tmp_path / "rep"
    code, text, _ = cli(capsys, "report", "last", "--db", db, "--out", out)
    assert code == 0
    md = (out / "report.md").read_text()
    for title in ("Joint and prediction data", "Prediction error", "SPD activation",
                  "Robot Mind recommendation"):
        assert title in md
    assert "| 8 | 1.32695 |" in md and "stop_now(\"RElbowRoll\", next_pain)" in md
    assert (out / "report.png").exists() is False and (out / "joint_predictions.png").stat().st_size > 10_000
    assert "<table>" in (out / "report.html").read_text()


def test_prediction_error_is_printed_as_the_thesis_does(tmp_path):
    db = Database(tmp_path / "e.sqlite")
    res = replay("offline-push-1", db=db)
    from asaf_bdi.report import tables
    err = tables(db, db.run(str(res.run_id)))[1]
    # Table 6.14: 3.68% for the prediction 0.54154 against the reading 0.57836
    assert err.rows[0][1] == "3.68%"


def test_report_summary_gives_the_internal_states_over_the_thesiss_spd_trials(capsys, tmp_path):
    """`asaf-bdi report --summary`: one row for each of the thesis's 20 SPD trials, replayed;
    its Stop Now is the golden tests' and the thesis's halting reading stands beside it
    (one reading later in offline pushes 1 and 2, docs/rules.md section 6)."""
    import yaml
    golden = yaml.safe_load((Path(__file__).parent / "golden.yaml").read_text())
    code, out, _ = cli(capsys, "report", "--summary", "--out", tmp_path)
    assert code == 0 and (tmp_path / "summary.md").read_text() in out
    rows = [line.split(" | ") for line in out.splitlines() if line.startswith("| o")]
    assert len(rows) == 20
    by_trial = {r[0][2:]: r for r in rows}
    for trial, exp in golden.items():
        if trial not in by_trial:
            continue
        stop, thesis = by_trial[trial][4], by_trial[trial][5]
        assert stop.split(" ")[0] == (str(exp["stop"]) if exp["stop"] else "none")
        later = {"offline-push-1": 1, "offline-push-2": 1}.get(trial, 0)
        assert thesis == (str(exp["stop"] + later) if exp["stop"] else "none")
    assert by_trial["offline-push-1"][8] == "PP 1.0 slight"
    assert cli(capsys, "report", "3", "--summary")[0] == 1


@pytest.mark.parametrize("content, needle", [
    ("", "the file is empty"),
    ("seq,time_s\n1,0\n", "missing column(s) value_rad"),
    ("seq,time_s,value_rad\n1,0,zero\n", ":2: value_rad 'zero' is not a number"),
    ("seq,time_s,value_rad\n1,0,0.1\n1,0.5,0.1\n", ":3: seq 1 repeats seq 1"),
    ("seq,time_s,value_rad\n3,0,0.1\n2,0.5,0.1\n", ":3: seq 2 goes back from seq 3"),
])
def test_malformed_csv_is_refused_and_nothing_stored_is_lost(tmp_path, capsys, content, needle):
    db = tmp_path / "keep.sqlite"
    cli(capsys, "replay", "online-push-1", "--db", db)
    before = sqlite3.connect(db).execute("SELECT count(*) FROM beliefs").fetchone()[0]
    bad = tmp_path / "bad.csv"
    bad.write_text(content)
    code, _, err = cli(capsys, "replay", bad, "--db", db)
    assert code == 1 and needle in err and "Traceback" not in err
    con = sqlite3.connect(db)
    assert con.execute("SELECT count(*) FROM beliefs").fetchone()[0] == before
    assert con.execute("SELECT count(*) FROM runs").fetchone()[0] == 1


def test_nan_inside_a_trial_is_a_special_belief(tmp_path, capsys):
    f = tmp_path / "nan.csv"
    f.write_text("seq,time_s,value_rad\n1,0,0.1\n2,0.52,NaN\n3,1.04,0.2\n")
    code, out, _ = cli(capsys, "replay", f, "--json", "--no-db")
    recs = readings(out)
    assert code == 0 and recs[1]["belief"] == "special" and recs[1]["value"] is None
    assert recs[1]["pain"] == [{"class": "SMP", "code": "3.1", "level": "slight"}]


def test_unknown_trial_and_model_mismatch_are_user_errors(capsys):
    code, _, err = cli(capsys, "replay", "online-push-9")
    assert code == 1 and "no trial 'online-push-9'" in err
    code, _, err = cli(capsys, "replay", "online-push-1", "--model", "pain-matrix",
                       "--plan", shipped("plans", "spd.plan"))
    assert code == 1 and "declares `param model = spd;`" in err


def test_a_run_killed_mid_way_keeps_its_completed_readings(tmp_path):
    db = Database(tmp_path / "k.sqlite")

    def kill(rec):
        if rec["seq"] == 5:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        replay("offline-push-5", db=db, on_record=kill)
    db.close()
    again = Database(tmp_path / "k.sqlite")
    run = again.run("last")
    assert run["status"] == "interrupted"
    assert [b["seq"] for b in again.rows("beliefs", run["id"])] == [1, 2, 3, 4, 5]
    assert len(again.rows("predictions", run["id"])) == 2 * 4


def test_database_schema_wal_and_location(tmp_path, monkeypatch):
    db = Database(tmp_path / "s.sqlite")
    assert db.version == SCHEMA_VERSION
    assert db.conn.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    assert len(db.trials()) == 28
    assert db.conn.execute("SELECT count(*) FROM faulty_regions WHERE model='spd' AND "
                           "joint='RElbowRoll'").fetchone()[0] == 1
    db.conn.execute(f"PRAGMA user_version = {SCHEMA_VERSION + 1}")
    db.close()
    with pytest.raises(DatabaseError, match="newer than this asaf-bdi"):
        Database(tmp_path / "s.sqlite")
    monkeypatch.setenv("ASAF_BDI_DB", str(tmp_path / "env.sqlite"))
    assert default_path() == tmp_path / "env.sqlite"
    monkeypatch.delenv("ASAF_BDI_DB")
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "xdg"))
    assert default_path() == tmp_path / "xdg" / "asaf-bdi" / "asaf.sqlite"


def test_a_new_pain_response_in_a_plan_file_alone(tmp_path, capsys):
    f = tmp_path / "broken_sensor.csv"
    f.write_text("seq,time_s,value_rad\n1,0,0.1\n2,0.52,0.2\n3,1.04,nan\n4,1.56,\n5,2.08,nan\n"
                 "6,2.6,nan\n")
    code, out, _ = cli(capsys, "replay", f, "--plan", REPO / "plans/examples/smp_maintenance.plan",
                       "--json", "--no-db")
    recs = readings(out)
    assert code == 0
    fired = [r for r in recs if r["actions"]]
    assert [r["seq"] for r in fired] == [5]  # the third special reading in a row: SMP 3.2
    assert fired[0]["pain"] == [{"class": "SMP", "code": "3.2", "level": "moderate"}]
    assert [a["name"] for a in fired[0]["actions"]] == ["mind.alert", "body.set_stiffness"]
    assert fired[0]["actions"][1]["args"] == ["RArm", 0.0]


def test_a_version_1_database_is_migrated(tmp_path):
    from asaf_bdi.database import MIGRATIONS
    path = tmp_path / "old.sqlite"
    con = sqlite3.connect(path)
    con.executescript("BEGIN;" + MIGRATIONS[1] + "PRAGMA user_version = 1; COMMIT;")
    con.close()
    db = Database(path)
    assert db.version == SCHEMA_VERSION >= 2
    db.store_calibration("camera", {"rms_rad": 0.001})
    assert db.calibration("camera") == {"rms_rad": 0.001}


def test_a_version_4_database_keeps_its_readings_and_takes_several_joints(tmp_path):
    from asaf_bdi.database import MIGRATIONS
    path = tmp_path / "v4.sqlite"
    con = sqlite3.connect(path)
    con.executescript("BEGIN;" + "".join(MIGRATIONS[v] for v in (1, 2, 3, 4)) +
                      "PRAGMA user_version = 4; COMMIT;")
    con.execute("INSERT INTO runs (id, started, source, model, predictor, joint, plan, seed, "
                "exteroceptive, status) VALUES (1, 0, 'x', 'spd', 'asaf', 'RElbowRoll', 'p', 0, "
                "0, 'completed')")
    con.execute("INSERT INTO beliefs VALUES (1, 1, 'RElbowRoll', 0.0, 0.5, 'current', NULL, 0)")
    con.execute("INSERT INTO predictions VALUES (1, 1, 1, 0.6, 0.5, 1, 'none')")
    con.execute("INSERT INTO recommendations VALUES (1, 1, 'none', NULL, 'unconstrained', 5, 1, "
                "NULL, NULL, NULL, NULL, 0)")
    con.execute("INSERT INTO actions VALUES (1, 1, 3, 1, 'mind.alert', '[]', 'succeeded', NULL)")
    con.commit()
    con.close()
    db = Database(path)
    assert db.version == SCHEMA_VERSION >= 5
    assert db.rows("predictions", 1)[0]["joint"] == "RElbowRoll"
    assert db.rows("recommendations", 1)[0]["cdv"] == 5
    assert db.rows("actions", 1, joint="RElbowRoll")[0]["name"] == "mind.alert"
    rec = {"seq": 1, "joint": "RShoulderPitch", "time": 0.0, "value": 0.1, "belief": "current",
           "predictions": [], "pain": [], "warning": "none", "mind_state": "unconstrained",
           "cdv": 5, "region": 1}
    db.record(1, rec, [])  # the same seq, another joint
    assert db.joints(1) == ["RElbowRoll", "RShoulderPitch"]
    assert db.readings(1, "RShoulderPitch") == (1, 1)
    assert db.conn.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
