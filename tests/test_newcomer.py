"""What a new user trips over (issue 31): options named in full, --no-db that only stops
storing, a stored run that says where its readings are, `actions` listing what plans can
answer, one joint for a CSV that names none, the README's first plan running as shown,
and a checker that knows the robot's vocabulary."""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path

import pytest

from conftest import cli


def test_an_option_is_never_matched_by_its_prefix(capsys):
    for argv, named in ((("run", "--rob", "panda", "--no-db"), "--rob"),
                        (("replay", "online-push-1", "--no-d"), "--no-d")):
        with pytest.raises(SystemExit) as stop:
            cli(capsys, *argv)
        assert stop.value.code == 2
        assert f"unrecognized arguments: {named}" in capsys.readouterr().err


def test_no_db_stores_nothing_but_still_reads_the_recorded_trials(capsys, tmp_path):
    db = tmp_path / "mine.sqlite"
    code, out, _ = cli(capsys, "run", "--no-mind", "--seed", "3", "--db", db, "--out",
                       tmp_path / "out")
    assert code == 0 and "stored as trial run-1" in out
    runs = sqlite3.connect(db).execute("SELECT count(*) FROM runs").fetchone()[0]
    code, out, err = cli(capsys, "replay", "run-1", "--db", db, "--no-db")
    assert code == 0, err
    assert "Stop Now at seq" in out and "stored in" not in out
    assert sqlite3.connect(db).execute("SELECT count(*) FROM runs").fetchone()[0] == runs
    # the run itself stored no mind's readings: it says where they are
    code, _, err = cli(capsys, "replay", "run:1", "--db", db)
    assert code != 0 and "stored its readings as trial run-1" in err
    assert "asaf-bdi replay run-1" in err
    # with no database at all, --no-db makes none
    code, _, _ = cli(capsys, "replay", "online-push-1", "--db", tmp_path / "none.sqlite",
                     "--no-db")
    assert code == 0 and not (tmp_path / "none.sqlite").exists()


def test_actions_lists_the_pain_events_plans_answer(capsys):
    code, out, _ = cli(capsys, "actions")
    assert code == 0
    section = out.split("pain events", 1)[1]
    for pain in ("pain ip(joint, code, level)", "pain pp(joint, code, level, interval)",
                 "pain smp(joint, code, level, diagnosis)"):
        assert pain in section


def test_a_csv_that_names_no_joint_is_the_elbow_for_every_command(capsys, tmp_path):
    from conftest import write
    data = write(tmp_path, "r.csv", "seq,time_s,value_rad\n1,0,0.5\n2,0.52,0.6\n")
    plan = write(tmp_path, "elbow.plan", 'goal seen(V);\n'
                 'on +joint("RElbowRoll", V, _) => seen(V);\n'
                 'plan seen(V) { mind.alert(info, "the elbow moved"); }\n')
    code, out, _ = cli(capsys, "run", plan, "--sensor", "replay", "--data", data)
    assert code == 0 and out.count("the elbow moved") == 2


def test_the_readmes_first_plan_runs_as_shown_and_protects(capsys, tmp_path):
    from pathlib import Path
    repo = Path(__file__).resolve().parents[1]
    readme = (repo / "README.md").read_text()
    section = readme.split("## A plan\n", 1)[1].split("\nA tour of the language:", 1)[0]
    blocks = section.split("```\n")[1::2]
    plan, shown = blocks[0], blocks[1]
    assert plan == (repo / "plans/examples/first.plan").read_text()
    command, *lines = [line for line in shown.splitlines() if line.strip() != "..."]
    assert command == "$ asaf-bdi run plans/examples/first.plan --no-db"
    import os
    here = os.getcwd()
    os.chdir(repo)  # the command as a user types it, from the clone
    try:
        code, out, _ = cli(capsys, "run", "plans/examples/first.plan", "--no-db", "--out",
                           tmp_path)
    finally:
        os.chdir(here)
    assert code == 0
    assert out.splitlines()[:len(lines)] == lines
    assert "stayed out of the faulty region" in out


def test_the_checker_knows_the_vocabulary_and_says_what_was_meant(capsys, tmp_path):
    """A misspelt warning kind, joint, belief and action are each refused at their
    file:line:col with the name that was meant."""
    from conftest import write
    plan = write(tmp_path, "typos.plan",
                 'include "asaf:spd.plan";\n'
                 'goal g(J);\n'
                 'on +warning(J, futre_pain, _) => g(J);\n'
                 'plan g(J) { mind.alrt(future_pain, "careful"); }\n'
                 'faulty_region "RElbowRol" positive low 1.5 medium 1.55 high 1.6;\n'
                 'belief warned_at(j, t);\n'
                 'goal h;\n'
                 'on +warnd_at(J, T) => h;\n'
                 'plan h { succeed; }\n'
                 'on +mind_state(constraind) => h;\n')
    code, out, _ = cli(capsys, "check", plan)
    assert code == 1
    for where, says, meant in (
            ("3:16", "warning's kind is one of none, future_pain, next_pain, in_pain, not "
                     "futre_pain", "did you mean future_pain?"),
            ("4:13", "unknown action mind.alrt", "did you mean mind.alert?"),
            ("5:1", "no installed robot has a joint 'RElbowRol'",
             "did you mean 'RElbowRoll'?"),
            ("8:5", "unknown belief warnd_at/2", "did you mean warned_at/2?"),
            ("10:16", "mind_state's state is one of constrained, unconstrained, not "
                      "constraind", "did you mean constrained?")):
        kind = "warning" if "installed robot" in says else "error"  # a replay's joint
        line = f"{plan}:{where}: {kind}: {says}"
        assert line in out, line
        assert meant in out.split(line, 1)[1].split("\n    hint: ", 1)[1].split("\n")[0]
    # a shipped plan's regions for another robot's joints are no typo
    panda = write(tmp_path, "panda_ok.plan", 'include "asaf:protective_spd.plan";\n')
    assert cli(capsys, "check", "--robot", "nao", panda)[0] == 0
    code, out, _ = cli(capsys, "actions")
    assert "; kind: none | future_pain | next_pain | in_pain" in out


def test_a_plan_that_cannot_run_is_refused_before_the_run_says_anything(capsys, tmp_path):
    from conftest import write
    plan = write(tmp_path, "broken.plan", "goal g;\non +joint(J, V, T) => g;\n"
                                          "plan g { nosuch.action(); }\n")
    code, out, err = cli(capsys, "run", plan, "--no-db", "--out", tmp_path)
    assert code == 1 and out == ""
    assert f"{plan}:3:10: error: unknown action nosuch.action" in err
    assert f"{plan}: not run: 1 error(s)" in err


def test_fmt_check_shows_what_it_would_change(capsys, tmp_path):
    from conftest import write
    plan = write(tmp_path, "ugly.plan", "goal g;\non +joint(J,V,T)=>g;\nplan g {succeed;}\n")
    code, out, _ = cli(capsys, "fmt", "--check", plan)
    assert code == 1 and f"{plan}: not in canonical form" in out
    assert "\n-on +joint(J,V,T)=>g;\n" in out and "\n+on +joint(J, V, T) => g;\n" in out
    assert plan.read_text() == "goal g;\non +joint(J,V,T)=>g;\nplan g {succeed;}\n"


def test_the_readmes_failure_example_prints_as_shown(capsys, tmp_path):
    from pathlib import Path
    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    block = readme.split("$ cat my.plan\n", 1)[1].split("```", 1)[0]
    plan_text, rest = block.split("$ asaf-bdi replay online-push-1 --plan my.plan --no-db\n")
    (tmp_path / "my.plan").write_text(plan_text)
    import os
    here = os.getcwd()
    os.chdir(tmp_path)
    try:
        code, _, err = cli(capsys, "replay", "online-push-1", "--plan", "my.plan", "--no-db")
    finally:
        os.chdir(here)
    assert code == 0
    assert [line for line in err.splitlines() if line.startswith("my.plan")] == \
        rest.strip().splitlines()


def test_the_four_mistakes_check_once_missed_are_each_caught_with_the_name_meant(
        capsys, tmp_path):
    """The misses of the newcomer's exercise: a warning kind, an alert level, a joint and
    a stiffness out of its range, each said at its file:line:col."""
    from conftest import write
    plan = write(tmp_path, "misses.plan",
                 'include "asaf:asaf.plan";\n'
                 'faulty_region "RElbowRol" positive low 1.5521 medium 1.5621 high 1.6621;\n'
                 'goal careful(J);\n'
                 'on +warning(J, futre_pain, _) => careful(J);\n'
                 'plan careful(J) {\n'
                 '    mind.alert(futur_pain, "Careful");\n'
                 '    body.set_stiffness("RArm", 2.0);\n'
                 '    mind.reassess(J, upheld);\n'
                 '    mind.reassess(J, uphold);\n'
                 '    mind.alert(route, "a level of my own");\n'
                 '}\n')
    code, out, _ = cli(capsys, "check", plan)
    assert code == 1
    for where, kind, says, meant in (
            ("4:16", "error", "warning's kind is one of", "did you mean future_pain?"),
            ("6:16", "warning", "level futur_pain of mind.alert is none of those with a "
                                "meaning", "did you mean future_pain?"),
            ("7:32", "error", "argument stiffness of body.set_stiffness must be from 0 to 1",
             "body.set_stiffness(names: text, stiffness: number 0..1)"),
            ("9:22", "error", "outcome of mind.reassess is one of upheld, renewed, "
                              "withdrawn, not uphold", "did you mean upheld?"),
            ("2:1", "warning", "no installed robot has a joint 'RElbowRol'",
             "did you mean 'RElbowRoll'?")):
        line = f"{plan}:{where}: {kind}: {says}"
        assert line in out, (line, out)
        assert meant in out.split(line, 1)[1].split("\n    hint: ", 1)[1].split("\n")[0]
    assert out.count("error:") == 3 and out.count("warning:") == 2  # `route` is fine
    code, out, _ = cli(capsys, "actions")
    assert "mind.reassess(joint: string, outcome: atom upheld|renewed|withdrawn)" in out
    assert "mind.alert(level: atom, text: string)\n" in out
    assert "with a meaning: level: info, future_pain, next_pain, in_pain, stop_now, " in out


def test_run_replay_and_test_refuse_the_same_slip_in_a_faulty_region(capsys, tmp_path):
    from pathlib import Path
    from conftest import write
    first = (Path(__file__).resolve().parents[1] / "plans/examples/first.plan").read_text()
    plan = write(tmp_path, "slip.plan", first.replace('"RElbowRoll"', '"RElbowRol"'))
    said = (f"{plan}:4:1: faulty_region 'RElbowRol' names no joint of an installed robot "
            f"or of this run; did you mean 'RElbowRoll'?")
    for argv in (("run", plan, "--no-db", "--out", tmp_path),
                 ("replay", "online-push-1", "--plan", plan, "--no-db"),
                 ("test", plan, "--examples", "5", "--out", tmp_path)):
        code, out, err = cli(capsys, *argv)
        assert code == 1 and said in err, (argv, err)
        assert "Stop Now" not in out and "held on" not in out
    # with no region at all, each runs: the elbow is judged by the NAO's own region
    plan = write(tmp_path, "none.plan", first.replace(
        'faulty_region "RElbowRoll" positive low 1.5521 medium 1.5621 high 1.6621;\n', ""))
    code, out, _ = cli(capsys, "run", plan, "--no-db", "--out", tmp_path)
    assert code == 0 and "stayed out of the faulty region" in out
    code, out, err = cli(capsys, "replay", "online-push-1", "--plan", plan, "--no-db")
    assert code == 0 and "Stop Now at seq" in out
    assert "none.plan declares no faulty_region for RElbowRoll; the mind judges it by the " \
           "nao robot's manifest" in err
    code, out, err = cli(capsys, "test", plan, "--examples", "5", "--out", tmp_path)
    assert code == 0 and "3 of 3 properties held" in out


def test_the_summary_tells_the_minds_prediction_from_what_the_robot_said(capsys, tmp_path):
    from pathlib import Path
    from conftest import write
    first = (Path(__file__).resolve().parents[1] / "plans/examples/first.plan").read_text()
    quiet = write(tmp_path, "quiet.plan",
                  first.replace('mind.alert(stop_now, "Stop now");', "succeed;"))
    code, out, _ = cli(capsys, "run", quiet, "--no-db", "--out", tmp_path)
    assert code == 0
    assert "  the mind predicted future pain at 1.90 s; the robot said nothing\n" in out
    assert "the robot said:" not in out


def test_runs_lists_filters_and_deletes_what_is_stored_and_the_api_does_the_same(
        capsys, tmp_path, monkeypatch):
    import asaf_bdi
    db = tmp_path / "runs.sqlite"
    monkeypatch.chdir(tmp_path)
    assert cli(capsys, "runs", "--db", db)[1].startswith("no stored runs in ")
    assert cli(capsys, "replay", "online-push-1", "--db", db)[0] == 0
    assert cli(capsys, "replay", "pm-push-up", "--db", db)[0] == 0
    assert cli(capsys, "run", "--no-mind", "--db", db)[0] == 0  # a recorded trial, run-3
    code, out, _ = cli(capsys, "runs", "--db", db)
    lines = out.splitlines()
    assert code == 0 and lines[0].split()[:4] == ["run", "started", "status", "source"]
    assert [line.split()[0] for line in lines[1:4]] == ["3", "2", "1"]  # newest first
    assert "3 run(s) in" in lines[4]
    assert "out/run-3" in lines[1]  # run wrote its report there
    code, out, _ = cli(capsys, "runs", "--db", db, "--model", "pain-matrix", "--json")
    rows = [json.loads(line) for line in out.splitlines()]
    assert [(r["id"], r["source"], r["model"], r["stop_seq"]) for r in rows] == \
        [(2, "pm-push-up", "pain_matrix", 13)]
    assert [r["id"] for r in asaf_bdi.runs(db, source="online")] == [1]
    # report writes where run writes: out/run-N
    code, out, _ = cli(capsys, "report", "1", "--db", db)
    assert code == 0 and "wrote out/run-1/report.md" in out
    assert (tmp_path / "out/run-1/joint_predictions.png").is_file()
    assert asaf_bdi.report_run(2, db=db)[0] == Path("out/run-2/report.md")
    assert asaf_bdi.plot_run(2, tmp_path / "p.png", db=db) == tmp_path / "p.png"
    with pytest.raises(ValueError, match="run 3 ran without the mind"):
        asaf_bdi.plot_run("last", db=db)
    code, _, err = cli(capsys, "report", "3", "--db", db)
    assert code == 1 and "asaf-bdi replay run-3 feeds them to the mind" in err
    code, _, err = cli(capsys, "report", "9", "--db", db)
    assert code == 1 and "asaf-bdi runs lists those stored" in err
    # delete: the run, its rows and the trial it recorded
    code, out, _ = cli(capsys, "runs", "--db", db, "--delete", "3")
    assert code == 0 and f"deleted run 3 from {db}" in out
    assert "run-3" not in cli(capsys, "trials", "--db", db)[1]
    con = sqlite3.connect(db)
    assert con.execute("SELECT count(*) FROM beliefs WHERE run_id = 3").fetchone()[0] == 0
    assert asaf_bdi.delete_runs([1, 7], db=db) == [1]
    assert con.execute("SELECT count(*) FROM beliefs WHERE run_id = 1").fetchone()[0] == 0
    assert [r["id"] for r in asaf_bdi.runs(db)] == [2]
    code, _, err = cli(capsys, "runs", "--db", db, "--delete", "8")
    assert code == 1 and "no run 8 in" in err


def test_fmt_is_a_function_too(tmp_path):
    import asaf_bdi
    assert asaf_bdi.fmt(text="goal g;\nplan g {succeed;}\n") == "goal g;\n\nplan g {\n    succeed;\n}\n"
    with pytest.raises(asaf_bdi.PlanError) as refused:
        asaf_bdi.fmt(text="goal g\n")
    assert "<string>:1:6: error: unexpected end of file" in str(refused.value)


def test_run_trace_writes_every_cycle_of_any_run_and_json_says_what_it_streams(
        capsys, tmp_path):
    import jsonschema

    from asaf_bdi.resources import shipped
    schema = json.loads((shipped("schema") / "trace.schema.json").read_text())
    trace = tmp_path / "push.jsonl"
    code, out, _ = cli(capsys, "run", "--no-db", "--out", tmp_path, "--json", "--trace", trace)
    assert code == 0
    readings = [json.loads(line) for line in out.splitlines()]
    assert "seq" in readings[0] and "report" in readings[-1]  # a record a reading, a summary
    cycles = [json.loads(line) for line in trace.read_text().splitlines()]
    assert len(cycles) > len(readings) - 1 and {c["agent"] for c in cycles} == {"nao-mind"}
    for c in cycles[:50]:
        jsonschema.validate(c, schema)
    assert [c["cycle"] for c in cycles] == list(range(1, len(cycles) + 1))
    # the replay sensor's --json is the trace itself; --trace sends it to the file
    data = str(Path(__file__).resolve().parents[1] / "plans/examples/online-push-1.csv")
    plan = str(Path(__file__).resolve().parents[1] / "plans/examples/elbow_guard.plan")
    code, out, _ = cli(capsys, "run", plan, "--sensor", "replay", "--data", data, "--json",
                       "--trace", tmp_path / "guard.jsonl")
    assert code == 0 and list(json.loads(out)) == ["summary"]
    assert len((tmp_path / "guard.jsonl").read_text().splitlines()) == \
        json.loads(out)["summary"]["cycles"]
    code, out, err = cli(capsys, "run", "--no-db", "--trace", tmp_path / "no" / "t.jsonl")
    assert code == 1 and out == "" and "--trace" in err and "cannot write" in err
    with pytest.raises(SystemExit):
        cli(capsys, "run", "--help")
    assert "one record per reading the mind perceived" in \
        " ".join(capsys.readouterr().out.split())


@pytest.mark.parametrize("robot", ["nao", "panda"])
def test_new_writes_a_response_that_checks_clean_holds_its_properties_and_protects(
        capsys, tmp_path, robot):
    monkeypatch_dir = tmp_path / robot
    code, out, _ = cli(capsys, "new", "my_guard", "--robot", robot, "--dir", monkeypatch_dir)
    plan, props = monkeypatch_dir / "my_guard.plan", monkeypatch_dir / "my_guard_properties.py"
    assert code == 0 and f"wrote {plan}" in out and plan.is_file() and props.is_file()
    code, out, err = cli(capsys, "check", plan)
    assert code == 0 and "no problems" in out, err
    assert cli(capsys, "fmt", "--check", plan)[0] == 0  # written in canonical form
    code, out, _ = cli(capsys, "test", plan, "--properties", props, "--examples", "15",
                       "--out", tmp_path / "fails")
    held = 6 if robot == "nao" else 5  # the elbow's push property is the NAO's
    assert code == 0 and f"{held} of {held} properties held" in out, out
    code, out, _ = cli(capsys, "run", plan, "--robot", robot, "--no-db", "--out",
                       tmp_path / "out")
    assert code == 0 and "stayed out of the faulty region" in out, out
    # it never overwrites unless told
    code, _, err = cli(capsys, "new", "my_guard", "--robot", robot, "--dir", monkeypatch_dir)
    assert code == 1 and "exists; choose another NAME, or --force" in err


def test_new_refuses_what_it_cannot_write(capsys, tmp_path):
    code, _, err = cli(capsys, "new", "My-Guard", "--dir", tmp_path)
    assert code == 1 and "lower case letters, digits and _" in err
    code, _, err = cli(capsys, "new", "g", "--joint", "RElbowRol", "--dir", tmp_path)
    assert code == 1 and "no joint 'RElbowRol'; did you mean 'RElbowRoll'?" in err
    code, _, err = cli(capsys, "new", "g", "--joint", "RWristYaw", "--dir", tmp_path)
    assert code == 1 and "gives RWristYaw no faulty region" in err
    assert list(tmp_path.iterdir()) == []


def test_plans_include_from_named_roots_and_never_leave_them(capsys, tmp_path, monkeypatch):
    from conftest import write
    lab, me = tmp_path / "lab", tmp_path / "me"
    lab.mkdir()
    me.mkdir()
    write(lab, "guards.plan", "goal g;\nplan g { succeed; }\n")
    write(tmp_path, "secret.plan", "goal s;\n")
    plan = write(me, "uses.plan", 'include "lab:guards.plan";\n'
                 'include "panda:panda_reflex.plan";\non +joint(J, V, T) => g;\n')
    code, out, err = cli(capsys, "--plans", f"lab={lab}", "check", plan)
    assert code == 0, out + err
    monkeypatch.setenv("ASAF_BDI_PLANS", f"lab={lab}")
    assert cli(capsys, "check", plan)[0] == 0
    escape = write(me, "escape.plan", 'include "lab:../secret.plan";\n')
    code, out, _ = cli(capsys, "check", escape)
    assert code == 1 and f"{escape}:1:1: error: include 'lab:../secret.plan' leaves the " \
                         "plan root lab" in out
    monkeypatch.delenv("ASAF_BDI_PLANS")
    unknown = write(me, "unknown.plan", 'include "shared:x.plan";\n')
    code, out, _ = cli(capsys, "check", unknown)
    assert code == 1 and "no plan root 'shared'" in out and "--plans shared=DIR" in out
    code, _, err = cli(capsys, "--plans", "lab", "check", plan)
    assert code == 1 and "a plan root is NAME=DIR, not 'lab'" in err


def test_a_long_benchmark_says_how_far_it_is_and_about_how_long_is_left():
    import io

    from asaf_bdi.parallel import Progress, Serial

    class Log(io.StringIO):
        def isatty(self):
            return False

    class Terminal(Log):
        def isatty(self):
            return True
    now = [0.0]
    log = Log()
    p = Progress(100, stream=log, every_s=30.0, clock=lambda: now[0])
    for _ in range(50):  # 1 s a job: nothing written before 30 s have passed
        now[0] += 1.0
        p.add()
    assert log.getvalue().splitlines() == ["  30 of 100 episodes (30%), 30 s so far, about "
                                           "1 m 10 s left"]
    p.note("  row one: done")
    assert log.getvalue().splitlines()[-1] == \
        "  row one: done (50 of 100 episodes (50%), 50 s so far, about 50 s left)"
    assert "\r" not in log.getvalue()  # a log gets whole lines only
    # a terminal gets one line, kept up to date in place
    term = Terminal()
    p = Progress(4, stream=term, clock=lambda: now[0])
    with Serial() as run:
        run.on_done = p.add
        assert run.map(lambda x: (now.__setitem__(0, now[0] + 1), x * 2)[1], [1, 2, 3, 4]) == \
            [2, 4, 6, 8]
    assert term.getvalue().count("\r") == 4 and term.getvalue().rstrip().endswith(
        "4 of 4 episodes (100%), 4 s so far")


def test_the_second_monitored_joint_is_in_the_summary_and_has_its_plot(capsys, tmp_path):
    code, out, _ = cli(capsys, "run", "--joints", "RElbowRoll,RShoulderPitch", "--no-db",
                       "--out", tmp_path)
    assert code == 0
    line = next(x for x in out.splitlines() if "RShoulderPitch (also monitored)" in x)
    s = json.loads((tmp_path / "hand-push-seed0" / "summary.json").read_text())
    o = s["other_joints"]["RShoulderPitch"]
    assert f"{o['readings']} readings, from {o['least_rad']:.4f} to " \
           f"{o['greatest_rad']:.4f} rad" in line
    assert o["readings"] > 100 and o["least_rad"] <= o["greatest_rad"]
    assert o["faulty_region_lows_rad"] == [1.385669, -1.38313]  # asaf.plan's (Table 6.66)
    assert "stayed out of its faulty region" in line and o["in_region_readings"] == 0
    assert (tmp_path / "hand-push-seed0" / "RShoulderPitch.png").stat().st_size > 10_000
    assert "RShoulderPitch.png" in out.splitlines()[-1]


def test_pytest_collects_a_plans_properties_one_item_each_with_the_shrunk_example(
        tmp_path):
    import subprocess
    import sys
    from importlib.metadata import entry_points
    assert [ep.value for ep in entry_points(group="pytest11") if ep.name == "asaf_bdi"] == \
        ["asaf_bdi.pytest_plugin"]  # installed with asaf-bdi
    from conftest import write
    gentle = (Path(__file__).resolve().parents[1] / "plans/examples/gentle_guard.plan")
    write(tmp_path, "guard.plan", gentle.read_text())
    write(tmp_path, "guard_properties.py",
          "from asaf_bdi import testing as t\n\n\n"
          "@t.prop(t.rest())\n"
          "def quiet_at_rest(run):\n"
          "    assert run.stop_now is None\n\n\n"
          "@t.prop(t.push(speed=(1.0, 3.0)))\n"
          "def never_stops(run):\n"
          "    assert run.stop_now is None, 'it stopped'\n")
    write(tmp_path, "lonely_properties.py", "raise SystemExit('never collected')\n")
    done = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                           "--asaf-examples", "10", "-rA", str(tmp_path)],
                          capture_output=True, text=True, cwd=tmp_path, timeout=600)
    out = done.stdout
    assert done.returncode == 1, out + done.stderr
    assert "PASSED guard_properties.py::quiet_at_rest" in out
    assert "PASSED guard_properties.py::no_unhandled_failure" in out  # the defaults too
    assert "FAILED guard_properties.py::never_stops" in out
    assert "never_stops does not hold for guard.plan (spd): it stopped" in out
    assert "seq,time_s,value_rad" in out and "smallest example: rest at" in out
    assert "4 passed" in out.splitlines()[-1] and "1 failed" in out.splitlines()[-1]
    assert "lonely" not in out


def test_a_manifest_names_the_atoms_of_its_percepts_and_actions(capsys, tmp_path):
    from conftest import write
    manifest = write(tmp_path, "door.yaml",
                     "robot: door\n"
                     "percepts:\n"
                     "  - {name: door, params: [state], values: {state: [open, closed]},\n"
                     "     doc: The door.}\n"
                     "actions:\n"
                     "  - name: door.move\n"
                     "    params: [{name: to, type: atom, values: [open, closed]},\n"
                     "             {name: tone, type: atom, known: [beep, chime]}]\n"
                     "    doc: Move the door.\n")
    plan = write(tmp_path, "door.plan",
                 "goal g;\non +door(closd) => g;\n"
                 "plan g { door.move(opne, beep); door.move(open, chme); "
                 "door.move(closed, gong); }\n")
    code, out, _ = cli(capsys, "check", "--manifest", manifest, plan)
    assert code == 1
    assert f"{plan}:2:10: error: door's state is one of open, closed, not closd" in out
    assert f"{plan}:3:20: error: to of door.move is one of open, closed, not opne" in out
    assert f"{plan}:3:49: warning: tone chme of door.move is none of those with a meaning" \
        in out
    said = [x for x in out.splitlines() if ": error: " in x or ": warning: " in x]
    assert len(said) == 3 and out.count("did you mean") == 3  # gong: a tone of its own
    bad = write(tmp_path, "bad.yaml", "robot: door\nactions:\n  - name: door.move\n"
                "    params: [{name: to, type: number, values: [open]}]\n    doc: x\n")
    code, _, err = cli(capsys, "check", "--manifest", bad, plan)
    assert code == 1 and f"{bad}:4:" in err and "values is a list of the atoms" in err
