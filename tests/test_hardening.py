"""Hardening: inputs that used to hang or end in a traceback now end in a located
message and a non-zero exit (or a reported failure of the intention)."""

from __future__ import annotations

import json
import os
import random
import re
import time
from pathlib import Path

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from asaf_bdi import located_yaml
from asaf_bdi.asaf.consciousness import AwarenessRegion, ConsciousnessDirection
from asaf_bdi.cli import INTERNAL_EXIT, main
from asaf_bdi.database import Database, DatabaseError
from asaf_bdi.plugins.discovery import build_registry
from asaf_bdi.plugins.replay import ReplayError, load_readings
from asaf_bdi.program import load

from conftest import cli, make_agent, write


def diags(path: Path):
    return load(path, build_registry(bind=False)).diagnostics


# ---- nothing hangs


def test_an_achieve_goal_whose_plans_cannot_change_it_is_refused(tmp_path):
    plan = write(tmp_path, "a.plan", "belief done;\ngoal g achieve done;\n"
                 "on +done => g;\nplan g { }\n")
    [d] = [d for d in diags(plan) if d.is_error]
    assert (d.line, d.column) == (2, 1) and "achieve goal g/0" in d.message


def test_an_achieve_goal_that_never_holds_fails_after_its_attempts(probe):
    agent = make_agent("belief done;\ngoal g achieve done;\non +reading(V) => g;\n"
                       "plan g { test.ok(1); }\n", probe)
    agent.push_percept("reading", (1,))
    start = time.perf_counter()
    agent.run_until_idle(max_cycles=30_000)  # one attempt a cycle: the action ends each step
    assert time.perf_counter() - start < 30
    assert agent.idle
    [failure] = agent.unhandled_failures
    assert failure["error"] == "not_achieved" and "10001 attempt(s)" in failure["message"]
    assert failure["at"] == "test.plan:4:1"


def test_awareness_regions_far_apart_draw_at_once():
    cd = ConsciousnessDirection((AwarenessRegion(1, "a", 1, 1),
                                 AwarenessRegion(2, "b", 10 ** 12, 10 ** 12)))
    rng = random.Random(0)
    draws = {cd.random_cdv(rng) for _ in range(200)}
    assert draws == {1, 10 ** 12}
    # regions without gaps draw as they always did (seeded runs repeat)
    assert ConsciousnessDirection().random_cdv(random.Random(5)) == random.Random(5).randint(1, 144)


def test_a_csv_seq_past_64_bits_is_refused_with_its_line(tmp_path):
    data = write(tmp_path, "big.csv", "seq,time_s,value_rad\n1,0,0.5\n"
                 "99999999999999999999,0.52,0.5\n")
    with pytest.raises(ReplayError, match=r"big.csv:3: seq '99999999999999999999' is out of range"):
        load_readings(data)


def test_the_database_writer_failing_ends_the_run_with_the_error(tmp_path):
    db = Database(tmp_path / "w.sqlite")
    run = db.start_run(source="t", model="spd", predictor="asaf", plan="p", seed=0)
    rec = {"seq": 2 ** 64, "joint": "j", "time": 0.0, "value": 0.1, "belief": "current",
           "predictions": [], "pain": [], "warning": "none", "mind_state": "unconstrained",
           "cdv": 1, "region": 1}
    db.record(run, rec, [])
    with pytest.raises(DatabaseError, match="writing failed"):
        db.flush()  # returns: nobody waits on a dead writer


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
def test_a_fifo_is_refused_as_a_plan_an_include_and_a_csv(tmp_path, capsys):
    os.mkfifo(tmp_path / "f.plan")
    os.mkfifo(tmp_path / "f.csv")
    main_plan = write(tmp_path, "main.plan", 'include "f.plan";\n')
    code, out, _ = cli(capsys, "check", main_plan)
    assert code == 1 and "cannot include 'f.plan': is not a regular file" in out
    code, out, _ = cli(capsys, "check", tmp_path / "f.plan")
    assert code == 1 and "is not a regular file" in out
    code, _, err = cli(capsys, "replay", tmp_path / "f.csv", "--no-db")
    assert code == 1 and "not a regular file" in err


def test_a_hard_link_inside_the_include_tree_is_refused(tmp_path, capsys):
    outside = write(tmp_path, "secret.plan", "this is not for you\n")
    tree = tmp_path / "tree"
    tree.mkdir()
    os.link(outside, tree / "inner.plan")
    main_plan = write(tree, "main.plan", 'include "inner.plan";\n')
    code, out, _ = cli(capsys, "check", main_plan)
    assert code == 1 and "has 2 hard links" in out and "not for you" not in out


def test_an_include_never_follows_a_link_swapped_in_after_it_was_checked(tmp_path,
                                                                         monkeypatch):
    """The loader checks where an include resolves, then opens it: a link put in its
    place in between (a race another process can win) is refused, not followed out of the
    tree, for the file and for a folder on its way."""
    from asaf_bdi.lang import loader
    secret = write(tmp_path, "secret.plan", "belief secret;\n")
    tree = tmp_path / "tree"
    (tree / "sub").mkdir(parents=True)
    write(tree / "sub", "inner.plan", "belief inner;\n")
    main_plan = write(tree, "main.plan", 'include "sub/inner.plan";\n')
    real_read = loader.read_source

    def swapped(path, root=None):  # the swap lands between the check and the open
        if Path(path).name == "inner.plan":
            (tree / "sub" / "inner.plan").unlink()
            (tree / "sub" / "inner.plan").symlink_to(secret)
        return real_read(path, root)
    out = loader.load_file(main_plan, read=swapped)
    assert [d.message for d in out.diagnostics] == [
        "cannot include 'sub/inner.plan': is a symbolic link, or is reached through one "
        "(not followed)"]
    assert "secret" not in str(out.items)
    (tree / "sub" / "inner.plan").unlink()
    (tmp_path / "elsewhere").mkdir()
    write(tmp_path / "elsewhere", "inner.plan", "belief elsewhere;\n")
    (tree / "sub").rename(tree / "sub.real")
    (tree / "sub").symlink_to(tmp_path / "elsewhere")  # a folder on the way, swapped
    assert loader.read_source(tree / "sub" / "inner.plan", tree)[1] == \
        "is a symbolic link, or is reached through one (not followed)"
    assert loader.read_source(tree / "main.plan", tree)[0] == 'include "sub/inner.plan";\n'


# ---- no traceback


@pytest.mark.parametrize("text, where", [
    ("param pattern_constant = " + "9" * 5000 + ";\n", (1, 26)),
    ("belief done;\ngoal g achieve done retry " + "9" * 5000 + ";\nplan g { +done; }\n", (2, 27)),
    ('awareness_region 1 "a" cdv 1 to ' + "1" * 4400 + ";\n", (1, 33)),
])
def test_a_huge_whole_number_is_a_located_error(tmp_path, text, where):
    [d] = diags(write(tmp_path, "n.plan", text))
    assert (d.line, d.column) == where and "digits; a whole number has at most 18" in d.message


@pytest.mark.parametrize("body", [
    "all { " * 244 + "succeed; " + "} " * 244,
    "let X = " + "abs(" * 170 + "1" + ")" * 170 + "; +b(X);",
    "let X = " + "-" * 100_000 + "1; +b(X);",
])
def test_deep_nesting_is_a_located_error_in_check_and_fmt(tmp_path, capsys, body):
    plan = write(tmp_path, "deep.plan", "belief b(x);\ngoal g;\nplan g { " + body + " }\n")
    code, out, _ = cli(capsys, "check", plan)
    assert code == 1 and f"{plan}:3:" in out and "nest at most 64 deep" in out
    code, _, err = cli(capsys, "fmt", "--stdout", plan)
    assert code == 1 and "nest at most 64 deep" in err and "Traceback" not in err


def test_nesting_up_to_the_bound_checks_and_formats(tmp_path, capsys):
    plan = write(tmp_path, "ok.plan", "goal g;\nplan g { " + "all { " * 63 + "succeed; "
                 + "} " * 63 + "}\n")
    assert not [d for d in diags(plan) if d.is_error]
    code, out, _ = cli(capsys, "fmt", "--stdout", plan)
    assert code == 0 and out.count("all {") == 63


def test_a_nul_byte_in_an_include_is_an_error(tmp_path, capsys):
    plan = write(tmp_path, "nul.plan", b'include "a\x00b.plan";\n')
    code, out, _ = cli(capsys, "check", plan)
    assert code == 1 and f"{plan}:1:" in out


@pytest.mark.parametrize("manifest, says", [
    ("robot: x\nsensors:\n  - {name: s, percepts: 5}\n",
     "3:25: a sensor's percepts must be a list of percept names"),
    ("robot: x\nactions:\n  - {name: x.a, params: 5}\n",
     "3:25: an action's params must be a list of {name: ..., type: ...}"),
    ("robot: x\npercepts: [{name: p, params: [1, 2]}]\n", "params must be a list of names"),
    ("robot: x\npercepts: [{name: p}]\nsensors:\n  - {name: s, percepts: [[1]]}\n",
     "sensor s pushes [1], which no percept declares"),
])
def test_a_malformed_manifest_is_a_located_error(tmp_path, capsys, manifest, says):
    m = write(tmp_path, "robot.yaml", manifest)
    plan = write(tmp_path, "ok.plan", "goal g;\nplan g { succeed; }\n")
    code, _, err = cli(capsys, "check", "--manifest", m, plan)
    assert code == 1 and says in err and str(m) in err


def test_a_damaged_database_is_a_message(tmp_path, capsys):
    import sqlite3
    path = tmp_path / "d.sqlite"
    assert cli(capsys, "replay", "online-push-1", "--db", path)[0] == 0
    con = sqlite3.connect(path)
    con.execute("DROP TABLE beliefs")
    con.commit()
    con.close()
    code, _, err = cli(capsys, "report", "last", "--db", path, "--out", tmp_path / "r")
    assert code == 1 and "the database is damaged or is not an asaf-bdi database" in err
    code, _, err = cli(capsys, "replay", "online-push-1", "--db", path)
    assert code == 1 and "writing failed: the database is damaged" in err
    assert "(no such table: beliefs)" in err and "--db" in err
    garbage = write(tmp_path, "g.sqlite", b"\x00" * 100 + b"not a database" * 300)
    code, _, err = cli(capsys, "trials", "--db", garbage)
    assert code == 1 and "asaf-bdi:" in err and "Traceback" not in err


def test_numbers_past_what_a_run_can_store_are_refused(capsys, tmp_path):
    with pytest.raises(SystemExit) as exc:
        main(["replay", "online-push-1", "--seed", "99999999999999999999"])
    assert exc.value.code == 2
    assert "must be a whole number from 0 to 9223372036854775807" in capsys.readouterr().err
    code, _, err = cli(capsys, "report", "99999999999999999999", "--db", tmp_path / "x.sqlite")
    assert code == 1 and "no run '99999999999999999999'" in err


def test_an_unwritable_report_folder_is_a_message(capsys):
    code, _, err = cli(capsys, "run", "--no-db", "--out", "/dev/null/x")
    assert code == 1 and err.startswith("asaf-bdi: cannot use /dev/null/x") \
        and "Not a directory" in err


def test_an_unexpected_error_is_one_line_and_a_distinct_exit(monkeypatch, capsys):
    import asaf_bdi.commands.trials as trials_module

    def broken(args):
        raise RuntimeError("a bug")
    monkeypatch.setattr(trials_module, "run", broken)
    monkeypatch.delenv("ASAF_BDI_TRACEBACK", raising=False)
    code, _, err = cli(capsys, "trials")
    assert code == INTERNAL_EXIT
    assert err.startswith("asaf-bdi: internal error: RuntimeError: a bug. This is a bug")
    assert len(err.strip().splitlines()) == 1


# ---- smaller defects


def test_a_csv_with_a_byte_order_mark_reads(tmp_path):
    data = write(tmp_path, "bom.csv", b"\xef\xbb\xbfseq,time_s,value_rad\n1,0,0.5\n2,0.52,0.6\n")
    assert [r.value for r in load_readings(data)] == [0.5, 0.6]


@pytest.mark.parametrize("content, line", [
    (b"seq,time_s,value_rad\n1,0,0.5\n2,0.52,\xe9\n", 3),
    (b"seq,time_s,value_rad\n1,0,0.5\n2,0.52,0.5\n3,1.04,\"" + b"x" * 200_000 + b"\"\n", 4),
])
def test_csv_errors_name_their_line(tmp_path, content, line):
    data = write(tmp_path, "bad.csv", content)
    with pytest.raises(ReplayError, match=rf"bad.csv:{line}: "):
        load_readings(data)


def test_nao_say_passes_the_words_on_standard_input(monkeypatch, tmp_path):
    pytest.importorskip("pybullet")
    import subprocess

    import asaf_nao

    calls = []
    monkeypatch.setattr(asaf_nao.shutil, "which", lambda name: "/usr/bin/espeak-ng")
    monkeypatch.setattr(subprocess, "run",
                        lambda argv, **kw: calls.append((argv, kw.get("input"))))
    nao = asaf_nao.NaoPlugin()
    nao.speech_dir = tmp_path

    class Ctx:
        agent = None
    nao.say(Ctx(), "--version please")
    [(argv, words)] = calls
    assert "--version please" not in argv and words == b"--version please"
    assert argv[-1] == "--stdin"


def _create(path, results):
    try:
        Database(Path(path)).close()
        results.put("ok")
    except BaseException as err:  # noqa: BLE001 - what the other process saw
        results.put(f"{type(err).__name__}: {err}")


def test_two_processes_creating_a_new_database_at_once_both_succeed(tmp_path):
    import multiprocessing as mp
    ctx = mp.get_context("spawn")  # not fork: other tests leave database writer threads
    for round_ in range(4):
        path = tmp_path / f"new-{round_}.sqlite"
        results = ctx.Queue()
        procs = [ctx.Process(target=_create, args=(path, results)) for _ in range(3)]
        for p in procs:
            p.start()
        for p in procs:
            p.join(60)
        assert sorted(results.get() for _ in procs) == ["ok"] * 3
        assert Database(path).version > 0


def test_a_line_separator_inside_a_string_keeps_lines_and_comments_in_place(tmp_path, capsys):
    plan = write(tmp_path, "u.plan", 'goal g;\n# one\nplan g { fail("a\u2028b"); }\n# two\n'
                 "plan h { succeed; }\n")
    code, out, _ = cli(capsys, "check", plan)
    assert f"{plan}:5:6: error: unknown goal h/0" in out
    assert "    plan h { succeed; }" in out
    code, out, _ = cli(capsys, "fmt", "--stdout", plan)
    assert out.index("# two") < out.index("plan h")
    assert out.index("# one") < out.index("plan g")


def test_error_recovery_reads_the_file_about_twice_however_many_errors(monkeypatch):
    from asaf_bdi.lang import parser as P
    good = "belief b{i}(x);\ngoal g{i}(X);\non +b{i}(X) => g{i}(X);\nplan g{i}(X) {{ -b{i}(X); }}\n"
    text = "".join(good.format(i=i).replace("=>", "=>>" if i % 10 == 0 else "=>")
                   for i in range(1000))
    read = []
    real = P._engine()

    class Counting:
        def __getattr__(self, name):
            return getattr(real, name)

        def parse(self, t, make_pos):
            read.append(len(t))
            return real.parse(t, make_pos)
    monkeypatch.setattr(P, "_engine", lambda: Counting())
    module, diags = P.parse(text, "many.plan")
    assert module is None and len(diags) == 100  # 100 items with an error, each once
    assert diags[0].line == 3 and diags[1].line == 43
    assert len(read) > 100 and sum(read) <= 2 * len(text) + 1


# ---- bounded memory and time


def _replay_plan(tmp_path, capsys, body: str, *extra):
    plan = write(tmp_path, "p.plan", 'include "asaf:spd.plan";\nbelief s(x);\n' + body)
    return plan, cli(capsys, "replay", "online-push-1", "--plan", plan, "--no-db", *extra)


@pytest.mark.parametrize("expr, says", [
    ('"a" * 10000000000', "a string of 10000000000 characters; strings have at most 1000000"),
    ('"%999999999s" % J', "% takes numbers; strings have no formatting operator"),
])
def test_string_operations_are_bounded(tmp_path, capsys, expr, says):
    plan, (code, _, err) = _replay_plan(
        tmp_path, capsys, "goal g(Joint);\non +warning(J, future_pain, _) => g(J);\n"
        f"plan g(J) {{ let X = {expr}; +s(X); }}\n")
    assert code == 0 and f"{plan}:5:13: unhandled failure of g(" in err and says in err
    assert not [d for d in diags(plan) if d.is_error]  # the checker folds nothing huge


def test_the_belief_base_is_bounded(probe, monkeypatch):
    import asaf_bdi.core.agent as agent_module
    monkeypatch.setattr(agent_module, "MAX_BELIEFS", 500)  # the same rule as at 100,000
    agent = make_agent("belief n(x);\ngoal g(N);\non +reading(V) => g(0);\n"
                       "on +n(N) => g(N + 1);\nplan g(N) { +n(N); }\n", probe)
    agent.push_percept("reading", (1,))
    agent.run_until_idle(max_cycles=50_000)
    assert agent.idle and len(agent.beliefs) == 500
    [full] = agent.unhandled_failures
    assert full["error"] == "eval" and full["at"] == "test.plan:5:13"
    assert "the belief base is full: it holds 500 beliefs" in full["message"]


def test_an_event_storm_is_refused_and_reported_with_the_work_left(tmp_path, capsys):
    plan, (code, out, err) = _replay_plan(
        tmp_path, capsys, "belief n(x);\ngoal g(X);\non +warning(J, future_pain, _) => g(0);\n"
        "on +n(X) => g(X) priority 20;\nplan g(X) { +n(X * 2 + 1); +n(X * 2 + 2); }\n")
    assert code == 0
    assert "not adopted: the Event-Goal Pair Queue holds 10000 goals [overload]" in err
    assert "the mind stopped after 10000 cycles with work left" in err
    # the shipped response the storm starved is named, at its pair
    assert re.search(r"plans/\w+\.plan:\d+:\d+: unhandled failure of \w+", err)


# ---- sensor faults on recorded readings


def _spike_csv(tmp_path):
    return write(tmp_path, "spike.csv", "seq,time_s,value_rad\n" + "".join(
        f"{i},{(i - 1) * 0.52:.2f},{1.5 if i == 6 else 0.5}\n" for i in range(1, 10)))


def test_an_impossible_spike_at_0_52_s_is_special_and_stops_nothing(tmp_path):
    from asaf_bdi.plugins.replay_episode import replay
    data = _spike_csv(tmp_path)
    assert replay(str(data), profile="thesis").stop_seq == 6  # the thesis's mind believes it
    result = replay(str(data), profile="protective", halt=False)
    assert result.stop_seq is None
    spike = result.records[5]
    assert spike["belief"] == "special" and spike["special"].startswith("moved 1.000 rad in")
    assert spike["pain"] == [{"class": "SMP", "code": "3.1", "level": "slight"}]
    assert all(r["belief"] == "current" for r in result.records if r["seq"] != 6)


def test_a_fast_real_push_at_0_52_s_is_not_special(tmp_path):
    from asaf_bdi.plugins.replay_episode import replay
    # online push trial 4 rises 0.54 rad in one reading, 1.0 rad in three (its readings as
    # Tables 6.47 and 6.52 print them): still a true push
    result = replay("online-push-4", profile="protective", halt=False)
    assert [r["seq"] for r in result.records if r["belief"] == "special"] == []


def test_a_dropout_gets_its_own_note(tmp_path, capsys):
    data = write(tmp_path, "gap.csv", "seq,time_s,value_rad\n1,0,0.5\n2,0.52,0.5\n3,1.04,0.5\n"
                 "4,1.56,0.5\n9,4.16,0.5\n10,4.68,0.5\n")
    code, out, _ = cli(capsys, "replay", data, "--no-db")
    assert code == 0 and "(4 reading(s) missing: a dropout)" in out
    lines = out.splitlines()
    assert lines[lines.index(next(x for x in lines if "missing: a dropout" in x)) + 1] \
        .strip().startswith("9 ")
    code, out, _ = cli(capsys, "replay", data, "--no-db", "--json")
    recs = [json.loads(x) for x in out.splitlines()[:-1]]
    assert [r.get("gap") for r in recs] == [None, None, None, None, {"missing": 4}, None]


def test_a_long_replay_keeps_only_what_it_reports(tmp_path):
    from asaf_bdi.plugins.replay_episode import replay
    from asaf_bdi.plugins.replay import CsvReadings
    data = write(tmp_path, "long.csv", "seq,time_s,value_rad\n" + "".join(
        f"{i},{(i - 1) * 0.01:.2f},{0.5 + 0.001 * (i % 7)}\n" for i in range(1, 3001)))
    readings = CsvReadings(data)
    assert len(readings) == 3000 and readings.sampling_s == pytest.approx(0.01)
    assert not hasattr(readings, "readings")  # streamed from the file, not held
    result = replay(str(data), halt=False, keep_records=False)
    assert result.count == 3000 and len(result.records) == 1
    assert result.records[0]["seq"] == 3000


def test_live_intentions_are_bounded(probe, monkeypatch):
    import asaf_bdi.core.cycle as cycle
    monkeypatch.setattr(cycle, "MAX_INTENTIONS", 5)
    agent = make_agent("goal wait(V);\non +reading(V) => wait(V);\n"
                       "plan wait(V) { test.later(V); }\n", probe)
    for v in range(8):
        agent.push_percept("reading", (v,))
        agent.run_until_idle()
    assert len(agent.waiting) == 5  # five wait for their actions; three were refused
    refused = [f for f in agent.unhandled_failures if f["error"] == "overload"]
    assert len(refused) == 3 and "already pursues 5 intentions" in refused[0]["message"]


def test_a_stuck_sensor_in_recorded_readings_is_found_from_the_readings(tmp_path):
    from asaf_bdi.plugins.replay_episode import replay
    rows = [f"{i},{(i - 1) * 0.01:.2f},{0.5 + 0.8 * min(i - 1, 19) * 0.01:.5f}"
            for i in range(1, 41)]  # moving at 0.8 rad/s, then the same value on and on
    data = write(tmp_path, "stuck.csv", "seq,time_s,value_rad\n" + "\n".join(rows) + "\n")
    result = replay(str(data), profile="protective", halt=False)
    special = [r for r in result.records if r["belief"] == "special"]
    assert special[0]["seq"] == 25 and special[0]["special"].startswith("stuck: the same reading")
    assert special[2]["diagnosis"] == "damaged"
    # a joint that slows down and stops, and one at its mechanical stop, are not stuck
    slowing = [f"{i},{(i - 1) * 0.52:.2f},{v}" for i, v in
               enumerate([0.5, 0.6, 0.7, 0.75, 0.78, 0.79, 0.79, 0.79, 0.79, 0.79, 0.79], 1)]
    data = write(tmp_path, "stop.csv", "seq,time_s,value_rad\n" + "\n".join(slowing) + "\n")
    assert all(r["belief"] == "current" for r in replay(str(data), profile="protective",
                                                        halt=False).records)


def test_outputs_and_failures_of_a_long_run_are_bounded_and_counted(probe):
    from asaf_bdi.core.agent import Kept
    agent = make_agent("goal g(V);\non +reading(V) => g(V);\n"
                       "plan g(V) { test.bad(V); }\n", probe)
    agent.unhandled_failures = Kept(limit=5)
    seen, new = 0, []
    for i in range(60):
        agent.push_percept("reading", (i,))
        agent.run_until_idle()
        new += agent.unhandled_failures.since(seen)
        seen = agent.unhandled_failures.total
        assert len(agent.unhandled_failures) <= 10
    assert agent.unhandled_failures.total == 60 and agent.unhandled_failures.dropped >= 50
    assert len(new) == 60 and new[-1]["goal"] == "g(59)"  # every failure was seen once
    assert agent.unhandled_failures[-1]["goal"] == "g(59)"


def _reference_readings(path):
    """The replay CSV's rules read the plain way, cell by cell (what CsvReadings'
    fast paths must agree with): (seq, time, value) or the ReplayError's message."""
    import csv
    import math

    from asaf_bdi.plugins.replay import MAX_SEQ, NOMINAL_PERIOD_S
    out, last_seq, last_time, anchor = [], None, None, None
    with open(path, newline="", encoding="utf-8-sig") as fh:
        rows = list(csv.reader(fh))
    for lineno, row in enumerate(rows[1:], start=2):
        if not any(c.strip() for c in row):
            continue
        seq_text, t_text, v_text = (c.strip() for c in row[:3])
        try:
            seq = int(seq_text) if len(seq_text) <= 20 else None
        except ValueError:
            return f"{path}:{lineno}: seq {seq_text!r} is not a whole number"
        if seq is None or not 0 <= seq <= MAX_SEQ:
            return "out of range"
        if last_seq is not None and seq <= last_seq:
            return "must increase"
        if t_text:
            try:
                t = float(t_text)
            except ValueError:
                return f"{path}:{lineno}: time_s {t_text!r} is not a number"
            if not math.isfinite(t) or (last_time is not None and t < last_time):
                return "goes back in time"
            anchor = (seq, t)
        else:
            a_seq, a_t = anchor if anchor else (1, 0.0)
            t = a_t + NOMINAL_PERIOD_S * (seq - a_seq)
        try:
            v = float(v_text) if v_text else math.nan
        except ValueError:
            return f"{path}:{lineno}: value_rad {v_text!r} is not a number"
        out.append((seq, t, v))
        last_seq, last_time = seq, t
    return out


_CELLS = st.sampled_from(["1", "2", "3", "07", " 4", "5 ", "+6", "-1", "", " ", "²", "１",
                          "9" * 18, "9" * 19, "9" * 21, "0.5", "1e3", "nan", "inf", "x",
                          "0.52", "1.04"])


@settings(max_examples=150, deadline=None)
@given(st.lists(st.tuples(_CELLS, _CELLS, _CELLS), max_size=6))
def test_the_csv_reads_as_its_rules_say_cell_by_cell(tmp_path_factory, rows):
    """CsvReadings reads whole numbers, times and values on fast paths; on any cells
    (spaces, signs, digits that are not ASCII, long numbers, blanks) it reads what the
    rules read, or fails where they fail."""
    import math

    from asaf_bdi.plugins.replay import CsvReadings
    path = tmp_path_factory.mktemp("csv") / "r.csv"
    path.write_text("seq,time_s,value_rad\n" + "".join(f"{a},{b},{c}\n" for a, b, c in rows),
                    encoding="utf-8")
    want = _reference_readings(path)
    try:
        got = [(r.seq, r.time, r.value) for r in CsvReadings(path)]
    except ReplayError as err:
        got = str(err)
    if isinstance(want, str):
        assert isinstance(got, str) and want in got, (want, got)
        return
    if not want:
        assert isinstance(got, str) and "no readings" in got
        return
    assert not isinstance(got, str), got
    assert [(s, t) for s, t, _ in got] == [(s, t) for s, t, _ in want]
    assert all(a == b or (math.isnan(a) and math.isnan(b))
               for (_, _, a), (_, _, b) in zip(got, want))


def test_what_a_reading_lacks_is_stored_as_null(tmp_path):
    """The writer binds None as NULL (db_writer registers an adapter for it): SQL's
    IS NULL finds every missing column."""
    import sqlite3

    from asaf_bdi.plugins.replay_episode import replay
    db = Database(tmp_path / "n.sqlite", writer=True)
    res = replay("online-push-1", db=db)
    db.close()
    con = sqlite3.connect(tmp_path / "n.sqlite")
    n = res.count
    assert con.execute("SELECT count(*) FROM recommendations WHERE painorg IS NULL AND "
                       "typeof(response) = 'null'").fetchone()[0] == n
    assert con.execute("SELECT count(*) FROM beliefs WHERE typeof(special) = 'null'"
                       ).fetchone()[0] == n


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 3 * 32 + 5), st.sampled_from([1, 3, 5]))
def test_the_writer_inserts_many_rows_as_executemany_would(tmp_path_factory, n, table):
    """db_writer.insert puts rows in 32 at a time in one statement: the table holds the
    same rows, in the same order (and a table with rowids, the same rowids), as one
    executemany leaves."""
    import sqlite3

    from asaf_bdi import db_writer
    folder = tmp_path_factory.mktemp("db")
    tables = []
    for way in ("insert", "executemany"):
        db = Database(folder / f"{way}.sqlite")
        run = db.start_run(source="t", model="spd", predictor="asaf", plan="p", seed=0)
        db.close()
        if table == 1:  # predictions
            rows = [(run, i // 4 + 1, "j", i % 4 + 1, i * 0.1, i * 0.52, 1 + i % 3, "none")
                    for i in range(n)]
        elif table == 3:  # recommendations, with NULLs
            rows = [(run, i + 1, "j", "none", None if i % 2 else i, "unconstrained", 1, 2,
                     None, None, None, None, 0, None if i % 3 else '[{"held": "x"}]')
                    for i in range(n)]
        else:  # intentions: a table with rowids
            rows = [(run, i // 3 + 1, "j", i, i % 2, f"g({i})", "mind.alert", None)
                    for i in range(n)]
        con = sqlite3.connect(folder / f"{way}.sqlite")
        with con:
            if way == "insert":
                db_writer.insert(con, table, rows)
            else:
                con.executemany(db_writer.RECORD_SQL[table], rows)
        name = db_writer.RECORD_SQL[table].split()[2]
        ordered = "rowid, * FROM {} ORDER BY rowid" if name not in Database.CLUSTERED else \
            "* FROM {}"  # clustered on its key: in the key's order
        tables.append(con.execute("SELECT " + ordered.format(name)).fetchall())
        con.close()
    assert tables[0] == tables[1] and len(tables[0]) == n


def test_a_stored_pain_matrix_run_keeps_its_modules_values(tmp_path):
    """The writer takes a reading's columns by name (db_writer.reading): the Pain
    Matrix's values in the database are the records' own, reading by reading."""
    import sqlite3

    from asaf_bdi.plugins.replay_episode import replay
    db = Database(tmp_path / "pm.sqlite", writer=True)
    res = replay("online-push-1", model="pain-matrix", db=db, halt=False)
    db.close()
    want = [(r["seq"], r["warning"], r["mind_state"], r["cdv"], r["region"])
            + tuple((r.get("pain_matrix") or {}).get(k) for k in
                    ("painorg", "sigdist", "consciousness_modifier", "response"))
            + (int(r["stop_now"]),) for r in res.records]
    con = sqlite3.connect(tmp_path / "pm.sqlite")
    got = con.execute("SELECT seq, warning, mind_state, cdv, region, painorg, sigdist, "
                      "consciousness_modifier, response, stop_now FROM recommendations "
                      "ORDER BY seq").fetchall()
    assert got == want and any(g[5] is not None for g in got)
    preds = con.execute("SELECT count(*) FROM predictions").fetchone()[0]
    assert preds == sum(len(r["predictions"]) for r in res.records)


def test_a_run_starts_once_the_writer_has_and_not_on_a_writer_that_died(tmp_path):
    """start_run waits for the writer's first answer (Database.ready), so a run's first
    readings never wait for the writer to start; a writer that cannot open the file
    answers nothing, and the wait ends with the run's first write failing, not a hang."""
    db = Database(tmp_path / "r.sqlite", writer=True)
    assert not db._heard
    run = db.start_run(source="t", model="spd", predictor="asaf", plan="p", seed=0)
    assert db._heard and db._box.committed == 0 and db._failure is None
    rec = {"seq": 1, "joint": "j", "time": 0.0, "value": 0.1, "belief": "current",
           "predictions": [], "pain": [], "warning": "none", "mind_state": "unconstrained",
           "cdv": 1, "region": 1}
    db.record(run, rec, [])
    db.flush()
    assert [b["seq"] for b in db.rows("beliefs", run)] == [1]
    db.close()

    broken = Database(tmp_path / "b.sqlite")
    (tmp_path / "a-folder").mkdir()
    broken.path = tmp_path / "a-folder"  # the writer cannot open a folder as a database
    run = broken.start_run(source="t", model="spd", predictor="asaf", plan="p", seed=0)
    assert broken._failure is not None
    with pytest.raises(DatabaseError, match="writing failed"):
        broken.record(run, rec, [])
    broken.close()


class _InterruptsOnce:
    """A value whose first pickling raises KeyboardInterrupt (as a Ctrl-C in the middle
    of the queue's pickling would), and which pickles as a text after that."""

    def __init__(self):
        self.raised = False

    def __reduce__(self):
        if not self.raised:
            self.raised = True
            raise KeyboardInterrupt
        return (str, ("held",))


def test_an_interrupt_while_the_queue_is_pickled_loses_no_reading(tmp_path):
    """The run pickles its queue for the writer a few readings at a time (Outbox): an
    interrupt in the middle of a pickle cuts the message back to the pickles before it,
    which stay whole, and the readings of the one cut off stay queued. Every reading is
    stored, the one whose pickling was interrupted too, once."""
    db = Database(tmp_path / "r.sqlite", writer=True)
    run = db.start_run(source="t", model="spd", predictor="asaf", plan="p", seed=0)
    every = db._box.pickle_every
    db._box.send_s = 3600.0  # the queue leaves only once it is whole, at the flush
    db._box.since = time.monotonic()
    db._box.send_every = 10 * every
    flaky = _InterruptsOnce()
    for seq in range(1, 3 * every + 2):
        rec = {"seq": seq, "joint": "j", "time": seq * 0.1, "value": 0.1,
               "belief": "current", "predictions": [], "pain": [], "warning": "none",
               "mind_state": "unconstrained", "cdv": 1, "region": 1,
               "special": flaky if seq == every + 3 else None}
        if seq == 2 * every:  # the queue's second pickle holds the flaky reading
            with pytest.raises(KeyboardInterrupt):
                db.record(run, rec, [])
        else:
            db.record(run, rec, [])
    db.flush()
    stored = db.rows("beliefs", run)
    assert [b["seq"] for b in stored] == list(range(1, 3 * every + 2))
    assert [b["special"] for b in stored if b["special"]] == ["held"]
    assert db._box.committed == db._box.queued == 3 * every + 1
    db.close()


# ---- bounds on what a plan's text can make the checker and the interpreter do

def test_whole_numbers_are_bounded_at_run_time_with_a_located_failure(tmp_path, capsys):
    """A literal has at most 18 digits; a result past them fails its step (eval,
    overflow) where it was computed, instead of growing without bound."""
    plan = write(tmp_path, "square.plan", "belief seed(n);\ngoal g(N);\n"
                 "initial seed(999999999999999999);\n"
                 "on +joint(J, V, T) if seed(N) => g(N);\n"
                 "plan g(X) {\n    !g(X * X);\n}\n")
    data = write(tmp_path, "one.csv", "seq,time_s,value_rad\n1,0.0,0.5\n")
    started = time.monotonic()
    code, out, err = cli(capsys, "run", plan, "--sensor", "replay", "--data", data)
    assert code == 0 and time.monotonic() - started < 60
    assert f"{plan}:6:5: unhandled failure of g(999999999999999999): " in err
    assert "overflow: a whole number past 18 digits [eval]" in err
    from asaf_bdi.core.expressions import _add, _mul, _sub
    assert _add(10 ** 18 - 2, 1) == 10 ** 18 - 1 and _sub(-(10 ** 18) + 2, 1) == -(10 ** 18) + 1
    for op, a, b in ((_add, 10 ** 18 - 1, 1), (_sub, -(10 ** 18) + 1, 1), (_mul, 10 ** 9, 10 ** 9)):
        with pytest.raises(OverflowError, match="overflow"):
            op(a, b)
    assert _mul(1.0e300, 10.0) == 1.0e301  # floats are floats: no bound but their own


def test_a_chain_of_operators_of_any_length_is_checked_formatted_and_run(tmp_path, capsys):
    """``V + V + ...`` and ``a and b and ...`` are walked in loops (the formatter, the
    compiler, equality and hashing, the evaluation), not one call per operator."""
    n = 5000
    plan = write(tmp_path, "chain.plan", 'include "asaf:spd.plan";\n\ngoal g(V);\n\n'
                 "on +joint(J, V, T) => g(V);\n\nplan g(V) {\n    let W = "
                 + " + ".join(["V"] * n) + ";\n    [W > 1 and " + " and ".join(["V > 0"] * n)
                 + " or " + " or ".join(["V < 0"] * n) + '] mind.alert(x, "y");\n}\n')
    assert cli(capsys, "check", plan)[0] == 0
    code, out, err = cli(capsys, "fmt", "--check", plan)
    assert code == 0, out + err
    data = write(tmp_path, "one.csv", "seq,time_s,value_rad\n1,0.0,0.5\n")
    code, out, err = cli(capsys, "run", plan, "--sensor", "replay", "--data", data)
    assert code == 0 and "alert [x] y" in out and "internal error" not in err


def test_a_long_chain_computes_what_the_short_nested_one_does(probe):
    """Past SHORT_CHAIN operators a chain is one loop: the same values, in the same order
    (floats are not associative), as the closures of a short one, and the same first
    solution of a condition."""
    from asaf_bdi.core.expressions import SHORT_CHAIN, _constant
    from asaf_bdi.lang.parser import parse
    terms = [f"{0.1 * (i + 1):.1f}" for i in range(SHORT_CHAIN * 3)]
    text = "param prediction_horizon = " + " - ".join(terms[:3]) + " + " + \
        " * ".join(terms[3:6]) + " + " + " + ".join(terms[6:]) + ";\n"
    module, _ = parse(text, "c.plan")
    expected = 0.1 - 0.2 - 0.3 + 0.4 * 0.5 * 0.6
    for t in terms[6:]:
        expected = expected + float(t)
    assert _constant(module.items[0].value) == expected  # left to right, exactly
    for long in (False, True):  # the same condition, short and past SHORT_CHAIN
        tests = SHORT_CHAIN * 2 if long else 1
        agent = make_agent(
            "belief item(n, w);\nbelief found(n);\ngoal look(V);\n"
            + "".join(f"initial item({i}, {i % 5});\n" for i in range(40))
            + "on +reading(V) => look(V);\nplan look(V) if "
            + " and ".join(["V >= 0"] * tests) + " and item(N, W) and W > 3 and "
            + " and ".join(["N >= 2"] * tests) + " {\n    +found(N);\n}\n", probe)
        agent.push_percept("reading", (1,))
        agent.run_until_idle()
        assert agent.beliefs_of("found") == [(4,)], long  # the first item with W > 3


def test_a_condition_that_chains_too_many_searches_is_a_located_error(tmp_path, capsys):
    plan = write(tmp_path, "search.plan", "belief item(n);\ngoal look;\n"
                 "on +item(N) => look;\nplan look if "
                 + " and ".join(f"item(N{i}) and N{i} >= 0" for i in range(200))
                 + " {\n    succeed;\n}\n")
    code, out, _ = cli(capsys, "check", plan)
    assert code == 1 and "chains 200 belief queries that bind variables; one condition may " \
        "chain at most 128" in out


def test_a_long_string_is_read_in_memory_of_its_own_size(tmp_path):
    import tracemalloc
    from asaf_bdi.lang.parser import parse
    text = 'goal g;\nplan g {\n    mind.alert(x, "' + "a" * 2_000_000 + '");\n}\n'
    tracemalloc.start()
    try:
        module, diags = parse(text, "long.plan")
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert module is not None and not diags
    assert peak < 10 * len(text), peak  # an alternation per character kept ~200 bytes each


def test_a_plan_the_mind_cannot_run_is_refused_with_its_file_named(tmp_path, capsys):
    plan = write(tmp_path, "nopain.plan", "goal g;\nplan g {\n    succeed;\n}\n")
    assert cli(capsys, "check", plan)[0] == 0
    code, _, err = cli(capsys, "run", "--plan", plan, "--no-db", "--out", tmp_path)
    assert code == 1
    assert f"{plan}: the program declares no pain dictionary" in err
    assert 'include "asaf:asaf.plan";' in err


# ---- sweeps, the virtual NAO and readings files: refused at their place, never a bug

@pytest.mark.parametrize("text, where, says", [
    ("name: d\ngrid: " + "[" * 10_000 + "]" * 10_000 + "\n",
         ":1:1:" if located_yaml._LOADER is yaml.SafeLoader else ":2:1006:",
         "nests too deeply"),
    ("name: s\nseed: 9223372036854775807\nepisodes: 2\n", ":2:7:",
     "seed + episodes - 1, which must be at most 9223372036854775807"),
    ("name: p\nepisodes: 1\ngrid:\n  period_s: [1.0e-300]\n", ":4:14:",
     "period_s must be a number of seconds from 0.001 to 10, not 1e-300"),
    ("name: b\nepisodes: 1\ngrid:\n  booster: [1]\n", ":4:3:",
     "booster belongs to the Pain Matrix model: give the grid model: [pain_matrix]"),
])
def test_a_sweep_a_user_got_wrong_is_refused_at_its_line(tmp_path, capsys, text, where, says):
    config = write(tmp_path, "sweep.yaml", text)
    code, _, err = cli(capsys, "sweep", config, "--db", tmp_path / "s.sqlite")
    assert code == 1 and f"{config}{where} " in err and says in err, err
    assert "This is a bug" not in err


def test_a_manifest_nested_too_deeply_is_refused(tmp_path, capsys):
    manifest = write(tmp_path, "robot.yaml", "robot: r\npercepts: " + "[" * 10_000
                     + "]" * 10_000 + "\n")
    code, out, err = cli(capsys, "check", "--manifest", manifest, tmp_path / "none.plan")
    where = "1:1" if located_yaml._LOADER is yaml.SafeLoader else "2:1010"  # libyaml's mark
    assert code == 1 and f"{manifest}:{where}: the manifest nests too deeply" in out + err


def test_a_sweep_of_any_size_is_streamed_and_stops_on_sigterm(tmp_path):
    import signal
    import subprocess
    import sys
    from asaf_bdi import sweep as sw
    big = write(tmp_path, "big.yaml", "name: big\nepisodes: 1000000000\ngrid:\n  noise_std: ["
                + ", ".join(f"{i / 1e6:.6f}" for i in range(3000)) + "]\n")
    plan = sw.load(big)
    assert plan.size == 3000 and plan.episode_count == 3_000_000_000_000
    assert plan.point(2999) == {"noise_std": 0.002999}
    first = next(plan.jobs())
    assert first[:3] == (0, "hand-push", 0)
    proc = subprocess.Popen([sys.executable, "-m", "asaf_bdi.cli", "sweep", str(big), "--db",
                             str(tmp_path / "big.sqlite"), "--out", str(tmp_path / "out")],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    header = proc.stdout.readline()  # printed before the first episode runs
    assert "3000 grid point(s) x 1 scenario(s) x 1000000000 seed(s)" in header
    time.sleep(1.0)
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=30) == 143


def test_the_virtual_nao_refuses_a_nan_angle_and_its_world_goes_on():
    pytest.importorskip("pybullet")
    from asaf_nao.naoqi_server import VirtualPair
    pair = VirtualPair()
    try:
        before = dict(pair.sims["mediator"].target)
        with pytest.raises(RuntimeError, match="an angle is a finite number of radians"):
            pair.set_angles("mediator", ["RShoulderPitch", "RElbowRoll"], [0.5, float("nan")])
        assert pair.sims["mediator"].target == before  # all or nothing
        pair.set_angles("mediator", ["RShoulderPitch"], [0.5])
        assert pair.sims["mediator"].target["RShoulderPitch"] == 0.5
    finally:
        pair.close()


def test_a_readings_file_with_a_huge_header_is_refused_at_once(tmp_path, capsys):
    data = write(tmp_path, "wide.csv", ",".join(["seq", "time_s", "value_rad"]
                                                + [f"c{i}" for i in range(100_000)]) + "\n"
                 + "1,0.0,0.5" + ",0" * 100_000 + "\n")
    started = time.monotonic()
    code, _, err = cli(capsys, "replay", data, "--no-db")
    assert code == 1 and time.monotonic() - started < 30
    assert f"{data}:1: the header has 100003 columns; a readings file has at most 64" in err


# ---- the database: every failure a clear message, damage advice only for damage

def _stored_db(tmp_path, capsys, sql: str = "") -> Path:
    """A database made and seeded, then altered by ``sql`` behind asaf-bdi's back."""
    import sqlite3
    db = tmp_path / "d.sqlite"
    assert cli(capsys, "trials", "--db", db)[0] == 0
    if sql:
        con = sqlite3.connect(db)
        con.execute(sql)
        con.commit()
        con.close()
    return db


def test_a_database_of_a_schema_version_never_written_is_refused(tmp_path, capsys):
    db = _stored_db(tmp_path, capsys, "PRAGMA user_version = -3")
    code, _, err = cli(capsys, "trials", "--db", db)
    assert code == 1 and "schema version -3 is not one asaf-bdi ever wrote" in err
    assert "move it away" in err  # this one is damage


def test_text_that_is_not_utf8_in_the_database_is_a_clear_error(tmp_path, capsys):
    db = _stored_db(tmp_path, capsys,
                    "UPDATE trials SET source = CAST(X'4142FF' AS TEXT) WHERE rowid = 1")
    code, _, err = cli(capsys, "trials", "--db", db)
    assert code == 1 and "it holds text that is not UTF-8 (byte 2 of a value)" in err
    assert "internal error" not in err and "move it away" in err


def test_a_device_or_a_folder_is_not_taken_for_a_database(tmp_path, capsys):
    for where in ("/dev/null", tmp_path):
        code, _, err = cli(capsys, "trials", "--db", where)
        assert code == 1 and f"{where}: not a database file" in err
        assert "cannot rollback" not in err and "damaged" not in err


def test_a_run_left_by_a_process_id_no_process_can_have_is_interrupted(tmp_path, capsys):
    import socket
    import sqlite3
    db = _stored_db(tmp_path, capsys)
    d = Database(db)
    run = d.start_run(source="x", model="spd", predictor="asaf", joint="RElbowRoll", plan="p",
                      seed=0, initial_cdv=None, exteroceptive=False, profile="thesis")
    d.close()
    con = sqlite3.connect(db)
    con.execute("UPDATE runs SET pid = ?, host = ? WHERE id = ?",
                (2 ** 40, socket.gethostname(), run))
    con.commit()
    con.close()
    d = Database(db)
    assert d.conn.execute("SELECT status FROM runs").fetchone()[0] == "interrupted"
    d.close()


def _in_a_mount_namespace(script: str) -> "subprocess.CompletedProcess":
    """``script`` (sh) in a mount namespace of its own, where it may mount; skipped where
    that is not allowed (not root, or no unshare)."""
    import shutil
    import subprocess
    if os.geteuid() != 0 or not shutil.which("unshare"):
        pytest.skip("needs root and unshare for a mount of its own")
    probe = subprocess.run(["unshare", "-m", "true"], capture_output=True)
    if probe.returncode != 0:
        pytest.skip("mount namespaces are not allowed here")
    return subprocess.run(["unshare", "-m", "sh", "-c", script], capture_output=True,
                          text=True, timeout=300)


def test_a_read_only_database_is_read_and_is_not_called_damaged(tmp_path, capsys):
    import sys
    db = _stored_db(tmp_path, capsys)
    ro = tmp_path / "ro"
    ro.mkdir()
    cmd = f"{sys.executable} -m asaf_bdi.cli"
    out = _in_a_mount_namespace(
        f"mount --bind {tmp_path} {ro} && mount -o remount,bind,ro {ro} && "
        f"{cmd} trials --db {ro / db.name}; echo rc=$?; "
        f"{cmd} replay pm-push-up --db {ro / db.name}; echo rc=$?")
    assert "28 trials in" in out.stdout and out.stdout.count("rc=") == 2, out
    assert "rc=0" in out.stdout.split("trials in")[1].split("\n")[1]  # reading worked
    assert out.stdout.rstrip().endswith("rc=1")
    assert "the database is read-only" in out.stderr and "move it away" not in out.stderr


def test_a_full_disk_says_so_and_keeps_what_was_committed(tmp_path, capsys):
    import sys
    full = tmp_path / "full"
    full.mkdir()
    data = tmp_path / "long.csv"
    data.write_text("seq,time_s,value_rad\n" + "".join(
        f"{i},{(i - 1) * 0.01:.2f},{0.5 + 0.2 * ((i // 50) % 2)}\n" for i in range(1, 20001)))
    out = _in_a_mount_namespace(
        f"mount -t tmpfs -o size=1200k tmpfs {full} && {sys.executable} -m asaf_bdi.cli "
        f"replay {data} --no-halt --db {full / 'f.sqlite'} > /dev/null; echo rc=$?")
    assert out.stdout.strip() == "rc=1", out
    assert "the disk is full" in out.stderr and "damaged" not in out.stderr
    assert "internal error" not in out.stderr


def test_an_include_chain_deeper_than_the_bound_is_a_located_error(tmp_path, capsys):
    for i in range(200):
        write(tmp_path, f"c{i}.plan", f'include "c{i + 1}.plan";\n')
    write(tmp_path, "c200.plan", "belief end;\n")
    code, out, _ = cli(capsys, "check", tmp_path / "c0.plan")
    assert code == 1 and "includes nest more than 64 files deep here" in out
    assert "internal error" not in out
