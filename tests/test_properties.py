"""Invariants of the language and the reasoning cycle, for any input (hypothesis)."""

from __future__ import annotations

import json
import os
import re

from conftest import Probe, make_agent
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from strategies import KEYWORDS, modules

from asaf_bdi.lang import ast as A
from asaf_bdi.lang.formatter import fmt
from asaf_bdi.lang.parser import parse
from asaf_bdi.program import load_string

SETTINGS = settings(max_examples=int(os.environ.get("ASAF_EXAMPLES", "150")), deadline=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


# (1) the formatter's output parses back to the same program -------------------------

@SETTINGS
@given(modules)
def test_parse_of_fmt_is_identity(module):
    text = fmt(module)
    parsed, diags = parse(text, "gen.plan")
    assert diags == [], text + "\n" + "\n".join(d.render() for d in diags)
    assert parsed == module
    assert fmt(parsed) == text  # and formatting is idempotent


# (2) AND/OR semantics -----------------------------------------------------------------

@st.composite
def and_or_trees(draw, depth=0):
    """A plan body node: all/any blocks over ok/bad actions, succeed and fail, each
    maybe guarded by a constant."""
    guard = draw(st.sampled_from([None, None, True, False]))
    if depth < 3 and draw(st.booleans()):
        kids = draw(st.lists(and_or_trees(depth + 1), min_size=0, max_size=4))
        return ("block", draw(st.sampled_from(["all", "any"])), kids, guard)
    return ("leaf", draw(st.sampled_from(["ok", "bad", "succeed", "fail"])), guard)


def to_ast(tree, counter):
    guard = None if tree[-1] is None else A.Bool(tree[-1])
    if tree[0] == "block":
        return A.Block(tree[1], tuple(to_ast(k, counter) for k in tree[2]), guard)
    kind = tree[1]
    if kind in ("ok", "bad"):
        counter[0] += 1
        return A.Action(f"test.{kind}", (A.Num(counter[0]),), guard)
    return A.Succeed(guard) if kind == "succeed" else A.Fail(None, guard)


def reference(node, log) -> bool:
    """What all/any mean, as plainly as it can be said."""
    if node.guard is not None and not node.guard.value:
        return False
    if isinstance(node, A.Block):
        if node.kind == "all":
            return all(reference(k, log) for k in node.body)  # all() stops at the first False
        return any(reference(k, log) for k in node.body)  # any() stops at the first True
    if isinstance(node, A.Action):
        log.append(node.args[0].value)
        return node.name == "test.ok"
    return isinstance(node, A.Succeed)


@SETTINGS
@given(st.lists(and_or_trees(), min_size=0, max_size=4))
def test_all_and_any_semantics(trees):
    counter = [0]
    body = tuple(to_ast(t, counter) for t in trees)
    plan = A.Plan(A.Lit("g"), body)
    program = A.Module((A.GoalDecl("g"), A.Pair(A.Trigger("+", A.Lit("reading", (A.Var("_"),))),
                                                 A.Lit("g")), plan))
    probe = Probe()
    agent = make_agent(fmt(program), probe)
    agent.push_percept("reading", (1,))
    agent.run_until_idle()
    expected_log: list = []
    expected_ok = reference(A.Block("all", body), expected_log)
    assert [c[1] for c in probe.calls] == expected_log
    assert (agent.unhandled_failures == []) == expected_ok


# (3) event-goal pairs: adopted once per matching event, served by priority -------------

@SETTINGS
@given(st.lists(st.tuples(st.integers(-3, 3), st.one_of(st.none(), st.integers(0, 5))),
                min_size=1, max_size=6),
       st.lists(st.integers(0, 5), min_size=1, max_size=4))
def test_pairs_adopt_once_and_serve_by_priority(pairs, readings):
    lines = []
    for k, (prio, threshold) in enumerate(pairs):
        cond = f" if V > {threshold}" if threshold is not None else ""
        lines.append(f"goal g{k}(V); on +reading(V){cond} => g{k}(V) priority {prio};"
                     f" plan g{k}(V) {{ test.ok({k}); }}")
    probe = Probe()
    records: list = []
    agent = make_agent("\n".join(lines), probe, trace=records.append)
    # readings replace each other (reading/1 has key 0): push distinct ones in one cycle
    for i, v in enumerate(readings):
        agent.push_percept("reading", (v + i * 10,))
    agent.run_until_idle()
    adopted = [a for r in records for a in r["adopted"]]
    selected = [s for r in records for s in r["selected"]]
    values = [v + i * 10 for i, v in enumerate(readings)]
    expected = []
    arrival = 0
    for v in values:
        for k, (prio, threshold) in enumerate(pairs):
            if threshold is None or v > threshold:
                expected.append((-prio, arrival, k, v))
                arrival += 1
    assert len(adopted) == len(expected)  # every match adopts its goal exactly once
    order = [(int(s["goal"][1:s["goal"].index("(")]), s["goal"]) for s in selected]
    assert [k for k, _ in order] == [k for _, _, k, _ in sorted(expected)]
    assert len(selected) == len(expected)


# (4) same percepts + same seed => the same trace ---------------------------------------

DETERMINISM_PLAN = """
belief seen(v);
goal react(V);
on +reading(V) => react(V);
on +reading(V) if V > 2 => react(V * 2) priority 1;
plan react(V) if random() > 0.5 { +seen(V); test.ok(V); any { test.bad(V); test.later(V); } }
plan react(V) { -seen(_); test.ok(random_int(0, 1000)); }
"""


@SETTINGS
@given(st.lists(st.integers(0, 5), max_size=8), st.integers(0, 2**32))
def test_same_percepts_and_seed_give_the_same_trace(readings, seed):
    def trace():
        probe = Probe()
        records: list = []
        agent = make_agent(DETERMINISM_PLAN, probe, seed=seed, trace=records.append)
        for i, v in enumerate(readings):
            agent.push_percept("reading", (v,), time=float(i))
            agent.run_until_idle()
            for h in probe.pending:  # complete the waiting actions: odd values fail
                if h.args[0] % 2:
                    h.fail("odd")
                else:
                    h.succeed()
            probe.pending.clear()
            agent.run_until_idle()
        return json.dumps(records, sort_keys=True), probe.calls
    assert trace() == trace()


# (5) no action runs unless an intention for a selected goal ran it ---------------------

@SETTINGS
@given(st.lists(and_or_trees(), min_size=1, max_size=3), st.lists(st.integers(0, 5), max_size=5),
       st.integers(0, 5))
def test_actions_run_only_inside_selected_intentions(trees, readings, threshold):
    counter = [0]
    body = tuple(to_ast(t, counter) for t in trees)
    program = A.Module((
        A.GoalDecl("g", ("V",)),
        A.Pair(A.Trigger("+", A.Lit("reading", (A.Var("V"),))), A.Lit("g", (A.Var("V"),)),
               A.Binary(">", A.Var("V"), A.Num(threshold))),
        A.Plan(A.Lit("g", (A.Var("V"),)), body)))
    probe = Probe()
    records: list = []
    agent = make_agent(fmt(program), probe, trace=records.append)
    for v in readings:
        agent.push_percept("reading", (v,))
        agent.run_until_idle()
    started: set = set()
    traced = []
    for r in records:
        started |= {s["intention"] for s in r["selected"]}
        for a in r["actions"]:
            assert a["intention"] in started, "an action ran outside any selected intention"
            traced.append((a["name"].split(".")[1], a["args"][0], a["intention"]))
    assert [(c[0], c[1], c[2]) for c in probe.calls] == traced
    if not any(v > threshold for v in readings):
        assert probe.calls == []


# (6) the parser and checker answer any text with diagnostics ----------------------------

VALID = """belief prev(v);
goal g(V);
on +reading(V) if prev(P) and V > P => g(V) priority 2;
plan g(V) { let X = V * 2; any { [X > 3] test.ok(X); succeed; } -+prev(V); }
"""


@SETTINGS
@given(st.text(max_size=300))
def test_checker_never_crashes_on_arbitrary_text(text):
    prog = load_string(text, Probe().registry(), file="any.plan")
    for d in prog.diagnostics:
        assert d.line >= 0 and d.message


@SETTINGS
@given(st.lists(st.tuples(st.integers(0, len(VALID)), st.integers(0, 5),
                          st.text(alphabet="(){};[]!+-~=><.,\"#aZ_1 \n", max_size=3)),
                max_size=4))
def test_checker_never_crashes_on_mutated_programs(edits):
    text = VALID
    for at, cut, insert in edits:
        at = min(at, len(text))
        text = text[:at] + insert + text[at + cut:]
    prog = load_string(text, Probe().registry(), file="mutated.plan")
    for d in prog.diagnostics:
        assert d.render()


# (7) the fast LALR engine reads every text as Lark's parser does ---------------------

@SETTINGS
@given(modules)
def test_engine_and_lark_agree_on_every_generated_program(module):
    from lark_reference import engine, outcome, reference
    text = fmt(module)
    assert outcome(engine, text) == outcome(reference, text)


@SETTINGS
@given(st.lists(st.tuples(st.integers(0, len(VALID)), st.integers(0, 5),
                          st.text(alphabet="(){};[]!+-~=><.,\"#aZ_1 \n", max_size=3)),
                max_size=4))
def test_engine_and_lark_agree_on_mutated_programs(edits):
    """The same items and positions when both accept a text, the first error at the same
    place when both refuse it. The one difference by design: the engine reads a keyword
    glued to a name (`beliefb`) as one word and refuses it, where Lark reads `belief b`."""
    from lark_reference import engine, outcome, reference
    text = VALID
    for at, cut, insert in edits:
        at = min(at, len(text))
        text = text[:at] + insert + text[at + cut:]
    ours, lark = outcome(engine, text), outcome(reference, text)
    if ours != lark:  # then the engine refused a word that Lark split in two
        assert ours[0] == "error", (text, ours, lark)
        word = re.match(r"[A-Za-z0-9_.]*", text.split("\n")[ours[1] - 1][ours[2] - 1:]).group()
        assert "." in word or any(word.startswith(k) and word != k for k in KEYWORDS), \
            (text, ours, lark)


# (8) maintenance conditions: reassessed whenever the beliefs they read change ----------

MAINTAINED = """
goal work(N);
on +reading(V) if V > 0 => work(V);
plan work(N) while reading(X) and X > 0 {
    test.ok(N);
    test.later(N);
    any { test.bad(N); test.ok(N); }
    test.later(N);
    test.ok(N);
}
"""


@SETTINGS
@given(st.lists(st.one_of(st.integers(-2, 3).map(lambda v: ("reading", v)),
                          st.integers(1, 4).map(lambda n: ("cycles", n)),
                          st.sampled_from([("succeed", None), ("fail", None)])),
                max_size=14))
def test_no_intention_steps_while_its_maintenance_condition_is_false(schedule):
    """Percepts arrive while intentions run or wait, in any order; every action a
    maintained plan starts is started while its condition holds."""
    seen = []  # the reading each action saw, read from the agent when it was called

    class Watching(Probe):
        def registry(self):
            reg = super().registry()
            for name in ("test.ok", "test.bad", "test.later"):
                def watched(ctx, i, real=reg.impls[name]):
                    seen.append(ctx.agent.value_of("reading"))
                    return real(ctx, i)
                reg.impls[name] = watched
            return reg
    probe = Watching()
    records: list = []
    agent = make_agent(MAINTAINED, probe, trace=records.append)
    for what, value in schedule:
        if what == "reading":
            agent.push_percept("reading", (value,))
        elif what == "cycles":
            for _ in range(value):
                agent.cycle()
        else:  # the oldest pending action completes
            for h in probe.pending:
                if not h.done:
                    h.succeed() if what == "succeed" else h.fail("no")
                    break
    agent.run_until_idle()
    assert all(v is not None and v > 0 for v in seen), (schedule, seen)
    reading = agent.value_of("reading")
    live = {i for i, _ in agent.waiting.values()} | set(agent.runnable)
    if reading is None or reading <= 0:
        assert not live  # nothing is left pursuing a goal whose condition is false
    dropped = [f for r in records for f in r["failures"] if f["error"] == "dropped"]
    assert all("maintenance condition `reading(X) and X > 0` no longer holds" in f["message"]
               for f in dropped)


@SETTINGS
@given(st.lists(and_or_trees(), min_size=0, max_size=4))
def test_a_maintenance_condition_that_holds_throughout_changes_nothing(trees):
    def run(maintain):
        counter = [0]
        body = tuple(to_ast(t, counter) for t in trees)
        plan = A.Plan(A.Lit("g"), body, maintain=maintain)
        program = A.Module((A.GoalDecl("g"),
                            A.Pair(A.Trigger("+", A.Lit("reading", (A.Var("_"),))), A.Lit("g")),
                            plan))
        probe, records = Probe(), []
        agent = make_agent(fmt(program), probe, trace=records.append)
        agent.push_percept("reading", (1,))
        agent.run_until_idle()
        return probe.calls, list(agent.unhandled_failures), json.dumps(records)
    held = A.Lit("reading", (A.Var("_"),))
    assert run(held) == run(None)


# (9) a float's text is its repr, whichever encoder made it ----------------------------

@settings(max_examples=3000, deadline=None)
@given(st.one_of(st.floats(allow_nan=False, allow_infinity=False),
                 st.floats(min_value=1e-4, max_value=1e16, allow_nan=False),
                 st.floats(min_value=-1e16, max_value=-1e-4, allow_nan=False),
                 st.integers(-10**6, 10**6).map(float),
                 st.tuples(st.integers(-10**7, 10**7), st.integers(0, 8))
                 .map(lambda t: round(t[0] / 10 ** t[1], t[1]))))
def test_a_floats_text_is_its_repr(x):
    from asaf_bdi.core import values
    assert values.float_text(x) == repr(x)
    assert values.show(x) == repr(x)


def test_the_fast_float_text_is_the_one_tested():
    """The property above checks orjson's texts where the test set-up installs it (the
    ``fast`` extra); without it, float_text is repr itself."""
    import importlib.util
    from asaf_bdi.core import values
    assert (values._JSON_FLOAT is not None) == (importlib.util.find_spec("orjson") is not None)
