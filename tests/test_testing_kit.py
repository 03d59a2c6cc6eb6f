"""asaf_bdi.testing and `asaf-bdi test`: the plan author's property tests."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

from hypothesis import given, settings
from hypothesis import strategies as st

from asaf_bdi import testing as t
from asaf_bdi.cli import main

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "plans" / "examples"


def test_the_shipped_example_plans_hold_their_properties(capsys):
    code = main(["test", str(EXAMPLES / "gentle_guard.plan"), "--properties",
                 str(EXAMPLES / "gentle_guard_properties.py"), "--examples", "60"])
    out = capsys.readouterr().out
    assert code == 0 and "6 of 6 properties held" in out
    for plan, held in (("elbow_guard", 6), ("repeated_warnings", 5), ("smp_maintenance", 5)):
        assert main(["test", str(EXAMPLES / f"{plan}.plan"), "--properties",
                     str(EXAMPLES / f"{plan}_properties.py"), "--examples", "40"]) == 0, plan
        assert f"{held} of {held} properties held" in capsys.readouterr().out


def test_the_example_properties_catch_the_mistakes_they_are_about(tmp_path, capsys):
    """Each example plan with one line broken fails the property about that line."""
    broken = {
        "elbow_guard": ("[Next > 1.5521 and not warned(J)]", "[Next > 1.5521]",
                        "FAIL warns_of_future_pain_at_most_once"),
        "smp_maintenance": ('on pain smp(J, "3.2", Level, damaged)', "on pain smp(J, _, _, _)",
                            "FAIL goes_limp_only_once_the_sensor_is_diagnosed_damaged"),
        "repeated_warnings": ("[N + 1 == 3]", "[N + 1 >= 1]",
                              "FAIL asks_to_slow_down_only_after_three_pains_within_the_window"),
    }
    for plan, (line, wrong, failure) in broken.items():
        text = (EXAMPLES / f"{plan}.plan").read_text()
        assert line in text, plan
        (tmp_path / f"{plan}.plan").write_text(text.replace(line, wrong))
        code = main(["test", str(tmp_path / f"{plan}.plan"), "--properties",
                     str(EXAMPLES / f"{plan}_properties.py"), "--examples", "60",
                     "--no-defaults", "--out", str(tmp_path / "out")])
        out = capsys.readouterr().out
        assert code == 1 and failure in out, (plan, out)


def test_a_failing_property_shrinks_to_a_csv_that_replays(tmp_path, capsys, monkeypatch):
    """The tutorial's draft (docs/testing.md): every new warning holds the arm."""
    draft = (EXAMPLES / "gentle_guard.plan").read_text().replace(
        "on +warning(J, W, _) if W == next_pain or W == in_pain => hold(J)",
        "on +warning(J, W, _) => hold(J)")
    assert "on +warning(J, W, _) => hold(J)" in draft
    (tmp_path / "gentle_guard.plan").write_text(draft)
    shutil.copy(EXAMPLES / "gentle_guard_properties.py", tmp_path)
    monkeypatch.chdir(tmp_path)
    code = main(["test", "gentle_guard.plan", "--properties", "gentle_guard_properties.py",
                 "--examples", "60"])
    out = capsys.readouterr().out
    assert code == 1 and "FAIL never_stiffens_at_rest: stiffened to 1.0 at seq 1" in out
    assert "FAIL no Stop Now at rest" in out and "3 of 6 properties held" in out
    csv = tmp_path / "out" / "test" / "gentle_guard-never-stiffens-at-rest.csv"
    lines = csv.read_text().splitlines()
    assert lines[0] == "seq,time_s,value_rad" and 2 <= len(lines) - 1 <= 40  # shrunk
    assert main(["replay", str(csv), "--plan", "gentle_guard.plan", "--no-db", "--json"]) == 0
    assert '"stop_seq": 1' in capsys.readouterr().out  # the same misbehaviour, replayed


def test_a_broken_properties_file_is_a_located_error(tmp_path, capsys):
    bad = tmp_path / "props.py"
    bad.write_text("from asaf_bdi import testing as t\n\n1 / 0\n")
    code = main(["test", str(EXAMPLES / "gentle_guard.plan"), "--properties", str(bad)])
    err = capsys.readouterr().err
    assert code == 1 and f"{bad}:3: the properties file failed to load: ZeroDivisionError" in err
    empty = tmp_path / "none.py"
    empty.write_text("x = 1\n")
    assert main(["test", str(EXAMPLES / "gentle_guard.plan"), "--properties", str(empty)]) == 1
    assert "no properties in it" in capsys.readouterr().err
    plan = tmp_path / "broken.plan"
    plan.write_text("plan p( {\n")
    assert main(["test", str(plan)]) == 1
    assert f"{plan}:1:" in capsys.readouterr().err


def test_the_same_seed_draws_the_same_examples():
    seen: dict = {0: [], 1: []}

    @t.prop(t.readings())
    def record(run):
        seen[key].append(run.to_csv())
    for key in (0, 1, 0):
        if key == 0 and seen[0]:
            first, seen[0] = seen[0], []
        t.verify(EXAMPLES / "gentle_guard.plan", record, examples=15, seed=key)
    assert seen[0] == first and seen[1] != first


@settings(max_examples=60, deadline=None)
@given(t.readings(faults=False))
def test_clean_readings_stay_in_range_and_in_order(rs):
    assert len(rs) >= 2
    for (s1, t1, _), (s2, t2, _) in zip(rs, rs[1:]):
        assert s2 > s1 and t2 > t1
    assert all(t.RANGE[0] <= v <= t.RANGE[1] for _, _, v in rs)


@settings(max_examples=60, deadline=None)
@given(t.with_fault(t.rest()))
def test_a_fault_keeps_the_order_and_the_mind_calls_what_cannot_be_true_special(rs):
    run = t.run(EXAMPLES / "gentle_guard.plan", rs)
    assert [r["seq"] for r in run.records] == [s for s, _, _ in rs]
    for (_, _, v), rec in zip(rs, run.records):
        if v is None or not math.isfinite(v) or not -1.6621 <= v <= 1.6621:
            assert rec["belief"] == "special"
    assert run.unhandled_failures == []
