"""Indexed matching changes what is tried, never what is chosen: pairs by their trigger's
constants, plans by their head's, queries by any ground argument (or by an equality that
follows them), and only the waiting intentions whose `while` reads a changed belief
reassessed. Each property runs generated programs and percepts twice, indexed and on the
plain paths, and holds every cycle's trace record equal."""

from __future__ import annotations

from contextlib import contextmanager

import pytest
from hypothesis import given, settings, strategies as st

from asaf_bdi.core import compile as C, cycle, queries
from asaf_bdi.core.agent import Agent
from asaf_bdi.core.compile import ByArgument
from asaf_bdi.core.trace import TraceRecorder
from asaf_bdi.core.values import Atom
from asaf_bdi.program import load_string
from conftest import Probe

NAMES = [f"k{i}" for i in range(8)]


@contextmanager
def plain_paths():
    """The plain paths: no list indexed, queries by their first argument only, every
    waiting intention reassessed at each change."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(C, "INDEX_MIN", 10 ** 9)
        mp.setattr(queries, "INDEX_ANY", False)
        mp.setattr(cycle, "REASSESS_WATCHED", False)
        yield


GOALS = {"g": "g(K, V)", "h": "h(K, V)", "w": "w(K)", "note": "note(K, V)"}


def program(pairs, plans, extra=""):
    """The declarations, ``pairs``, ``plans`` and ``extra``, and a last plan that
    succeeds for each goal no other plan serves."""
    body = "".join(pairs) + "".join(plans) + extra
    last = "".join(f"plan {head} {{ succeed; }}\n" for name, head in GOALS.items()
                   if f"plan {name}(" not in body)
    return ("belief mode(a, b);\nbelief level(a);\n"
            + "".join(f"goal {head};\n" for head in GOALS.values()) + body + last)


@st.composite
def programs(draw):
    pairs, plans = [], []
    for i in range(draw(st.integers(4, 14))):
        shape = draw(st.sampled_from(["const", "const", "var", "fold", "while"]))
        k = draw(st.sampled_from(NAMES))
        p = draw(st.integers(0, 3))
        if shape == "const":
            pairs.append(f"on +sample({k}, V) => g({k}, V) priority {p};\n")
        elif shape == "var":
            pairs.append(f"on +sample(K, V) if V > 0.{draw(st.integers(1, 8))} => "
                         f"h(K, V) priority {p};\n")
        elif shape == "fold":
            pairs.append(f"on +sample(K, V) if mode(M, K) and M == {k} => note(K, V) "
                         f"priority {p};\n")
        else:
            pairs.append(f"on +sample({k}, V) if V > 0.5 => w({k});\n")
    for i in range(draw(st.integers(4, 14))):
        shape = draw(st.sampled_from(["const", "const", "var", "query"]))
        k = draw(st.sampled_from(NAMES))
        n = 100 * i + draw(st.integers(0, 99))  # no two plans alike (a duplicate is refused)
        if shape == "const":
            plans.append(f"plan g({k}, V) {{ test.ok({n}); +mode({k}, {k}); }}\n")
        elif shape == "var":
            plans.append(f"plan g(K, V) if V > 0.{draw(st.integers(1, 8))} "
                         f"{{ test.ok({n}); -mode(_, K); }}\n")
        else:
            plans.append(f"plan g(K, V) if mode(X, K) and {n} > 0 {{ test.ok(X); }}\n")
    # no two pairs alike (a duplicate is refused): one of each trigger and goal
    pairs = list({t.split(" priority")[0]: t for t in pairs}.values())
    extra = ("plan g(K, V) { succeed; }\n"
             "plan h(K, V) if mode(X, K) and X == K { test.ok(K); }\n"
             "plan h(K, V) { +mode(K, K); }\n"
             "plan note(K, V) { test.ok(V); }\n"
             "plan w(K) while sample(K, V) and V > 0.3 { test.later(K); test.ok(K); }\n"
             "plan w(K) { succeed; }\n")
    return pairs, plans, extra


def run(text: str, inputs: list) -> list:
    """Every cycle's trace record, and every action called, for ``inputs``: percepts
    (name, value) and "done" (the oldest pending action completes)."""
    probe = Probe()
    reg = probe.registry()
    prog = load_string(text, reg, file="test.plan")
    prog.raise_on_errors()
    trace = TraceRecorder()
    agent = Agent(prog, reg, seed=3, trace=trace, name="t")
    for item in inputs:
        if item == "done":
            if probe.pending:
                probe.pending.pop(0).succeed()
        else:
            name, value = item
            agent.push_percept("sample", (Atom(name), value))
        agent.run_until_idle()
    return [r.to_dict() for r in trace] + [("calls", [c[:2] for c in probe.calls])]


inputs = st.lists(st.one_of(st.tuples(st.sampled_from(NAMES),
                                      st.sampled_from([0.1, 0.4, 0.6, 0.95])),
                            st.just("done")), min_size=1, max_size=30)


@settings(max_examples=60, deadline=None)
@given(programs(), inputs)
def test_the_indexed_and_the_plain_paths_decide_alike(prog, feed):
    pairs, plans, extra = prog
    text = program(pairs, plans, extra)
    indexed = run(text, feed)
    with plain_paths():
        plain = run(text, feed)
    assert indexed == plain


def test_many_constant_pairs_and_plans_are_indexed_and_in_program_order():
    pairs = [f"on +sample(k{i % 8}, V) => {'g' if i < 8 else 'note'}(k{i % 8}, V);\n"
             for i in range(16)]
    pairs.insert(5, "on +sample(K, V) => h(K, V);\n")
    plans = [f"plan g(k{i % 8}, V) {{ test.ok({i}); }}\n" for i in range(20)]
    text = program(pairs, plans, "plan h(K, V) { test.ok(K); }\nplan note(K, V) { succeed; }\n")
    reg = Probe().registry()
    compiled = Agent(load_string(text, reg, file="test.plan").raise_on_errors(), reg).program
    on = compiled.pairs[("+", ("current", "sample", 2))]
    assert isinstance(on, ByArgument) and on.pos == 0
    got = on.candidates((Atom("k3"), 0.5))
    assert [p.index for p in got] == sorted(p.index for p in got)  # program order
    assert [p.text for p in got] == [p.text for p in on if p.text.startswith(
        ("+sample(k3", "+sample(K"))]
    assert on.candidates((Atom("zz"), 0.5)) == on.rest and len(on.rest) == 1
    assert on.candidates(([1], 0.5)) is on  # unhashable: every pair, as without the index
    g = compiled.plans[("g", 2)]
    assert isinstance(g, ByArgument)
    assert g.candidates((Atom("k3"), 0.1)) == [p for p in g if p.text == "g(k3, V)"]
    assert len(g.candidates((Atom("k3"), 0.1))) == 3  # k3 at plans 3, 11 and 19


@pytest.mark.parametrize("shape", ["later argument", "folded equality"])
def test_a_query_looks_its_beliefs_up_by_the_argument_it_knows(shape):
    cond = "mode(X, K)" if shape == "later argument" else "mode(K2, X) and K2 == K"
    text = program(["on +sample(K, V) => h(K, V);\n"],
                   [f"plan h(K, V) if {cond} {{ test.ok(X); }}\n", "plan h(K, V) { succeed; }\n"])
    probe = Probe()
    reg = probe.registry()
    prog = load_string(text, reg, file="test.plan")
    prog.raise_on_errors()
    agent = Agent(prog, reg, seed=0)
    for i in range(50):
        agent.beliefs.add(("current", "mode", 2), (Atom(f"x{i}"), Atom(f"k{i % 5}")))
        agent.beliefs.add(("current", "mode", 2), (Atom(f"k{i % 5}"), Atom(f"x{i}")))
    pos = 1 if shape == "later argument" else 0
    assert agent.beliefs.index_at(("current", "mode", 2), pos) is not None
    agent.push_percept("sample", (Atom("k2"), 0.5))
    agent.run_until_idle()
    # the first belief in the order added: mode(x2, k2) for the first, mode(k2, x2) for
    # the second
    assert [str(c[1]) for c in probe.calls] == ["x2"]


@pytest.mark.parametrize("watched", [True, False])
def test_a_change_reassesses_only_the_waiting_intentions_that_read_it(watched):
    beliefs = "".join(f"belief stop{i}(a);\n" for i in range(8))
    plans = "".join(f"plan w(k{i}) while not stop{i}(_) {{ test.later({i}); }}\n"
                    for i in range(8))
    text = program(["on +sample(K, V) => w(K);\n"], [plans], beliefs)
    probe = Probe()
    reg = probe.registry()
    agent = Agent(load_string(text, reg, file="test.plan").raise_on_errors(), reg, seed=0)
    for name in NAMES:
        agent.push_percept("sample", (Atom(name), 0.9))
        agent.run_until_idle()
    assert len(agent.waiting) == len(NAMES)
    checked = []  # the plan whose `while` was evaluated, by its constant
    for plan in agent.program.plans[("w", 1)]:
        if plan.maintain is not None:
            plan.maintain = (lambda env, real=plan.maintain, name=plan.text:
                             checked.append(name[2:4]) or real(env))
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(cycle, "REASSESS_WATCHED", watched)
        agent.beliefs.add(("current", "stop3", 1), (Atom("now"),))
        agent.push_percept("reading", (1.0,))  # a cycle, which sees the change
        agent.run_until_idle()
    assert checked == (["k3"] if watched else NAMES)  # the plain path checks them all
    assert len(agent.waiting) == len(NAMES) - 1  # w(k3) dropped, on either path
