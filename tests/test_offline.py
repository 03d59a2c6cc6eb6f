"""The offline pipeline (Sec. 5.2.1): record an interaction without the mind, then replay
it into the mind from the database; every run keeps the plans it ran with."""

from __future__ import annotations

import json

import pytest

from asaf_bdi.database import Database

from conftest import cli


def _last_json(out: str) -> dict:
    return json.loads(out.strip().splitlines()[-1])


def test_a_replay_stores_its_plan_library_and_replay_plan_of_reruns_it(tmp_path, capsys):
    db = tmp_path / "lib.sqlite"
    code, out, _ = cli(capsys, "replay", "online-push-1", "--db", db, "--json")
    first = _last_json(out)["summary"]
    store = Database(db)
    library = store.plan_library(first["run_id"])
    files = [f for f, _, _ in library["files"]]
    assert files[0].endswith("spd.plan") and any(f.endswith("responses.plan") for f in files)
    assert all(len(h) == 64 for _, h, _ in library["files"])
    pairs = [p for p, _, _ in library["pairs"]]
    for pair in ("on +warning(J, future_pain, I) => alert_future(J, I)",
                 "on +warning(J, W, _) if W == next_pain or W == in_pain => stop_now(J, W)",
                 "on +warning(J, _, _) if held(J, _, _, _) => reassess_first(J)"):
        assert pair in pairs
    store.close()
    code, out, _ = cli(capsys, "replay", "online-push-1", "--db", db, "--json",
                       "--plan-of", first["run_id"])
    again = _last_json(out)["summary"]
    assert code == 0 and again["stop_seq"] == first["stop_seq"] == 8  # golden.yaml
    store = Database(db)
    assert store.plan_library(again["run_id"])["sha256"] == library["sha256"]
    store.close()
    code, out, _ = cli(capsys, "report", again["run_id"], "--db", db, "--out", tmp_path / "r")
    report = (tmp_path / "r" / "report.md").read_text()
    assert "## Plan library and event-goal pairs" in report
    assert f"--plan-of {again['run_id']}" in report


def test_replay_run_n_feeds_a_stored_runs_readings_again(tmp_path, capsys):
    db = tmp_path / "again.sqlite"
    code, out, _ = cli(capsys, "replay", "online-push-3", "--db", db, "--json", "--no-halt")
    first = [json.loads(line) for line in out.strip().splitlines()]
    run_id = first[-1]["summary"]["run_id"]
    code, out, _ = cli(capsys, "replay", f"run:{run_id}", "--db", db, "--json", "--no-halt",
                       "--cdv", "138")
    second = [json.loads(line) for line in out.strip().splitlines()]
    keep = ("seq", "value", "warning", "pain", "stop_now", "predictions")
    assert [{k: r[k] for k in keep} for r in second[:-1]] == \
        [{k: r[k] for k in keep} for r in first[:-1]]
    assert second[-1]["summary"]["source"] == f"run:{run_id}"
    code, _, err = cli(capsys, "replay", "run:99", "--db", db)
    assert code == 1 and "no run '99'" in err
    code, _, err = cli(capsys, "replay", "online-push-3", "--db", db, "--plan-of", "99")
    assert code == 1 and "no run '99'" in err


def test_plan_of_a_run_without_a_library_is_a_message(tmp_path, capsys):
    db = tmp_path / "old.sqlite"
    store = Database(db)
    run = store.start_run(source="x", model="spd", predictor="asaf", plan="p", seed=0)
    store.finish_run(run, "completed", None)
    store.close()
    code, _, err = cli(capsys, "replay", "online-push-1", "--db", db, "--plan-of", run)
    assert code == 1 and "stored no plan library" in err


def test_a_run_without_the_mind_is_recorded_as_a_trial_and_replays(tmp_path, capsys):
    pytest.importorskip("pybullet")
    db = tmp_path / "rec.sqlite"
    code, out, _ = cli(capsys, "run", "--no-mind", "--db", db, "--out", tmp_path, "--json")
    summary = _last_json(out)
    trial = summary["recorded_trial"]
    assert code == 0 and trial.startswith("run-")
    code, out, _ = cli(capsys, "trials", "--db", db)
    assert trial in out and "asaf-bdi run --no-mind --scenario hand-push --seed 0" in out
    store = Database(db)
    rows = store.trial_readings(trial)
    assert len(rows) == summary["readings"] and rows[0][0] == 1
    store.close()
    # into the mind, with the protective profile: the recorded push would have been stopped
    code, out, _ = cli(capsys, "replay", trial, "--db", db, "--profile", "protective",
                       "--json")
    replayed = _last_json(out)["summary"]
    assert code == 0 and replayed["stop_seq"] is not None
    assert replayed["source"] == trial
