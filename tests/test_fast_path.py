"""The untraced cycle is a fused fast path; the traced cycle, step by named step, is the
reference. For any program and percepts, the two must do the same things."""

from __future__ import annotations

import os

from conftest import Probe, make_agent
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from asaf_bdi.core.trace import TraceRecorder

SETTINGS = settings(max_examples=int(os.environ.get("ASAF_EXAMPLES", "150")), deadline=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
GOALS = 3


@st.composite
def bodies(draw, k: int, depth: int = 0) -> str:
    """A plan body for goal g<k>: actions that succeed, fail or complete later, belief
    updates, lets, guards, sub-goals of later goals, all/any blocks, succeed and fail."""
    stmts = []
    for _ in range(draw(st.integers(0, 4))):
        choice = draw(st.integers(0, 12 if depth < 2 else 10))
        later_goals = list(range(k + 1, GOALS))
        if choice <= 2:
            stmts.append(f"test.{['ok', 'bad', 'later'][choice]}(V);")
        elif choice == 3:
            stmts.append("+seen(V);")
        elif choice == 4:
            stmts.append("-seen(_);")
        elif choice == 5:
            stmts.append("-+prev(V);")
        elif choice == 6:
            stmts.append("any { all { let X = V * 2; test.ok(X); } }")
        elif choice == 7:
            stmts.append("[seen(V)] test.ok(V);")
        elif choice == 8:
            stmts.append("succeed;" if draw(st.booleans()) else "fail;")
        elif choice in (9, 10) and later_goals:
            stmts.append(f"!g{draw(st.sampled_from(later_goals))}(V + 1);")
        elif choice >= 11:
            kind = draw(st.sampled_from(["all", "any"]))
            stmts.append(f"{kind} {{ {draw(bodies(k, depth + 1))} }}")
    return " ".join(stmts)


TRIGGERS = ["+reading(V)", "+sample(N, V)", "+sample(V, N)", "+seen(V)", "-seen(V)",
            "~prev(V)"]


@st.composite
def programs(draw) -> str:
    lines = ["belief seen(v);", "belief prev(v);", "initial prev(0);"]
    lines += [f"goal g{k}(V);" for k in range(GOALS)]
    lines.append("goal recover(V);")
    for _ in range(draw(st.integers(1, 5))):
        trigger = draw(st.sampled_from(TRIGGERS))
        k = draw(st.integers(0, GOALS - 1))
        cond = draw(st.sampled_from(["", " if V > 2", " if not seen(V)", " if prev(P) and V > P"]))
        prio = draw(st.integers(-2, 2))
        pair = f"on {trigger}{cond} => g{k}(V) priority {prio};"
        if pair not in lines:
            lines.append(pair)
    if draw(st.booleans()):
        lines.append(f"on -!g{draw(st.integers(0, GOALS - 1))}(V) => recover(V);")
    lines.append("plan recover(V) { test.ok(V); }")
    for k in range(GOALS):
        if draw(st.booleans()):
            keep = draw(st.sampled_from(["", " while not seen(V)", " while prev(P) and P < 4"]))
            lines.append(f"plan g{k}(V) if V > {draw(st.integers(0, 4))}{keep} "
                         f"{{ {draw(bodies(k))} }}")
        lines.append(f"plan g{k}(V) {{ {draw(bodies(k))} }}")
    return "\n".join(lines)


# (percept name, its arguments, whether the actions waiting then complete before the next)
percepts = st.lists(st.tuples(
    st.one_of(st.tuples(st.just("reading"), st.tuples(st.integers(0, 5))),
              st.tuples(st.just("sample"), st.tuples(st.integers(0, 2), st.integers(0, 5)))),
    st.booleans()), max_size=8)


def _run(text: str, seen: list, traced, records=None):
    """``traced``: False (the fused untraced loop), True (the named steps, a dict sink),
    "cycles" (the named steps untraced, one ``cycle()`` at a time), or a sink that takes
    the raw records (the fused traced loop)."""
    probe = Probe()
    records = [] if records is None else records
    sink = records.append if traced is True else (
        None if traced in (False, "cycles") else traced)
    agent = make_agent(text, probe, seed=3, trace=sink)
    done: list = []
    agent.on_action_done = lambda *outcome: done.append((agent.cycle_no,) + outcome)
    cycles = []

    def until_idle() -> int:
        if traced != "cycles":
            return agent.run_until_idle()
        n = 0
        while n < 10_000 and not agent.idle:  # run_until_idle's default bound
            agent.cycle()
            n += 1
        return n
    for i, ((name, args), complete) in enumerate(seen):
        agent.push_percept(name, args, time=float(i))
        cycles.append(until_idle())
        if not complete:
            continue
        for h in probe.pending:  # the later actions complete: odd values fail
            if h.args and isinstance(h.args[0], int) and h.args[0] % 2:
                h.fail("odd")
            else:
                h.succeed()
        probe.pending.clear()
        cycles.append(until_idle())
    return {"calls": probe.calls, "done": done, "cycles": cycles, "cycle_no": agent.cycle_no,
            "beliefs": sorted(map(repr, agent.beliefs.all())),
            "outputs": list(agent.outputs),
            "failures": [{k: v for k, v in f.items()} for f in agent.unhandled_failures],
            "intentions": agent._next_intention, "idle": agent.idle,
            "waiting": sorted(agent.waiting)}


# an intention waiting for its action is dropped when another one breaks its `while`
DROPPED_WHILE_WAITING = """belief seen(v);
goal g0(V); goal g1(V); goal recover(V);
on +reading(V) => g0(V) priority 1;
on +reading(V) => g1(V);
on -!g0(V) => recover(V);
plan g0(V) while not seen(V) { test.later(V); test.ok(V); }
plan g1(V) { +seen(V); }
plan recover(V) { test.ok(V); }"""


# a sub-goal whose plan's `while` is already false when it is chosen is dropped before its
# first operation, though the intention was checked at this belief state before adopting it
FALSE_AT_ADOPTION = """belief seen(v); belief prev(v); initial prev(0);
goal g0(V); goal g1(V); goal g2(V); goal recover(V);
on +reading(V) => g0(V) priority 0;
on +reading(V) => g1(V) priority 0;
plan recover(V) { test.ok(V); }
plan g0(V) {  }
plan g1(V) { !g2(V + 1); }
plan g2(V) if V > 0 while prev(P) and P < 4 { test.later(V); -+prev(V); }
plan g2(V) {  }"""


@SETTINGS
@given(programs(), percepts)
@example(DROPPED_WHILE_WAITING, [(("reading", (1,)), False), (("reading", (2,)), True)])
@example(FALSE_AT_ADOPTION, [(("reading", (3,)), True), (("reading", (0,)), False),
                             (("reading", (0,)), False)])
def test_the_fast_path_does_what_the_traced_cycle_does(text, seen):
    reference: list = []
    expected = _run(text, seen, True, reference)
    assert _run(text, seen, False) == expected, text
    assert _run(text, seen, "cycles") == expected, text
    kept = TraceRecorder()  # the fused loop, traced: the same run, the same records
    assert _run(text, seen, kept) == expected, text
    assert [rec.to_dict() for rec in kept] == reference, text


KEYED = """belief seen(v);
goal on_add(N, V); goal on_remove(N, V); goal on_change(N, V); goal query(N);
on +sample(N, V) => on_add(N, V);
on -sample(N, V) => on_remove(N, V);
on ~sample(N, V) => on_change(N, V);
on +sample(N, V) if V > 2 => query(N);
plan on_add(N, V) { test.ok(100 + 10 * N + V); }
plan on_remove(N, V) { test.ok(200 + 10 * N + V); }
plan on_change(N, V) { test.ok(300 + 10 * N + V); }
plan query(N) if sample(N, V) { test.ok(400 + 10 * N + V); }
plan query(N) { test.ok(500 + N); }"""


def _keyed_run(seen: list, general: bool) -> dict:
    probe = Probe()
    records: list = []
    agent = make_agent(KEYED, probe, trace=records.append)
    key = ("current", "sample", 2)
    if general:  # the reference: every replace through BeliefBase.replace
        group, _index, raises = agent._learn_key(key)
        agent._facts[key] = (group, {}, raises)  # no bucket: never swapped
    for i, args in enumerate(seen):
        agent.push_percept("sample", args, time=float(i))
        agent.run_until_idle()
    bb = agent.beliefs
    return {"calls": probe.calls, "records": records,
            "beliefs": sorted(map(repr, bb.all())),
            "by_first": {n: sorted(bb.with_first(key, n)) for n in range(3)},
            "indexed": bb.index_of(key) is not None}


@SETTINGS
@given(st.lists(st.tuples(st.integers(0, 2), st.integers(0, 3)), max_size=12))
def test_a_keyed_percept_swapped_in_place_is_what_the_belief_base_replace_does(seen):
    """The agent swaps a keyed percept's one belief per key for the next in place (the
    group and the first-argument index); the belief base's replace is the reference:
    the same beliefs, index, events, plans and trace."""
    reference = _keyed_run(seen, True)
    fast = _keyed_run(seen, False)
    assert reference["indexed"]
    assert fast == reference
