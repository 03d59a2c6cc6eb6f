"""Protection you can trust: the AND-OR reflex, the two profiles, paced alerts and honest
reports (unhandled failures, stiffening, refused options) on replays; the simulator's
side is in test_nao_protection.py."""

from __future__ import annotations

import math
import sqlite3
from pathlib import Path

import pytest

from asaf_bdi.asaf.regions import FaultyRegion, Thresholds
from asaf_bdi.asaf.reflex import ReachBounds, reach, velocity, worst_travel
from asaf_bdi.plugins.replay_episode import replay
from asaf_bdi.cli import main
from asaf_bdi.database import Database

from conftest import cli, write

ELBOW = FaultyRegion("RElbowRoll", Thresholds(1.5521, 1.5621, 1.6621), None)
BOUNDS = ReachBounds(acceleration=9.5, speed=1.4, latency_s=0.01, margin=0.01,
                     velocity_window_s=0.05)


def csv(tmp_path: Path, values, period=0.52, name="r.csv") -> Path:
    path = tmp_path / name
    rows = ["seq,time_s,value_rad"] + [f"{i},{(i - 1) * period:.6f},{v}"
                                       for i, v in enumerate(values, start=1)]
    path.write_text("\n".join(rows) + "\n")
    return path


# ---- the kernel


def test_worst_travel_speeds_up_to_the_top_speed_then_keeps_it():
    assert worst_travel(0.0, 10.0, 1.0, 0.05) == pytest.approx(0.5 * 10 * 0.05 ** 2)
    # 0.1 s to reach 1 rad/s (0.05 rad), then 0.4 s at 1 rad/s
    assert worst_travel(0.0, 10.0, 1.0, 0.5) == pytest.approx(0.05 + 0.4)
    assert worst_travel(2.0, 10.0, 1.0, 0.5) == pytest.approx(1.0)  # already faster
    assert worst_travel(-1.0, 10.0, 1.0, 0.1) == worst_travel(0.0, 10.0, 1.0, 0.1)


def test_reach_looks_one_period_and_the_latency_ahead():
    still = reach(0.7, 0.0, BOUNDS, 0.01, ELBOW)
    assert still.region == 1 and still.within_s == pytest.approx(0.02)
    assert still.angle == pytest.approx(0.7 + 0.5 * 9.5 * 0.02 ** 2 + 0.01)
    fast = reach(1.53, 1.0, BOUNDS, 0.01, ELBOW)
    assert fast.region >= 2 and fast.angle > 1.5521
    # the same joint sampled at 0.52 s can be anywhere 0.6 rad further by the next reading
    slow = reach(0.95, 0.3, BOUNDS, 0.52, ELBOW)
    assert slow.region == 3 and slow.angle > 1.5621


def test_velocity_is_taken_over_the_window():
    times = [i * 0.01 for i in range(11)]
    values = [0.5 + 0.2 * t for t in times]
    assert velocity(times, values, 0.05) == pytest.approx(0.2)
    assert velocity(times[:1], values[:1], 0.05) == 0.0


# ---- the reflex in the plans


def test_the_reflex_fires_on_an_abrupt_change_before_prediction_has_started(tmp_path):
    data = csv(tmp_path, [0.70, 0.70, 1.30, 1.31, 1.32])
    thesis = replay(str(data))
    protective = replay(str(data), profile="protective")
    assert thesis.stop_seq is None  # prediction starts at seq 4 and sees no danger then
    assert protective.stop_seq == 3
    stop = protective.records[-1]
    assert stop["predictions"] == [] and stop["reach"]["region"] >= 2
    # the reflex stiffens first, then constrains and warns
    assert [a["name"] for a in stop["actions"]] == ["body.set_stiffness", "mind.constrain",
                                                    "mind.alert"]
    assert stop["mind_state"] == "constrained"


def test_the_reflex_stays_silent_on_a_steady_approach_prediction_catches(tmp_path):
    # 10 ms readings approaching the region at 0.5 rad/s: prediction decides first
    values = [round(0.9 + 0.005 * i, 5) for i in range(140)]
    data = csv(tmp_path, values, period=0.01)
    db = Database(tmp_path / "steady.sqlite")
    result = replay(str(data), profile="protective", db=db)
    assert result.stop_seq is not None
    stop = next(r for r in result.records if r["seq"] == result.stop_seq)
    assert stop["warning"] in ("next_pain", "in_pain")
    assert stop["value"] < 1.5521 and stop["reach"]["region"] == 1
    goals = [g for (g,) in db.conn.execute("SELECT goal FROM goals WHERE run_id = ?",
                                           (result.run_id,))]
    assert any(g.startswith("stop_now(") for g in goals)
    assert not any(g.startswith("reflex(") for g in goals)


def test_the_reflex_params_come_together(tmp_path):
    plan = write(tmp_path, "half.plan", 'include "asaf:protective_spd.plan";\n')
    replay(str(csv(tmp_path, [0.7] * 5)), plan=plan)  # the whole set: runs
    partial = write(tmp_path, "partial.plan", 'include "asaf:spd.plan";\n'
                    'param reflex_speed = 1.0;\n')
    from asaf_bdi.asaf.config import ConfigError
    with pytest.raises(ConfigError, match="reflex_acceleration"):
        replay(str(csv(tmp_path, [0.7] * 5)), plan=partial)


# ---- profiles


def test_replay_keeps_the_thesis_profile_and_stores_it(tmp_path, capsys):
    db = tmp_path / "p.sqlite"
    code, out, _ = cli(capsys, "replay", "online-push-1", "--db", db)
    assert code == 0
    assert out.splitlines()[0].startswith("asaf-bdi replay: online-push-1, model spd, profile "
                                          "thesis (")
    assert "Stop Now at seq 8" in out
    code, out, _ = cli(capsys, "replay", "online-push-1", "--db", db, "--profile", "protective")
    assert "profile protective (" in out.splitlines()[0] and "protective_spd.plan" in out
    con = sqlite3.connect(db)
    assert [p for (p,) in con.execute("SELECT profile FROM runs ORDER BY id")] == \
        ["thesis", "protective"]


def test_a_named_plan_is_the_custom_profile(tmp_path):
    plan = write(tmp_path, "mine.plan", 'include "asaf:spd.plan";\n')
    assert replay("online-push-1", plan=plan).profile == "custom"
    with pytest.raises(ValueError, match="unknown profile"):
        replay("online-push-1", profile="jumpy")


# ---- alerts a person can live with


def test_a_warning_is_not_said_again_while_it_is_being_said(tmp_path):
    # a slow approach at 10 ms whose Future Pain interval changes many times
    values = [round(0.9 + 0.004 * i, 5) for i in range(200)]
    data = csv(tmp_path, values, period=0.01)
    thesis = replay(str(data), halt=False, profile="thesis")
    protective = replay(str(data), halt=False, profile="protective")
    said = lambda res: [a for r in res.records for a in r["alerts"]]  # noqa: E731
    careful = [a for a in said(protective) if a["level"] == "future_pain"]
    assert len(careful) == 1
    assert len([a for a in said(thesis) if a["level"] == "future_pain"]) >= 3
    stops = [a for a in said(protective) if a["level"] == "stop_now"]
    assert len(stops) == 1
    after = [a for a in said(protective) if a["time"] > stops[0]["time"]]
    assert after == [], "nothing after Stop now for the same push"


def test_speaking_lasts_as_long_as_the_words(probe):
    from asaf_bdi.core.values import Atom
    from asaf_bdi.asaf import actions as mind
    from conftest import make_agent
    agent = make_agent("goal say(V);\non +reading(V) => say(V);\n"
                       'plan say(V) { mind.alert(future, "hello there"); }\n', probe)
    agent.push_percept("reading", (1,), time=2.0)
    agent.run_until_idle()
    held = ("speaking", (Atom("future"), "hello there"))
    assert agent.believes(*held)
    mind.tick(agent, 2.0 + 0.07 * 11 - 0.01)  # 11 characters at 0.07 s each
    assert agent.believes(*held)
    mind.tick(agent, 2.0 + 0.07 * 11)
    assert not agent.believes(*held)


# ---- honest reports


FAILING = {
    "fail": 'plan g(J) { fail("boom"); }',
    "divide": "plan g(J) { let X = 1 / 0; mind.alert(x, \"never\"); }",
    # a value out of the action's range, computed at run time: refused before the robot
    "refused": 'plan g(J) { let S = 2; body.set_stiffness("LLeg", S); }',
}


@pytest.mark.parametrize("kind", sorted(FAILING))
def test_replay_reports_unhandled_failures_on_stderr_once(tmp_path, capsys, kind):
    plan = write(tmp_path, "f.plan", 'include "asaf:spd.plan";\ngoal g(Joint);\n'
                 "on +joint(J, _, _) => g(J);\n" + FAILING[kind] + "\n")
    code, out, err = cli(capsys, "replay", "online-push-1", "--plan", plan, "--no-db")
    assert code == 0
    lines = err.splitlines()
    at = f"{plan}:4:{24 if kind == 'refused' else 13}"  # the statement that failed
    assert lines[0].startswith(f"{at}: unhandled failure of g(\"RElbowRoll\")")
    assert lines[-1] == f"{at}: ... and 7 more like it [{lines[0].split('[')[-1][:-1]}]"
    assert len(lines) == 2
    assert "8 unhandled failure(s), listed on stderr" in out
    code, _, _ = cli(capsys, "replay", "online-push-1", "--plan", plan, "--no-db", "--strict")
    assert code == 3


def test_the_refused_action_names_the_action_and_its_error(tmp_path, capsys):
    plan = write(tmp_path, "f.plan", 'include "asaf:spd.plan";\ngoal g(Joint);\n'
                 "on +joint(J, _, _) => g(J);\n" + FAILING["refused"] + "\n")
    _, _, err = cli(capsys, "replay", "online-push-1", "--plan", plan, "--no-db", "--json")
    assert "body.set_stiffness failed: argument stiffness must be from 0 to 1, got 2 " \
        "[wrong_arguments]" in err.splitlines()[0]
    # a constant out of the range never runs: the check says where it is
    plan.write_text(plan.read_text().replace("let S = 2; ", "").replace('"LLeg", S', '"LLeg", 2'))
    code, _, err = cli(capsys, "replay", "online-push-1", "--plan", plan, "--no-db")
    assert code == 1 and f"{plan}:4:40: error: argument stiffness of body.set_stiffness must " \
        "be from 0 to 1, not 2" in err


def test_runaway_recursion_is_reported_once_with_its_location(tmp_path, capsys):
    plan = write(tmp_path, "rec.plan", 'include "asaf:spd.plan";\ngoal g(Joint);\n'
                 "on +warning(J, future_pain, _) => g(J);\nplan g(J) { !g(J); }\n")
    code, out, _ = cli(capsys, "check", plan)
    assert code == 0 and f"{plan}:4:13: warning: plan for g/1 calls its own goal" in out
    code, _, err = cli(capsys, "replay", "online-push-1", "--plan", plan, "--no-db")
    assert err.splitlines() == [
        f"{plan}:4:13: unhandled failure of g(\"RElbowRoll\"): sub-goal g(\"RElbowRoll\") "
        "failed: more than 1000 nested goals: runaway recursion of g/1 [too_deep]"]


def test_the_checker_does_not_warn_of_recursion_that_can_end(tmp_path, capsys):
    plan = write(tmp_path, "ok.plan", 'include "asaf:spd.plan";\ngoal g(Joint);\n'
                 "on +warning(J, future_pain, _) => g(J);\n"
                 'plan g(J) if not stiffness("RArm", 1.0) { body.set_stiffness("RArm", 1.0); '
                 "!g(J); }\nplan g(J) { succeed; }\n")
    code, out, _ = cli(capsys, "check", plan)
    assert code == 0 and "recurses" not in out


def test_the_replay_sensor_reports_failures_too(tmp_path, capsys):
    plan = write(tmp_path, "f.plan", "goal g(Joint);\non +joint(J, _, _) => g(J);\n"
                 + FAILING["fail"] + "\n")
    data = csv(tmp_path, [0.1, 0.2, 0.3])
    code, _, err = cli(capsys, "run", plan, "--sensor", "replay", "--data", data, "--strict")
    assert code == 3
    assert err.splitlines()[0].startswith(f"{plan}:3:13: unhandled failure of g(\"RElbowRoll\")")
    assert err.splitlines()[-1].endswith("... and 2 more like it [fail]")


@pytest.mark.parametrize("argv, says", [
    (["run", "--period", "0"], "argument --period: must be above 0, not 0"),
    (["run", "--period", "-1"], "argument --period: must be above 0, not -1"),
    (["run", "--noise", "-1"], "argument --noise: must be at least 0, not -1"),
    (["run", "--period", "nan"], "argument --period: must be above 0, not nan"),
    (["bench", "safety", "--episodes", "0"], "argument --episodes: must be at least 1, not 0"),
    (["run", "--max-cycles", "0"], "argument --max-cycles: must be at least 1, not 0"),
    (["run", "--fault-at", "-2"], "argument --fault-at: must be at least 0, not -2"),
])
def test_impossible_options_are_refused(capsys, argv, says):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    assert says in capsys.readouterr().err


def test_a_fault_time_needs_a_fault(capsys):
    code, _, err = cli(capsys, "run", "--fault-at", "1", "--no-db")
    assert code == 1 and "--fault-at needs --fault" in err


def test_special_readings_from_nothing_are_missing():
    from asaf_bdi.asaf.special import SensorLimits, why_special
    assert why_special(None, 1.0, 0.5, 0.5, SensorLimits()).startswith("missing")
    assert why_special(math.nan, 1.0, 0.5, 0.5, SensorLimits()) == "not a finite number"


def test_a_future_pain_alert_whose_warning_is_gone_before_it_is_said_is_dropped():
    """responses.plan's alert_future carries `while warning(J, future_pain, _)`: a newer
    reading's warning, arriving before the alert was said, drops it (Sec. 4.1.3)."""
    from asaf_bdi.core.agent import Agent
    from asaf_bdi.core.values import Atom
    from asaf_bdi.plugins.discovery import build_registry
    from asaf_bdi.program import load
    from asaf_bdi.resources import shipped

    registry = build_registry(["replay"])
    program = load(shipped("plans", "spd.plan"), registry).raise_on_errors()

    def said(warnings):
        records: list = []
        agent = Agent(program, registry, trace=records.append)
        for kind in warnings:  # in one batch: read in the same cycle
            agent.push_percept("warning", ("RElbowRoll", Atom(kind), 3))
        agent.run_until_idle()
        finished = [f["result"] for r in records for f in r["finished"]
                    if f["goal"].startswith("alert_future")]
        return [o["text"] for o in agent.outputs], finished, list(agent.unhandled_failures)

    texts, finished, failures = said(["future_pain"])
    assert texts == ["Careful: my arm is moving towards a position that hurts"]
    assert finished == ["success"]
    texts, finished, failures = said(["future_pain", "none"])
    assert texts == [] and finished == ["dropped"] and failures == []
