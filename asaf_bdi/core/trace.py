"""Trace records, built lazily: one :class:`CycleTrace` per reasoning cycle.

While a cycle runs, its steps add *raw* entries to the record's one flat list: an
entry's code, then the plain values its formatter needs (the intention's id, a goal's
name and argument tuple, an instruction's text and place, the pair's place, the event),
never text made for it. The text (goal literals, event triggers, action arguments as
JSON) is made only when someone reads the record: ``rec["steps"]``, ``rec.to_dict()``,
``json.dumps(rec.to_dict())``. A record that no one reads costs a list. What the raw
entries point at does not change after the cycle (goals, events and argument tuples are
immutable), so a record read later reads as it would have then.

A trace sink is a callable. One that says ``lazy_trace = True`` (:class:`TraceRecorder`,
:class:`JsonLinesWriter`) gets the CycleTrace itself; any other gets the record's dict,
as schema/trace.schema.json describes it.
"""

from __future__ import annotations

import json
import math
import sys
import weakref
from array import array
from collections.abc import Mapping, Sequence
from time import monotonic as _monotonic
from typing import Optional

from .beliefs import CURRENT
from .values import orjson_module, show_literal, to_json

TRACE_SCHEMA = "asaf-bdi.trace/1"
FIELDS = ("percepts", "belief_changes", "events", "adopted", "selected", "steps", "actions",
          "failures", "finished")


def _literal(memo: dict, state: str, name: str, args: tuple) -> str:
    """show_literal's text, made once a record: ``memo`` is CycleTrace.to_dict's, by
    state, name and the argument tuple's identity (the record keeps the tuple alive)."""
    k = (state, name, id(args))
    text = memo.get(k)
    if text is None:
        text = memo[k] = show_literal(state, name, args)
    return text


def _event_text(event, memo: dict) -> str:
    """event_text, its literal's text kept in ``memo``."""
    kind, key, args, extra = event
    if kind in ("+", "-", "~"):
        return kind + _literal(memo, key[0], key[1], args)
    if kind in ("+!", "-!"):
        return kind + _literal(memo, CURRENT, key[0], args)
    return event_text(event)


def event_text(event) -> str:
    """Plan-language text of an event tuple ``(kind, key, args, extra)``."""
    kind, key, args, extra = event
    if kind in ("+", "-", "~"):
        return kind + show_literal(key[0], key[1], args)
    text = show_literal(CURRENT, key[0], args)
    if kind in ("+!", "-!"):
        return kind + text
    if kind == "message":
        return f"message {text} from {extra}"
    return f"{kind} {text}"


# ---- raw entries: (code, *values), the values plain data (numbers, strings, tuples of
# them, the event tuples), so that a kept record is not a web of objects for the garbage
# collector to walk. FIELD_OF[code] is an entry's field; _fill (CycleTrace.to_dict) is the
# one formatter that makes the schema's dict of each (tests/test_trace.py checks it
# against a reference written from the schema).

PERCEPT, INBOX, CHANGE, EVENT, ADOPTED, SELECTED, STEP, ACTION, FINISHED = range(9)


def _inbox_item(kind, key, args, time) -> dict:
    return {"belief": f"{kind} {show_literal(CURRENT, key[0], args)}", "time": time}


def _action(intention, name, args, status, handle) -> dict:
    return {"intention": intention, "name": name, "args": [to_json(a) for a in args],
            "status": status, "handle": handle}


def _given(entry: dict) -> dict:
    """An entry made as a dict already (a rare one: a failure, a maintenance condition's
    drop, a completed action's outcome)."""
    return entry


GIVEN = {name: 9 + i for i, name in enumerate(FIELDS)}  # field -> the code of its dicts
# the formatters of the rare entries, which _fill does not write out itself
RARE = (None, _inbox_item, None, None, None, None, None, _action, None) + \
    (_given,) * len(FIELDS)
FIELD_OF = ("percepts", "percepts", "belief_changes", "events", "adopted", "selected",
            "steps", "actions", "finished") + FIELDS


# how many values follow each code in a record's flat list of entries
ARITY = (3, 4, 3, 1, 5, 6, 5, 5, 3) + (1,) * len(FIELDS)


def raw_entries(flat) -> list:
    """A record's entries, ``(code, *values)`` each, from its flat list."""
    out, i, n = [], 0, len(flat)
    while i < n:
        k = ARITY[flat[i]] + 1
        out.append(tuple(flat[i:i + k]))
        i += k
    return out


# ---- the database's columns of an entry, without building the entry's dict


def step_columns(e, memo: Optional[dict] = None) -> tuple:
    """(intention, goal, node, at) of a steps entry; ``memo``: literal texts (_literal)
    shared by the entries of one reading."""
    if e[0] == STEP:
        _, intention, goal, args, node, at = e
        return intention, _literal({} if memo is None else memo, CURRENT, goal, args), node, at
    d = e[1]
    return d["intention"], d["goal"], d["node"], d["at"]


def selected_columns(e, memo: Optional[dict] = None) -> tuple:
    """(intention, goal, trigger, pair, priority) of a selected entry; ``memo`` as for
    step_columns."""
    if e[0] == SELECTED:
        _, at, goal, args, priority, intention, trigger = e
        memo = {} if memo is None else memo
        return (intention, _literal(memo, CURRENT, goal, args),
                trigger if trigger is None or isinstance(trigger, str)
                else _event_text(trigger, memo), at, priority)
    d = e[1]
    return d["intention"], d["goal"], d.get("trigger"), d["pair"], d["priority"]


def action_columns(e) -> tuple:
    """(intention, name, args as JSON, status, error) of an actions entry."""
    if e[0] == ACTION:
        _, intention, name, args, status, _handle = e
        return intention, name, args_json(args), status, None
    d = e[1]
    return d["intention"], d["name"], json.dumps(d["args"]), d["status"], d.get("error")


_plain_string = json.encoder.encode_basestring_ascii  # what json.dumps writes for a str


def args_json(args) -> str:
    """``json.dumps([to_json(a) for a in args])``, the same text, without its encoder's
    set-up for each call (most of the cost of a short list): an action's arguments are
    numbers, strings and atoms."""
    parts = []
    for a in args:
        a = to_json(a)
        t = type(a)
        if t is str:
            parts.append(_plain_string(a))
        elif t is int or (t is float and math.isfinite(a)):
            parts.append(repr(a))
        elif a is True or a is False or a is None:
            parts.append("true" if a is True else "false" if a is False else "null")
        else:  # anything else as json.dumps writes it
            parts.append(json.dumps(a))
    return "[" + ", ".join(parts) + "]"


def _fill(d: dict, flat: list, memo: dict) -> None:
    """The entries of a record's flat list, formatted into its dict's lists (d, made by
    CycleTrace.to_dict)."""
    percepts, changes, events = d["percepts"], d["belief_changes"], d["events"]
    adopted, selected, steps, finished = d["adopted"], d["selected"], d["steps"], d["finished"]
    # The commonest codes are written out here, several to a cycle, each entry's
    # values taken in one slice (a formatter function per entry, called with its
    # values, cost a traced peer benchmark 6% of its formatting instructions). A literal's text is made once a record (``memo``, _literal: a
    # reading's tuple is shown in its percept, event, goal and steps), and the
    # goal's text of the last goal entry is kept by identity (``g_*``): a cycle's
    # adopted, selected, steps and finished entries mostly show one goal (kept for
    # the steps alone, the memo finding the rest: 183.0k -> 187.9k instructions a
    # percept written as JSON lines, callgrind; compiled, with no such cache at all,
    # 136.0k -> 141.2k).
    g_goal = g_args = g_text = None
    # the codes as locals (C integers where compiled): compared at every entry
    c_change, c_step, c_event, c_percept = CHANGE, STEP, EVENT, PERCEPT
    c_adopted, c_selected, c_finished = ADOPTED, SELECTED, FINISHED
    i, n = 0, len(flat)
    while i < n:
        code = flat[i]
        if code == c_change:
            entry = flat[i:i + 4]
            _, op, key, args = entry
            lit = (key[0], key[1], id(args))
            text = memo.get(lit)
            if text is None:
                text = memo[lit] = show_literal(key[0], key[1], args)
            changes.append({"op": op, "belief": text})
            i += 4
        elif code == c_step:
            entry = flat[i:i + 6]
            _, intention, goal, args, node, at = entry
            if args is not g_args or goal is not g_goal:
                g_goal, g_args = goal, args
                g_text = _literal(memo, CURRENT, goal, args)
            steps.append({"intention": intention, "goal": g_text, "node": node,
                          "at": at})
            i += 6
        elif code == c_event:
            events.append({"trigger": _event_text(flat[i + 1], memo)})
            i += 2
        elif code == c_percept:
            entry = flat[i:i + 4]
            _, key, args, t = entry
            percepts.append({"belief": _literal(memo, key[0], key[1], args),
                             "time": t})
            i += 4
        elif code == c_adopted:
            entry = flat[i:i + 6]
            _, at, goal, args, priority, ev = entry
            if args is not g_args or goal is not g_goal:
                g_goal, g_args = goal, args
                g_text = _literal(memo, CURRENT, goal, args)
            adopted.append({"pair": at, "goal": g_text, "priority": priority,
                            "trigger": _event_text(ev, memo)})
            i += 6
        elif code == c_selected:
            entry = flat[i:i + 7]
            _, at, goal, args, priority, intention, trigger = entry
            if args is not g_args or goal is not g_goal:
                g_goal, g_args = goal, args
                g_text = _literal(memo, CURRENT, goal, args)
            out = {"pair": at, "goal": g_text, "priority": priority,
                   "intention": intention}
            if trigger is not None:
                out["trigger"] = trigger if isinstance(trigger, str) \
                    else _event_text(trigger, memo)
            selected.append(out)
            i += 7
        elif code == c_finished:
            entry = flat[i:i + 4]
            _, intention, (goal, args), result = entry
            if args is not g_args or goal is not g_goal:
                g_goal, g_args = goal, args
                g_text = _literal(memo, CURRENT, goal, args)
            finished.append({"intention": intention, "goal": g_text,
                             "result": result})
            i += 4
        else:
            k = i + 1 + ARITY[code]
            d[FIELD_OF[code]].append(RARE[code](*flat[i + 1:k]))
            i = k


class CycleTrace(Mapping):
    """One cycle's trace record: raw entries now, the schema's dict when read. The
    entries of every field share one flat list, in the order they were made: each
    entry's code, which says its field (FIELD_OF), then its ARITY[code] values. A step
    extends the list with an entry's code and values at once (``entries.extend((code,
    ...))``), so a record is two objects, not a tuple per entry; ``raw()`` gives them
    back as tuples."""

    __slots__ = ("agent", "cycle", "time", "entries", "_dict")

    def __init__(self, agent: str, cycle: int, time: float):
        self.agent, self.cycle, self.time = agent, cycle, time
        self.entries: list = []
        self._dict = None

    def raw(self) -> list:
        """The raw entries, ``(code, *values)`` each."""
        return raw_entries(self.entries)

    def of(self, field: str) -> list:
        """The raw entries of one field."""
        return [e for e in self.raw() if FIELD_OF[e[0]] == field]

    def to_dict(self, memo: Optional[dict] = None) -> dict:
        """The schema's dict of the record, made once. ``memo``: literal texts (_literal)
        to share with other records, for a caller that keeps those records alive while
        it uses the memo (a key holds an argument tuple's identity); else the record's
        own."""
        d = self._dict
        if d is None:
            d = self._dict = {
                "schema": TRACE_SCHEMA, "agent": self.agent, "cycle": self.cycle,
                "time": self.time, "percepts": [], "belief_changes": [], "events": [],
                "adopted": [], "selected": [], "steps": [], "actions": [], "failures": [],
                "finished": []}
            _fill(d, self.entries, {} if memo is None else memo)  # fills the lists
        return d

    def __getitem__(self, key):
        return self.to_dict()[key]

    def __iter__(self):
        return iter(self.to_dict())

    def __len__(self) -> int:
        return len(FIELDS) + 4

    def __repr__(self) -> str:
        return f"CycleTrace({self.to_dict()!r})"


class InPlace:
    """Where an agent writes its cycles' records in place (a :class:`TraceRecorder`'s
    store): the flat list (``entries``, as a CycleTrace's), where each closed record
    starts (``starts``), where the open one starts (``open_at``, -1 when none is) and
    the records delivered while it was open (``held``).

    Agent.run_until_idle opens a record by setting ``open_at`` to the list's length and
    extending it with the record's head (agent, cycle, and two zeros), then extends it
    with the cycle's entries. It closes the record by filling in the head's time and
    number of values, appending ``open_at`` to ``starts``, setting it back to -1, and
    placing the records held meanwhile before it (:meth:`place_held`)."""

    __slots__ = ("entries", "starts", "open_at", "held")

    def __init__(self):
        self.entries: list = []
        self.starts = array("q")
        self.open_at = -1
        self.held: list = []

    def add(self, rec: CycleTrace) -> None:
        """A record made apart (a CycleTrace), copied in, or held while one is open."""
        if self.open_at >= 0:
            self.held.append(rec)
            return
        flat = self.entries
        self.starts.append(len(flat))
        entries = rec.entries
        flat += (rec.agent, rec.cycle, rec.time, len(entries))
        flat += entries

    def drop_open(self) -> None:
        """The open record's cycle raised: what it wrote goes, as an undelivered record
        is not kept; the records held meanwhile stay."""
        if self.open_at >= 0:
            del self.entries[self.open_at:]
            self.open_at = -1
            self.place_held(None)

    def place_held(self, before) -> None:
        """Copy the held records in, before the record that starts at ``before`` (the
        last one: it closed after them), or at the end when ``before`` is None."""
        flat, last = self.entries, None
        if before is not None:
            self.starts.pop()
            last = flat[before:]
            del flat[before:]
        held, self.held = self.held, []
        for rec in held:
            self.add(rec)
        if last is not None:
            self.starts.append(len(flat))
            flat += last

    def take(self) -> list:
        """The closed records, given away as one flat list in the store's layout (each
        record's agent, cycle, time and number of values, then its entries); the store
        goes on with a list of its own, the open record, if any, moved to it. (The
        database takes a reading's records so: asaf_bdi/db_writer.py, ``reading``.)"""
        flat = self.entries
        if self.open_at >= 0:
            taken = flat[:self.open_at]
            del flat[:self.open_at]
            self.open_at = 0
        else:
            taken = flat
            self.entries = []
        del self.starts[:]
        return taken

    def clear(self) -> None:
        """Forget the closed records; the open one, if any, stays and closes."""
        if self.open_at >= 0:
            del self.entries[:self.open_at]
            self.open_at = 0
        else:
            self.entries.clear()
        del self.starts[:]


class TraceRecorder(Sequence):
    """A trace sink that keeps the records, unformatted until they are read, and read
    back as CycleTraces: read-only mappings with the schema's keys (``rec["steps"]``,
    ``rec.to_dict()``).

    The records are kept flat, in one list: each record's agent, cycle, time and number
    of values, then its flat entries; where each record starts is kept in an array. A
    kept record so adds no container of its own for the garbage collector to track (only
    what its entries point at: the events and argument tuples the agent made anyway),
    and the one list is walked only by the collector's rare full passes. A tuple per
    entry made the collector's passes the larger part of a traced run's cost; chunks
    frozen into tuples cost more than they saved (bench/peer.py, measured).

    An agent's fused loop writes its records here in place (``in_place``, an
    :class:`InPlace`), without a CycleTrace of its own. A record counts, and can be
    read, from when it closes. Records delivered while one is open (another agent run
    from inside a cycle) are held and placed before it when it closes, as they ended
    first; a record whose cycle raised is dropped, as an undelivered one is."""

    lazy_trace = True

    def __init__(self) -> None:
        self.in_place = InPlace()

    def __call__(self, rec: CycleTrace) -> None:
        self.in_place.add(rec)

    def __len__(self) -> int:
        return len(self.in_place.starts)

    def __getitem__(self, i):
        if isinstance(i, slice):
            return [self[j] for j in range(*i.indices(len(self)))]
        flat = self.in_place.entries
        at = self.in_place.starts[i]  # out of range: IndexError, as a list's
        head = flat[at:at + 4]
        agent, cycle, time, n = head
        rec = CycleTrace(agent, cycle, time)
        rec.entries = flat[at + 4:at + 4 + n]
        return rec

    def clear(self) -> None:
        """Forget the records kept so far (a record open now is kept, and closes)."""
        self.in_place.clear()


def _have_orjson() -> bool:
    """Is orjson installed (the ``fast`` extra)?"""
    return orjson_module() is not None


def _dumps(text: bool = True):
    """orjson's encoder when it is installed (the ``fast`` extra), else the standard
    library's, giving a str (``text``) or UTF-8 bytes. Both write the same JSON;
    orjson's has no spaces after separators."""
    orjson = orjson_module()
    if orjson is None:
        return json.dumps if text else (lambda obj: json.dumps(obj).encode())
    dumps = orjson.dumps
    return (lambda obj: dumps(obj).decode()) if text else dumps


class ClosedAtEnd:
    """A sink that is closed when its ``with`` block ends: at an error too, so that the
    records made before it are written, without hiding that error behind one of its
    own."""

    def __enter__(self):
        return self

    def __exit__(self, kind, err, tb) -> None:
        if kind is None:
            self.close()
            return
        try:
            self.close()
        except OSError:
            pass  # the error that ended the run is the one to report


class HeldInBatches(ClosedAtEnd):
    """A sink that holds what it is given and writes it BATCH at a time, or with the first
    that comes ``wait_s`` or more after the first held (JsonLinesWriter here, and the
    helper process's JsonLinesProcess): :meth:`_due` after each is held."""

    BATCH = 64
    _since = 0.0  # when the first of those held came

    def _due(self, held: int, wait_s: float) -> bool:
        """Is it time to write the ``held`` things held (the last one just added)?"""
        if held == 1:
            self._since = _monotonic()
            return False
        return held >= self.BATCH or _monotonic() - self._since >= wait_s


class JsonLinesWriter(HeldInBatches):
    """A trace sink that writes each record as one line of JSON to ``stream``, in the
    run's process (asaf_bdi/trace_writer.py: in a process of their own).

    The lines are written BATCH at a time, or with the first record that comes WRITE_S
    or more after the batch's first, as one write: a write a line cost the peer
    benchmark 7% of its percepts a second (79,140 against 85,230, bench/peer.py's
    records to a temporary file, median of 5). :meth:`flush` writes what is held, for a
    caller that writes to the same stream itself; :meth:`close` (or leaving a ``with``
    block) writes it and flushes the stream. A writer never closed writes what it holds
    when it is dropped or when the interpreter exits."""

    lazy_trace = True
    # Records share their literal texts (CycleTrace.to_dict's memo) for a batch, and
    # their entries are kept alive until the memo is dropped, as its keys hold argument
    # tuples' identities: a reading's tuple is shown again by the next cycle (the belief
    # it replaces). 191.0k -> 185.2k instructions a percept (callgrind), the peer
    # benchmark's records.
    WRITE_S = 0.2

    def __init__(self, stream):
        self.stream = stream
        # A UTF-8 text stream over a binary one (a file, the terminal) is given orjson's
        # bytes as they are, after the text it holds (flushed), instead of their text
        # decoded and encoded again.
        encoding = (getattr(stream, "encoding", None) or "").lower().replace("_", "-")
        raw = getattr(stream, "buffer", None)
        self._raw = raw if raw is not None and encoding in ("utf-8", "utf8") \
            and _have_orjson() else None
        self.dumps = _dumps(text=self._raw is None)
        self._memo: dict = {}
        self._alive: list = []  # the held records' entries, which the memo's keys point into
        self._lines: list = []  # one list for the writer's life, emptied as it is written
        # A writer that is never closed (dropped, or alive when the interpreter exits)
        # still writes what it holds, as a stream's own buffer would be
        self._at_end = weakref.finalize(self, _write_held, self._lines, stream, self._raw)

    def __call__(self, rec: CycleTrace) -> None:
        lines = self._lines
        self._alive.append(rec.entries)
        lines.append(self.dumps(rec.to_dict(self._memo)))
        if self._due(len(lines), self.WRITE_S):
            self.flush()

    def flush(self) -> None:
        """Write the lines held (the stream's own buffer is the stream's)."""
        self._memo, self._alive = {}, []
        _write(self._lines, self.stream, self._raw)

    def close(self) -> None:
        """Write what is held and flush the stream (which stays open: it is the
        caller's)."""
        self.flush()
        self._at_end.detach()
        self.stream.flush()


def _write(lines: list, stream, raw) -> None:
    """Write ``lines`` (JsonLinesWriter's held lines: text, or bytes for ``raw``, the
    stream's binary buffer) to ``stream`` in one write, and empty the list."""
    if not lines:
        return
    if raw is None:
        text = "\n".join(lines) + "\n"
        lines.clear()
        stream.write(text)
    else:
        data = b"\n".join(lines) + b"\n"
        lines.clear()
        stream.flush()  # what was written to the stream as text comes first
        raw.write(data)


def _write_held(lines: list, stream, raw) -> None:
    """A JsonLinesWriter that was not closed: what it holds, written and flushed; if its
    stream was closed first, the number of lines that could not be written is said on
    stderr."""
    held = len(lines)
    try:
        _write(lines, stream, raw)
        stream.flush()
    except ValueError:  # I/O on a closed file
        if held:
            print(f"asaf-bdi: {held} trace line(s) not written: the stream was closed "
                  f"before the JsonLinesWriter that held them", file=sys.stderr)
