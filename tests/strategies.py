"""Hypothesis strategies: plan-language ASTs that satisfy the parser's invariants."""

from __future__ import annotations

import re

from hypothesis import strategies as st

from asaf_bdi.lang import ast as A
from asaf_bdi.lang.parser import grammar_text

# Every word the grammar uses as a keyword; generated names avoid them all.
KEYWORDS = set(re.findall(r'"([a-z_]+)"', grammar_text()))

names = st.from_regex(r"[a-z][a-z0-9_]{0,6}", fullmatch=True).filter(lambda s: s not in KEYWORDS)
var_names = st.one_of(st.from_regex(r"[A-Z][A-Za-z0-9_]{0,5}", fullmatch=True),
                      st.from_regex(r"_[A-Za-z0-9][A-Za-z0-9_]{0,4}", fullmatch=True))
qnames = st.builds(lambda a, b: f"{a}.{b}", names, names)
texts = st.text(alphabet=st.characters(blacklist_categories=("Cs",)), max_size=12)
numbers = st.one_of(st.integers(min_value=0, max_value=10**12),
                    st.floats(min_value=0, max_value=1e12, allow_nan=False, allow_infinity=False))
states = st.sampled_from([None, "current", "prediction", "special"])

BINARY_OPS = ["or", "and", "==", "!=", "<", "<=", ">", ">=", "+", "-", "*", "/", "%"]


def _literal(children):
    return st.builds(A.Lit, names, st.one_of(st.none(), st.lists(children, max_size=3).map(tuple)),
                     states)


leaves = st.one_of(
    st.builds(A.Num, numbers),
    st.builds(A.Str, texts),
    st.builds(A.Bool, st.booleans()),
    st.builds(A.Var, st.one_of(var_names, st.just("_"))),
    st.builds(A.Lit, names),
)

exprs = st.recursive(
    leaves,
    lambda kids: st.one_of(
        st.builds(A.Unary, st.sampled_from(["-", "not"]), kids),
        st.builds(A.Binary, st.sampled_from(BINARY_OPS), kids, kids),
        _literal(kids),
    ),
    max_leaves=8,
)

literals = _literal(exprs)
plain_literals = st.builds(A.Lit, names, st.one_of(st.none(), st.lists(exprs, max_size=3).map(tuple)))
guards = st.one_of(st.none(), exprs)

simple_nodes = st.one_of(
    st.builds(A.SubGoal, literals, guards),
    st.builds(A.Update, st.sampled_from(["+", "-", "-+"]), literals, guards),
    st.builds(A.Action, qnames, st.lists(exprs, max_size=3).map(tuple), guards),
    st.builds(A.Let, var_names, exprs, guards),
    st.builds(A.Succeed, guards),
    st.builds(A.Fail, st.one_of(st.none(), exprs), guards),
)

nodes = st.recursive(
    simple_nodes,
    lambda kids: st.builds(A.Block, st.sampled_from(["all", "any"]),
                           st.lists(kids, max_size=4).map(tuple), guards),
    max_leaves=10,
)

params = st.lists(st.one_of(names, var_names), max_size=3).map(tuple)


@st.composite
def goal_decls(draw):
    achieve = draw(st.one_of(st.none(), exprs))
    retry = draw(st.one_of(st.none(), st.integers(0, 9))) if achieve is not None else None
    return A.GoalDecl(draw(names), draw(params), achieve, retry, maintain=draw(guards))


@st.composite
def triggers(draw):
    kind = draw(st.sampled_from(["+", "-", "~", "+!", "-!", "pain", "message"]))
    lit = draw(literals if kind in ("+", "-", "~") else plain_literals)
    error = sender = None
    if kind in ("+!", "-!") and draw(st.booleans()):
        error = tuple(draw(st.lists(exprs, max_size=4)))
    if kind == "message" and draw(st.booleans()):
        sender = draw(var_names)
    return A.Trigger(kind, lit, error, sender)


items = st.one_of(
    st.builds(A.Include, texts),
    st.builds(A.BeliefDecl, names, params),
    st.builds(A.Initial, literals),
    goal_decls(),
    st.builds(A.Pair, triggers(), plain_literals, guards, st.one_of(st.none(), exprs)),
    st.builds(A.Plan, plain_literals, st.lists(nodes, max_size=4).map(tuple), guards,
              maintain=guards),
    st.builds(A.Param, names, exprs),
    st.builds(A.PainDecl, texts, st.one_of(names, var_names), st.lists(names, min_size=1,
                                                                        max_size=3).map(tuple),
              texts),
    st.builds(A.FaultyRegion, texts, names, exprs, exprs, exprs),
    st.builds(A.AwarenessRegion, st.integers(0, 999), texts, st.integers(0, 999),
              st.integers(0, 999)),
)

modules = st.lists(items, max_size=6).map(lambda xs: A.Module(tuple(xs)))
