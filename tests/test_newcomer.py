"""What a new user trips over (issue 31): options named in full, --no-db that only stops
storing, a stored run that says where its readings are, `actions` listing what plans can
answer, one joint for a CSV that names none, the README's first plan running as shown,
and a checker that knows the robot's vocabulary."""

from __future__ import annotations

import sqlite3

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
