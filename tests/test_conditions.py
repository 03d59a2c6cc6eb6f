"""Conditions find their first solution as the language defines it, for any condition and
belief base (hypothesis): the compiled search (each query's loop calling the rest of the
condition, expressions.Expressions._cond) against a reference that enumerates solutions
plainly, left to right, with the beliefs in the order they were added."""

from __future__ import annotations

import os

from conftest import Probe, make_agent
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

SETTINGS = settings(max_examples=int(os.environ.get("ASAF_EXAMPLES", "150")), deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])

VARS = ("X", "Y", "Z")
ARITY = {"p": 2, "q": 1}
OPS = ("<", "<=", "==", "!=", ">", ">=")


@st.composite
def conditions(draw, bound=frozenset(), depth=0):
    """(tree, variables bound after it): a query, a comparison of what is bound, a
    ``not``, an ``and`` or an ``or``."""
    kind = draw(st.sampled_from(["query", "query", "compare", "not", "and", "or"]
                                if depth < 3 else ["query", "compare"]))
    if kind == "compare" and not bound:
        kind = "query"
    if kind == "query":
        name = draw(st.sampled_from(sorted(ARITY)))
        terms = tuple(draw(st.sampled_from([*VARS, *VARS, "_", 0, 1, 2]))
                      for _ in range(ARITY[name]))
        return ("query", name, terms), bound | {t for t in terms if t in VARS}
    if kind == "compare":
        operand = st.sampled_from([*sorted(bound), 0, 1, 2])
        return ("compare", draw(st.sampled_from(OPS)), draw(operand), draw(operand)), bound
    if kind == "not":
        inner, _ = draw(conditions(bound, depth + 1))
        return ("not", inner), bound
    left, after_left = draw(conditions(bound, depth + 1))
    if kind == "and":
        right, after = draw(conditions(after_left, depth + 1))
        return ("and", left, right), after
    right, after_right = draw(conditions(bound, depth + 1))
    return ("or", left, right), after_left & after_right


def text(tree) -> str:
    kind = tree[0]
    if kind == "query":
        return f"{tree[1]}({', '.join(str(t) for t in tree[2])})"
    if kind == "compare":
        return f"{tree[2]} {tree[1]} {tree[3]}"
    if kind == "not":
        return f"not ({text(tree[1])})"
    return f"({text(tree[1])} {kind} {text(tree[2])})"


def bound_after(tree, bound: frozenset) -> frozenset:
    kind = tree[0]
    if kind == "query":
        return bound | {t for t in tree[2] if t in VARS}
    if kind in ("compare", "not"):
        return bound
    if kind == "and":
        return bound_after(tree[2], bound_after(tree[1], bound))
    return bound_after(tree[1], bound) & bound_after(tree[2], bound)


def solutions(tree, env: dict, beliefs: dict):
    """Every solution of ``tree`` from ``env`` (the variables bound so far), in order."""
    kind = tree[0]
    if kind == "query":
        for args in beliefs[tree[1]]:
            out = dict(env)
            for term, value in zip(tree[2], args):
                if term == "_":
                    continue
                if term in VARS and term not in out:
                    out[term] = value
                elif out.get(term, term) != value:
                    break
            else:
                yield out
    elif kind == "compare":
        a, b = (env.get(t, t) for t in tree[2:])
        holds = {"<": a < b, "<=": a <= b, "==": a == b, "!=": a != b, ">": a > b,
                 ">=": a >= b}[tree[1]]
        if holds:
            yield env
    elif kind == "not":
        if next(solutions(tree[1], env, beliefs), None) is None:
            yield env
    elif kind == "and":
        for mid in solutions(tree[1], env, beliefs):
            yield from solutions(tree[2], mid, beliefs)
    else:  # or: what only one side binds is not bound after it
        keep = bound_after(tree, frozenset(env))
        for side in tree[1:]:
            for out in solutions(side, env, beliefs):
                yield {k: v for k, v in out.items() if k in keep}


beliefs_st = st.fixed_dictionaries({
    "p": st.lists(st.tuples(st.integers(0, 2), st.integers(0, 2)), unique=True, max_size=6),
    "q": st.lists(st.tuples(st.integers(0, 2)), unique=True, max_size=3)})


def run_condition(tree, after, beliefs, where: str) -> list:
    """The ``test.ok`` calls of a program that tests ``tree`` as a plan's context
    condition (``where`` "context"), as an event-goal pair's ("pair") or as a guard
    ("guard"): "found" and the value of each variable bound after it, or "none"."""
    names = sorted(after)
    initial = "".join(f"initial {name}({', '.join(map(str, args))});\n"
                      for name in sorted(ARITY) for args in beliefs[name])
    oks = " ".join(f"test.ok({v});" for v in names)
    head = f"belief p(a, b); belief q(a);\n{initial}"
    cond = text(tree)
    if where == "context":
        plan = (f"{head}goal g;\non +reading(_) => g;\n"
                f"plan g if {cond} {{ test.ok(\"found\"); {oks} }}\n"
                f"plan g {{ test.ok(\"none\"); }}\n")
    elif where == "pair":
        params = ", ".join(names)
        goal = f"found({params})" if names else "found"
        plan = (f"{head}goal {goal}; goal none;\n"
                f"on +reading(_) if {cond} => {goal} priority 1;\n"
                f"on +reading(_) if not ({cond}) => none;\n"
                f"plan {goal} {{ test.ok(\"found\"); {oks} }}\n"
                f"plan none {{ test.ok(\"none\"); }}\n")
    else:
        plan = (f"{head}goal g;\non +reading(_) => g;\n"
                f"plan g {{ any {{ [{cond}] all {{ test.ok(\"found\"); {oks} }}\n"
                f"test.ok(\"none\"); }} }}\n")
    probe = Probe()
    agent = make_agent(plan, probe)
    agent.push_percept("reading", (0,))
    agent.run_until_idle()
    return [c[1] for c in probe.calls]


@SETTINGS
@given(conditions(), beliefs_st, st.sampled_from(["context", "pair", "guard"]))
def test_a_condition_finds_its_first_solution_in_order(cond, beliefs, where):
    """A condition, as a plan's context, an event-goal pair's or a guard, holds with its
    first solution's bindings, or does not hold when it has none."""
    tree, after = cond
    first = next(solutions(tree, {}, beliefs), None)
    want = ["none"] if first is None else ["found", *(first[v] for v in sorted(after))]
    assert run_condition(tree, after, beliefs, where) == want, (where, text(tree))
