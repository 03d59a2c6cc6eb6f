"""Trace records built lazily read as the dicts the schema describes, whenever they are
read, and write the same JSON whichever encoder writes them."""

from __future__ import annotations

import io
import json

from conftest import Probe, make_agent
from hypothesis import given, settings
from hypothesis import strategies as st

from asaf_bdi.core import trace as T

PLAN = """
belief seen(v);
goal react(V); goal recover(V);
on +reading(V) => react(V);
on +reading(V) if V > 2 => react(V * 2) priority 1;
on -!react(V) => recover(V);
plan react(V) if V > 3 { +seen(V); test.ok(V); any { test.bad(V); test.later(V); } }
plan react(V) { -seen(_); test.ok(V); test.bad(V); }
plan recover(V) { test.ok(V); }
"""


def _run(values, sink):
    probe = Probe()
    agent = make_agent(PLAN, probe, seed=1, trace=sink)
    for i, v in enumerate(values):
        agent.push_percept("reading", (v,), time=float(i))
        agent.run_until_idle()
        for h in probe.pending:
            h.succeed()
        probe.pending.clear()
        agent.run_until_idle()
    return agent


@settings(max_examples=60, deadline=None)
@given(st.lists(st.integers(0, 6), max_size=8))
def test_a_lazy_record_reads_as_the_dict_read_at_once(values):
    """A record kept raw and read after the run equals the one a dict sink got during
    it: what the raw entries point at does not change."""
    now: list = []
    _run(values, now.append)
    kept = T.TraceRecorder()
    _run(values, kept)
    assert [rec.to_dict() for rec in kept] == now
    assert all(set(rec) == set(now[0]) for rec in kept) if now else True
    for rec, d in zip(kept, now):
        assert rec["steps"] == d["steps"] and rec["cycle"] == d["cycle"]


def test_json_lines_are_the_same_with_orjson_and_without(monkeypatch):
    fast, plain = io.StringIO(), io.StringIO()
    _run([1, 4, 5], T.JsonLinesWriter(fast))
    monkeypatch.setattr(T, "_dumps", lambda: json.dumps)
    _run([1, 4, 5], T.JsonLinesWriter(plain))
    assert [json.loads(x) for x in fast.getvalue().splitlines()] == \
        [json.loads(x) for x in plain.getvalue().splitlines()]
    assert len(plain.getvalue().splitlines()) > 5
