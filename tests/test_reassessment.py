"""The first recommendation, held and reassessed (Sec. 4.1.3; docs/rules.md, section 1):
a Future Pain's constraint is held, not acted on, and the next reading whose warning
differs upholds, renews or withdraws it, in both profiles, on the thesis's own trials."""

from __future__ import annotations

import json
import re
import sqlite3
from pathlib import Path

import pytest
from hypothesis import given, settings, strategies as st

from asaf_bdi.database import Database
from asaf_bdi.plugins.replay_episode import replay
from conftest import cli, make_agent, write

REPO = Path(__file__).resolve().parents[1]
THESIS_PUSHES = ["online-push-1", "online-push-2", "online-push-3", "online-push-4",
                 "online-push-5", "offline-push-1", "offline-push-2", "offline-push-3",
                 "offline-push-4", "offline-push-5", "pm-push-up", "empathy-pm-up"]


def notes(records):
    """(seq, joint, what, interval) of every hold and reassessment, in order."""
    return [(r["seq"], n["joint"], n.get("reassessed", "held"), n["interval"])
            for r in records for n in r.get("reassessment", ())]


def test_the_thesiss_spd_case_holds_the_constraint_and_the_next_reading_upholds_it():
    """Tables 6.35-6.36 (online push trial 1): the Future Pain at interval 4 recommends
    Constrained, the Goals only alert, and the Next Pain that follows upholds it."""
    records = replay("online-push-1").records
    by = {r["seq"]: r for r in records}
    assert notes(records) == [(7, "RElbowRoll", "held", 4), (8, "RElbowRoll", "upheld", 4)]
    assert by[7]["mind_state"] == "unconstrained"
    assert [a["name"] for a in by[7]["actions"]] == ["mind.hold", "mind.alert"]
    assert by[8]["reassessment"][0]["held_at"] == 7 and by[8]["reassessment"][0]["by"] == \
        "next_pain"
    assert by[8]["mind_state"] == "constrained" and by[8]["stop_now"]


def test_the_thesiss_pain_matrix_case_keeps_the_mind_unchanged_at_cycle_12():
    """Sec. 6.2.2: at cycle 12 "no need to make any change to the state of the Robot
    Mind"; at 13 the Matrix's Next Pain constrains it (Tables 6.64-6.65)."""
    records = replay("pm-push-up").records
    by = {r["seq"]: r for r in records}
    assert notes(records) == [(12, "RShoulderPitch", "held", 3),
                              (13, "RShoulderPitch", "upheld", 3)]
    assert by[12]["mind_state"] == "unconstrained" and by[13]["mind_state"] == "constrained"


def test_a_future_pain_that_moves_closer_renews_what_is_held():
    records = replay("offline-push-5").records
    assert [(s, w, i) for s, _, w, i in notes(records)] == [
        (10, "held", 4), (12, "renewed", 4), (12, "held", 3), (13, "renewed", 3),
        (13, "held", 2), (14, "upheld", 2)]


def test_replay_prints_each_hold_and_reassessment_and_the_database_keeps_them(capsys,
                                                                              tmp_path):
    db = tmp_path / "r.sqlite"
    code, out, _ = cli(capsys, "replay", "pm-push-up", "--db", db)
    assert code == 0
    lines = out.splitlines()
    at12 = next(i for i, line in enumerate(lines) if line.startswith("  12 "))
    assert lines[at12 + 1].strip() == \
        "(first recommendation held: constrained with future pain at interval 3)"
    assert lines[at12 + 3].strip() == ("(reassessed: constrained with future pain at "
                                       "interval 3, held at reading 12: upheld at a reading "
                                       "of next pain)")
    # docs/asaf.md shows this output as it is
    doc = (REPO / "docs/asaf.md").read_text()
    assert "\n".join(lines[at12:at12 + 5]) in doc
    con = sqlite3.connect(db)
    rows = con.execute("SELECT seq, reassessment FROM recommendations WHERE reassessment "
                       "IS NOT NULL ORDER BY seq").fetchall()
    assert [(seq, [n.get("reassessed", "held") for n in json.loads(text)])
            for seq, text in rows] == [(12, ["held"]), (13, ["upheld"])]
    code, _, _ = cli(capsys, "report", "last", "--db", db, "--out", tmp_path / "rep")
    md = (tmp_path / "rep" / "report.md").read_text()
    assert "First recommendation" in md
    assert "upheld at a reading of next pain" in md


def test_a_push_that_stops_short_withdraws_the_held_recommendation(capsys, tmp_path):
    f = write(tmp_path, "short.csv", "seq,time_s,value_rad\n1,0,0.2\n2,0.52,0.4\n3,1.04,0.6\n"
              "4,1.56,0.8\n5,2.08,1.0\n6,2.60,1.2\n7,3.12,1.2\n8,3.64,1.2\n")
    code, out, _ = cli(capsys, "replay", f, "--joint", "RElbowRoll", "--json", "--no-db")
    assert code == 0
    records = [json.loads(line) for line in out.splitlines()][:-1]
    assert [(s, w, i) for s, _, w, i in notes(records)] == [
        (4, "held", 4), (5, "renewed", 4), (5, "held", 3), (6, "renewed", 3), (6, "held", 2),
        (7, "withdrawn", 2)]
    assert records[6]["reassessment"][0]["by"] == "none"
    assert {r["mind_state"] for r in records} == {"unconstrained"}
    assert not any(r["stop_now"] for r in records)


@pytest.mark.parametrize("profile", ["thesis", "protective"])
def test_every_thesis_push_settles_what_it_holds_once_and_holds_nothing_while_constrained(
        profile):
    for trial in THESIS_PUSHES:
        res = replay(trial, profile=profile, halt=False,
                     exteroceptive=trial.startswith("empathy"))
        assert not any(r.get("failures") for r in res.records), trial
        _check_sequence(res.records, trial)


def _check_sequence(records, label):
    """Holds and reassessments alternate per joint, and no reading ends with a
    recommendation held while the mind is constrained."""
    held: dict = {}
    for r in records:
        for n in r.get("reassessment", ()):
            j = n["joint"]
            if "reassessed" in n:
                assert j in held, (label, r["seq"], "reassessed with nothing held")
                assert n["held_at"] == held.pop(j), (label, r["seq"])
            else:
                assert j not in held, (label, r["seq"], "held twice")
                held[j] = r["seq"]
        if r["mind_state"] == "constrained":
            assert not held, (label, r["seq"], "held while constrained")


@settings(max_examples=40, deadline=None)
@given(steps=st.lists(st.floats(-0.15, 0.3), min_size=4, max_size=24),
       profile=st.sampled_from(["thesis", "protective"]))
def test_property_holds_and_reassessments_alternate_on_any_push(tmp_path_factory, steps,
                                                                profile):
    """Whatever the readings, each held recommendation is settled once, by a later
    reading, and none stays held while the mind is constrained."""
    folder = tmp_path_factory.mktemp("push")
    value, lines = 0.05, ["seq,time_s,value_rad"]
    for i, step in enumerate(steps):
        value = min(1.5, max(0.01, value + step))
        lines.append(f"{i + 1},{0.52 * i:.2f},{value:.5f}")
    f = write(folder, "push.csv", "\n".join(lines) + "\n")
    res = replay(str(f), joint="RElbowRoll", profile=profile, halt=False)
    assert not any(r.get("failures") for r in res.records)
    _check_sequence(res.records, "push")


HOLD_PLAN = """
goal go(N);
on +reading(N) => go(N);
plan go(1) { mind.hold("RElbowRoll", constrained, future_pain, 4); }
plan go(2) { mind.hold("RElbowRoll", constrained, future_pain, 3); }
plan go(3) { let O = maybe; mind.reassess("RElbowRoll", O); }
plan go(4) { mind.reassess("RElbowRoll", upheld); }
plan go(5) { mind.reassess("RElbowRoll", upheld); }
"""


def test_the_mind_holds_one_recommendation_a_joint_and_settles_only_what_it_holds(probe):
    # (an outcome outside the set is refused by the checker as a constant, and by the
    # action when a variable brings it, as at reading 3)
    agent = make_agent(HOLD_PLAN, probe)
    for n in range(1, 6):
        agent.push_percept("reading", (n,), time=float(n))
        agent.run_until_idle()
    messages = [f["message"] for f in agent.unhandled_failures.since(0)]
    assert messages == [
        "a recommendation for RElbowRoll is already held (constrained, future_pain, 4): "
        "reassess it first",
        "no outcome maybe; outcomes: upheld, renewed, withdrawn",
        "no recommendation is held for RElbowRoll"]
    assert agent.beliefs_of("held") == []


def test_a_database_an_older_asaf_bdi_seeded_takes_the_shipped_trials(tmp_path):
    """The Pain Matrix trials were once labelled the elbow: a database seeded then is
    corrected when it is opened, and a trial the user recorded is left alone."""
    path = tmp_path / "old.sqlite"
    db = Database(path)
    with db.conn:
        db.conn.execute("UPDATE trials SET joint = 'RElbowRoll' WHERE id = 'pm-push-up'")
        db.conn.execute("UPDATE trial_readings SET value_rad = 1.61526 WHERE "
                        "trial_id = 'pm-push-up' AND seq = 13")
        db.conn.execute("DELETE FROM faulty_regions WHERE model = 'pain_matrix'")
        db.conn.execute("INSERT INTO trials VALUES ('run-7', 'online', 'push', 'spd', "
                        "'RElbowRoll', 'asaf-bdi run --no-mind', NULL)")
        db.conn.execute("INSERT INTO trial_readings VALUES ('run-7', 1, 0.0, 0.25)")
        db.conn.execute("UPDATE shipped SET sha256 = 'older'")
    db.close()
    db = Database(path)
    assert db.trial("pm-push-up")["joint"] == "RShoulderPitch"
    assert db.trial_readings("pm-push-up")[-1][2] == -1.61526
    assert db.conn.execute("SELECT count(*) FROM faulty_regions WHERE model = "
                           "'pain_matrix'").fetchone()[0] > 0
    assert db.trial_readings("run-7") == [(1, 0.0, 0.25)]
    assert re.fullmatch(r"[0-9a-f]{64}", db.conn.execute(
        "SELECT sha256 FROM shipped").fetchone()[0])
    records = replay("pm-push-up", db=db).records
    assert records[-1]["seq"] == 13 and records[-1]["stop_now"]


# ---- the thesis profile's AND-OR override and attention (Sec. 4.1.3, 7.1.4)

INSTANT = ("seq,time_s,value_rad\n" + "".join(
    f"{i},{0.52 * (i - 1):.2f},{v}\n" for i, v in enumerate(
        [0.30, 0.40, 0.50, 0.60, 0.70, 0.80, 0.90, 1.00, 1.10, 1.20, 1.30, 1.55, 1.55,
         1.20, 0.90, 0.70, 0.60, 0.60, 0.60, 0.60, 0.60, 0.60], 1)))


def test_an_instant_change_while_a_constraint_is_held_overrides_the_slow_path(tmp_path):
    """The elbow under the thesis's Pain Matrix: Future Pain at 11 (held), then a step of
    0.25 rad after steps of 0.1 (instant) to 1.55, still below medium: the Matrix waits,
    the AND-OR function does not, and upholds the held constraint with Stop Now."""
    f = write(tmp_path, "instant.csv", INSTANT)
    records = replay(str(f), model="pain_matrix", joint="RElbowRoll").records
    by = {r["seq"]: r for r in records}
    assert by[12]["change"] == "instant" and by[11]["change"] == "gradual"
    assert by[12]["warning"] == "future_pain" and by[12]["stop_now"]
    assert [n["reassessed"] for n in by[12]["reassessment"]] == ["upheld"]
    assert records[-1]["seq"] == 12  # the replay halts on it
    # the same readings without the override: the Matrix alone decides nothing there
    plan = write(tmp_path, "no_override.plan",
                 'include "asaf:pain_matrix_responses.plan";\ninclude "asaf:nao.plan";\n'
                 'param booster = 0.000856642;\nparam prediction_period_s = 0.52;\n')
    slow = {r["seq"]: r for r in replay(str(f), model="pain_matrix", joint="RElbowRoll",
                                        plan=str(plan), halt=False).records}
    assert not slow[12]["stop_now"] and "change" not in slow[12]


def test_a_step_back_is_never_instant(tmp_path):
    f = write(tmp_path, "back.csv", INSTANT)
    records = replay(str(f), model="pain_matrix", joint="RElbowRoll", halt=False).records
    by = {r["seq"]: r for r in records}
    assert by[14]["value"] < by[13]["value"] and by[14]["change"] == "gradual"


def test_the_thesis_mind_releases_itself_and_draws_a_new_awareness_after_the_danger(tmp_path):
    """thesis_attention.plan: the CDV stays put while unconstrained (the thesis's tables),
    Stop Now constrains it to region 1, and 2 s after the last danger the mind releases
    itself and sets its awareness to a random state again (Sec. 7.1.4)."""
    f = write(tmp_path, "instant.csv", INSTANT)
    records = replay(str(f), model="pain_matrix", joint="RElbowRoll", halt=False).records
    by = {r["seq"]: r for r in records}
    assert {by[s]["cdv"] for s in range(1, 12)} == {by[1]["cdv"]}  # no exploring before
    assert by[12]["mind_state"] == "constrained" and by[12]["region"] == 1
    released = [r["seq"] for r in records if any(a["name"] == "mind.release"
                                                 for a in r["actions"])]
    assert released == [20]  # 16 was the first reading out of danger, 2.08 s before
    assert [a["name"] for a in by[20]["actions"]] == ["mind.release", "mind.explore"]
    assert by[20]["mind_state"] == "unconstrained" and by[20]["region"] != 1
    for r in records[20:]:
        assert r["cdv"] == by[20]["cdv"]


def test_the_thesis_trials_keep_one_awareness_until_stop_now():
    """Tables 6.34, 6.40, 6.62: one CDV through a trial until Stop Now."""
    for trial in THESIS_PUSHES:
        records = replay(trial, exteroceptive=trial.startswith("empathy")).records
        before = [r["cdv"] for r in records if r["mind_state"] == "unconstrained"]
        assert len(set(before)) == 1, trial


TIMER_PLAN = """
belief rang(n);
goal go(N);
goal ring;
on +reading(N) => go(N);
plan go(1) { mind.start_timer(calm, 1.0); }
plan go(2) { succeed; }
plan go(3) { mind.start_timer(calm, 1.0); }
plan go(4) { mind.stop_timer(calm); }
plan go(N) { succeed; }
on +elapsed(calm) => ring;
plan ring { +rang(1); }
"""


def test_a_timer_elapses_at_the_first_reading_after_its_time_and_a_stopped_one_never():
    from asaf_bdi.asaf import actions as mind_actions
    from conftest import Probe
    agent = make_agent(TIMER_PLAN, Probe())
    seen = []
    for n, t in ((1, 0.0), (2, 0.6), (5, 1.2)):
        mind_actions.tick(agent, t)
        agent.push_percept("reading", (n,), time=t)
        agent.run_until_idle()
        seen.append((agent.believes("timer", (mind_actions.Atom("calm"),)),
                     agent.believes("elapsed", (mind_actions.Atom("calm"),))))
    assert seen == [(True, False), (True, False), (False, True)]
    assert agent.beliefs_of("rang") == [(1,)]
    # started again: elapsed goes; stopped: it never elapses
    for n, t in ((3, 2.0), (4, 2.5), (6, 4.0)):
        mind_actions.tick(agent, t)
        agent.push_percept("reading", (n,), time=t)
        agent.run_until_idle()
    assert not agent.believes("elapsed", (mind_actions.Atom("calm"),))
    assert not agent.believes("timer", (mind_actions.Atom("calm"),))
    assert agent.beliefs_of("rang") == [(1,)]
