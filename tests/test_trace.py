"""Trace records built lazily read as the dicts the schema describes, whenever they are
read, and write the same JSON whichever encoder writes them."""

from __future__ import annotations

import gc
import io
import json
import subprocess
import sys
import textwrap
from pathlib import Path

from conftest import TRACE_PLAN, Probe, feed_readings
from hypothesis import given, settings
from hypothesis import strategies as st

from asaf_bdi.core import trace as T
from asaf_bdi.core.values import Atom, show_literal, to_json



def _run(values, sink):
    return feed_readings(TRACE_PLAN, values, sink)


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
    with T.JsonLinesWriter(fast) as sink:
        _run([1, 4, 5], sink)
    monkeypatch.setattr(T, "_dumps", lambda text=True: json.dumps)
    with T.JsonLinesWriter(plain) as sink:
        _run([1, 4, 5], sink)
    assert [json.loads(x) for x in fast.getvalue().splitlines()] == \
        [json.loads(x) for x in plain.getvalue().splitlines()]
    assert len(plain.getvalue().splitlines()) > 5



def test_json_lines_are_written_a_batch_at_a_time_and_all_at_the_end(monkeypatch):
    """Held until BATCH records or WRITE_S since the batch's first have come, written
    as one write; flush() and close() write what is held, and no line is lost or
    reordered."""
    out = io.StringIO()
    writes = []
    real_write = out.write
    monkeypatch.setattr(out, "write", lambda text: writes.append(text) or real_write(text))
    sink = T.JsonLinesWriter(out)
    sink.BATCH = 3
    agent = _run([1, 4, 5, 0, 6], sink)
    total = agent.cycle_no
    assert total >= 7
    assert all(w.count("\n") == 3 for w in writes) and len(writes) == total // 3
    held = total % 3
    sink.flush()
    assert len(writes) == total // 3 + (1 if held else 0)
    sink.close()
    cycles = [json.loads(x)["cycle"] for x in out.getvalue().splitlines()]
    assert cycles == list(range(1, total + 1))

    out, clock = io.StringIO(), [100.0]
    monkeypatch.setattr(T, "_monotonic", lambda: clock[0])
    sink = T.JsonLinesWriter(out)
    sink(T.CycleTrace("a", 1, 0.0))
    clock[0] += sink.WRITE_S / 2
    sink(T.CycleTrace("a", 2, 0.0))
    assert out.getvalue() == ""  # within WRITE_S of the first: held
    clock[0] += sink.WRITE_S * 0.6
    sink(T.CycleTrace("a", 3, 0.0))
    assert [json.loads(x)["cycle"] for x in out.getvalue().splitlines()] == [1, 2, 3]


def test_json_lines_to_a_utf8_binary_stream_are_the_lines_of_a_text_one():
    """Over a binary stream the writer hands orjson's bytes on as they are (where it is
    installed): the same lines, after what was written to the stream as text before."""
    text = io.StringIO()
    with T.JsonLinesWriter(text) as sink:
        _run([1, 4, 5], sink)
        _run([0, 6], sink)
    raw = io.BytesIO()
    stream = io.TextIOWrapper(raw, encoding="utf-8", newline="")
    stream.write("before\n")
    with T.JsonLinesWriter(stream) as sink:
        assert (sink._raw is not None) == T._have_orjson()
        first = _run([1, 4, 5], sink).cycle_no
        sink.flush()
        stream.write("between\n")
        _run([0, 6], sink)
    got = raw.getvalue().decode("utf-8").splitlines()
    assert got[0] == "before" and got[1 + first] == "between"
    lines = got[1:1 + first] + got[2 + first:]
    assert [json.loads(x) for x in lines] == [json.loads(x) for x in text.getvalue().splitlines()]
    assert len(lines) > first > 3


def test_a_json_lines_writer_never_closed_still_writes_every_line(tmp_path, capsys):
    """Dropped without close(), or alive when the interpreter exits, a writer writes
    what it holds; a stream closed before it is said on stderr, with the lines lost."""
    out = io.StringIO()
    sink = T.JsonLinesWriter(out)
    cycles = _run([1, 4, 5], sink).cycle_no
    assert 0 < cycles < sink.BATCH and out.getvalue() == ""  # all of them held
    del sink
    gc.collect()
    assert [json.loads(x)["cycle"] for x in out.getvalue().splitlines()] == \
        list(range(1, cycles + 1))

    path = tmp_path / "trace.jsonl"
    script = textwrap.dedent(f"""
        import asaf_bdi
        from asaf_bdi.core.trace import JsonLinesWriter
        out = open({str(path)!r}, "w", encoding="utf-8")
        a = asaf_bdi.agent("plans/examples/elbow_guard.plan", robots=["replay"],
                           trace=JsonLinesWriter(out))
        for i in range(5):
            a.push_percept("joint", ("RElbowRoll", 1.2 + i / 100, i / 100))
            a.run_until_idle()
        print(a.cycle_no)
    """)
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          cwd=Path(__file__).resolve().parent.parent, timeout=120)
    assert done.returncode == 0, done.stderr
    lines = path.read_text(encoding="utf-8").splitlines()
    assert len(lines) == int(done.stdout) > 0 and done.stderr == ""

    closed = io.StringIO()
    sink = T.JsonLinesWriter(closed)
    _run([1, 4], sink)
    closed.close()
    del sink
    gc.collect()
    assert "trace line(s) not written: the stream was closed" in capsys.readouterr().err

def _event(ev) -> str:
    """An event's trigger as schema/trace.schema.json writes it: +b(..), -!g(..),
    message m(..) from S, pain p(..)."""
    kind, key, args, extra = ev
    if kind in ("+", "-", "~"):
        return kind + show_literal(key[0], key[1], args)
    text = show_literal("current", key[0], args)
    if kind in ("+!", "-!"):
        return kind + text
    if kind == "message":
        return f"message {text} from {extra}"
    return f"{kind} {text}"


def _lit(goal, args) -> str:
    return show_literal("current", goal, args)


# the reference formatter of each raw entry, written from the schema, entry by entry
REFERENCE = {
    T.PERCEPT: lambda key, args, t: {"belief": show_literal(key[0], key[1], args), "time": t},
    T.INBOX: lambda kind, key, args, t: {"belief": f"{kind} {_lit(key[0], args)}", "time": t},
    T.CHANGE: lambda op, key, args: {"op": op, "belief": show_literal(key[0], key[1], args)},
    T.EVENT: lambda ev: {"trigger": _event(ev)},
    T.ADOPTED: lambda at, goal, args, prio, ev: {"pair": at, "goal": _lit(goal, args),
                                                 "priority": prio, "trigger": _event(ev)},
    T.SELECTED: lambda at, goal, args, prio, intention, trigger: {
        "pair": at, "goal": _lit(goal, args), "priority": prio, "intention": intention,
        **({} if trigger is None else
           {"trigger": trigger if isinstance(trigger, str) else _event(trigger)})},
    T.STEP: lambda intention, goal, args, node, at: {"intention": intention,
                                                     "goal": _lit(goal, args), "node": node,
                                                     "at": at},
    T.ACTION: lambda intention, name, args, status, handle: {
        "intention": intention, "name": name, "args": [to_json(a) for a in args],
        "status": status, "handle": handle},
    T.FINISHED: lambda intention, goal, result: {"intention": intention,
                                                 "goal": _lit(goal[0], goal[1]),
                                                 "result": result},
}


def _formatted(rec) -> dict:
    """The reference: every raw entry through its reference formatter, in order."""
    d = {"schema": T.TRACE_SCHEMA, "agent": rec.agent, "cycle": rec.cycle, "time": rec.time}
    d.update({name: [] for name in T.FIELDS})
    for e in rec.raw():
        d[T.FIELD_OF[e[0]]].append(REFERENCE.get(e[0], lambda entry: entry)(*e[1:]))
    return d


@settings(max_examples=60, deadline=None)
@given(st.lists(st.one_of(st.integers(0, 6), st.sampled_from([0.0, -0.0, 1.0, True, 2.5])),
                max_size=8))
def test_to_dict_writes_out_what_the_entry_formatters_make(values):
    """to_dict formats every entry as the schema's reference formatters do, for the same
    numbers of every type (1, 1.0 and true read differently)."""
    kept = T.TraceRecorder()
    _run(values, kept)
    for rec in kept:
        assert rec.to_dict() == _formatted(rec)
    memo: dict = {}  # shared by every record, all kept alive: as the JSON writers share it
    for rec in kept:  # fresh CycleTraces of the same entries
        assert rec.to_dict(memo) == _formatted(rec)


def test_a_literal_reads_as_its_own_arguments_whatever_was_shown_before():
    from asaf_bdi.core.values import show_literal
    for args, text in (((1,), "p(1)"), ((1.0,), "p(1.0)"), ((True,), "p(true)"),
                       ((0.0,), "p(0.0)"), ((-0.0,), "p(-0.0)"), ((1, 1.0), "p(1, 1.0)")):
        assert show_literal("current", "p", args) == text
        assert show_literal("current", "p", tuple(list(args))) == text  # an equal tuple
    assert show_literal("special", "p", (2.5,)) == "special p(2.5)"


@given(st.lists(st.one_of(st.integers(-10**6, 10**6), st.floats(allow_nan=True),
                          st.text(max_size=6), st.booleans(), st.none(),
                          st.sampled_from(["stop_now", "future"]).map(lambda n: Atom(n))),
                max_size=4).map(tuple))
def test_action_arguments_read_as_json_dumps_writes_them(args):
    from asaf_bdi.core.values import to_json
    assert T.args_json(args) == json.dumps([to_json(a) for a in args])


@settings(max_examples=40, deadline=None)
@given(st.lists(st.integers(0, 6), max_size=8))
def test_the_writer_makes_the_columns_the_entry_readers_make(values):
    """db_writer.rows writes out the columns of steps, goals and actions; the trace's
    *_columns functions, over the raw entries, are the reference."""
    from asaf_bdi import db_writer
    kept = T.TraceRecorder()
    _run(values, kept)
    rec = {"seq": 1, "joint": "j", "time": 0.0, "value": 0.5, "belief": "current",
           "predictions": [], "pain": [], "warning": "none", "mind_state": "unconstrained",
           "cdv": 1, "region": 1}
    records = list(kept)  # read before the store gives its flat list away
    made = db_writer.rows(db_writer.reading(7, rec, kept.in_place.take()))
    assert len(kept) == 0 and kept.in_place.entries == []
    goals, steps, actions = [], [], []
    for cy in records:
        head = (7, 1, "j", cy.cycle)
        for e in cy.raw():
            field = T.FIELD_OF[e[0]]
            if field == "steps":
                steps.append(head + T.step_columns(e))
            elif field == "selected":
                goals.append(head + T.selected_columns(e))
            elif field == "actions":
                actions.append(head + T.action_columns(e))
    assert made[4:] == (goals, steps, actions)
    assert steps and goals and actions if values else True


NESTING = """
goal react(V);
on +reading(V) => react(V);
plan react(V) if V == 1 { test.other(V); test.ok(V); }
plan react(V) if V == 2 { test.ok(V); test.interrupt(V); }
plan react(V) if V == 3 { test.clear(V); test.ok(V); }
plan react(V) { test.ok(V); }
"""


def _nesting_run(values, sink, clear) -> list:
    """An agent whose actions run another agent (its records go to the same sink while
    one of the first agent's is open), raise a KeyboardInterrupt out of its cycle, or
    clear what the sink kept: the records delivered, as dicts."""
    probe = Probe()
    reg = probe.registry()
    agents: list = []

    @reg.action("test.other", (("i", "any"),), "runs the other agent to idle")
    def other(ctx, i):
        agents[1].push_percept("reading", (i + 10,))
        agents[1].run_until_idle()

    @reg.action("test.interrupt", (("i", "any"),), "Ctrl-C in the middle of a cycle")
    def interrupt(ctx, i):
        raise KeyboardInterrupt

    @reg.action("test.clear", (("i", "any"),), "the sink forgets what it kept")
    def clear_sink(ctx, i):
        clear()

    from asaf_bdi.core.agent import Agent
    from asaf_bdi.program import load_string
    prog = load_string(NESTING, reg, file="nest.plan").raise_on_errors()
    agents += [Agent(prog, reg, name="first", trace=sink),
               Agent(prog, reg, name="second", trace=sink)]
    for v in values:
        agents[0].push_percept("reading", (v,))
        try:
            agents[0].run_until_idle()
        except KeyboardInterrupt:
            pass
    return [rec.to_dict() for rec in (sink if isinstance(sink, T.TraceRecorder)
                                      else sink.kept)]


@settings(max_examples=60, deadline=None)
@given(st.lists(st.integers(0, 4), max_size=10))
def test_records_written_in_place_are_the_records_delivered(values):
    """A TraceRecorder, which the agent writes into in place, keeps what a sink handed
    each record keeps: records of an agent run from inside a cycle (held, then placed
    before the open one), none for a cycle that raised, none from before a clear()."""
    kept: list = []

    def plain(rec) -> None:  # a lazy sink handed each record
        kept.append(rec)
    plain.lazy_trace = True
    plain.kept = kept
    expected = _nesting_run(values, plain, kept.clear)
    recorder = T.TraceRecorder()
    assert _nesting_run(values, recorder, recorder.clear) == expected
    assert recorder.in_place.open_at == -1 and not recorder.in_place.held
    assert len(recorder) == len(expected)


def test_the_bytes_encoder_writes_the_text_encoders_json(monkeypatch):
    """_dumps(text=False), which the JSON lines helper writes with, gives the UTF-8 of
    what _dumps() gives, with orjson and without it."""
    import sys
    obj = {"goal": "é(1.5)", "n": [1, 2.5, None, True]}
    assert T._dumps(text=False)(obj) == T._dumps()(obj).encode()
    monkeypatch.setitem(sys.modules, "orjson", None)  # import orjson raises ImportError
    assert T._dumps(text=False)(obj) == json.dumps(obj).encode() == T._dumps()(obj).encode()
