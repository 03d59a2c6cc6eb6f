"""The database's writer process: it turns the readings the run sends it into rows and
commits them, on a core of its own, so that the run's cycle waits neither for SQLite nor
for the GIL while rows are built, formatted and bound (asaf_bdi.database.Database).

The run sends its readings a few at a time (Database.SEND_EVERY, SEND_S; the writer
looks at the pipe every POLL_S, so the run's writes wake no one): one message, the
readings' pickles one after another (:func:`reading`: each one flat list of the
record's columns and its agent cycles' raw trace records; :func:`unpickled` reads
them). Once it has opened the database the writer answers ``ok 0`` (Database.ready
waits for it); then it keeps the readings and commits them
in one transaction every ``flush_s`` seconds after the first one waiting, or as soon as
``batch`` wait, then answers ``ok N`` (N readings committed), or ``error N message``
when the batch, or one reading's rows, failed. ``FLUSH`` asks it to commit what it has
now (it answers even when that is nothing); ``STOP``, or the pipe closing (the run was
killed), ends it, and what it has received by then is still committed: a reading the run
has sent is lost only with the machine.

The writer is a fresh interpreter (:func:`start`, asaf_bdi/helper.py: why not a fork).
"""

from __future__ import annotations

import io
import json
import os
import pickle
import signal
import sqlite3
import time

from . import helper
from .core import collector
from .core.trace import (FIELD_OF, action_columns, raw_entries, selected_columns,
                         step_columns)

FLUSH = b"F"  # commit now, and answer
STOP = b"S"  # commit, answer and end
# The writer looks at the pipe this often when it is empty, and sleeps in between: a
# writer blocked on the pipe would be woken by each reading the run sends, and on a
# virtual machine that wake-up made each of the run's writes cost tens of microseconds.
# Every 1 ms while readings come; every 5 ms once none has come for IDLE_AFTER_S, so an
# idle writer wakes 200 times a second, not 1,000. Looking every 5 ms throughout, a run
# storing as fast as it can spent 5-8 us a reading reading the writer's answers (waits
# with 192 readings uncommitted included) and stored 10,800-10,900 readings/s in three
# runs of bench/asaf_cycle.py; looking every 1 ms, 2-3 us and 11,400-13,500 readings/s
# (alternated, this machine; counted until the database closed).
POLL_S = 0.001
IDLE_POLL_S = 0.005
IDLE_AFTER_S = 0.05
# The writer's WAL checkpoints: every 10,000 pages (40 MB of WAL at SQLite's 4 KiB pages).
# Storing 2,000 readings' rows in batches of 64 took 34 us a reading with SQLite's
# default of 1,000 pages and about 25 us with this (commit 00f109f's rows, this machine).
CHECKPOINT_PAGES = 10_000

# the tables a reading writes, in the order rows() gives their rows
RECORD_SQL = (
    "INSERT INTO beliefs (run_id, seq, joint, time_s, value, state, special, "
    "exteroceptive) VALUES (?,?,?,?,?,?,?,?)",
    "INSERT INTO predictions (run_id, seq, joint, step, value, time_s, region, danger) "
    "VALUES (?,?,?,?,?,?,?,?)",
    "INSERT INTO pain (run_id, seq, joint, class, code, level) VALUES (?,?,?,?,?,?)",
    "INSERT INTO recommendations (run_id, seq, joint, warning, interval, mind_state, "
    "cdv, region, painorg, sigdist, consciousness_modifier, response, stop_now, "
    "reassessment) VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?)",
    "INSERT INTO goals (run_id, seq, joint, cycle, intention, goal, trigger, pair, "
    "priority) VALUES (?,?,?,?,?,?,?,?,?)",
    "INSERT INTO intentions (run_id, seq, joint, cycle, intention, goal, node, at) "
    "VALUES (?,?,?,?,?,?,?,?)",
    "INSERT INTO actions (run_id, seq, joint, cycle, intention, name, args, status, "
    "error) VALUES (?,?,?,?,?,?,?,?,?)",
)


# A table's rows go in MULTI_ROWS at a time, in one INSERT with that many rows of
# values, and the rest of a batch's rows with executemany: SQLite then runs one statement
# for 32 rows, not 32 (storing 2,000 readings: 296,200 -> 265,800 instructions a reading,
# callgrind). 32 rows of the widest table bind 416 values, under the 999 that SQLite
# before 3.32 allowed in one statement.
MULTI_ROWS = 32


def _multi_row(statement: str) -> tuple:
    """(the INSERT with MULTI_ROWS rows of values, its values a row)."""
    head, _, values = statement.partition(" VALUES ")
    return head + " VALUES " + ",".join([values] * MULTI_ROWS), values.count("?")


MULTI_SQL = tuple(_multi_row(statement) for statement in RECORD_SQL)


def insert(db, table: int, rows: list) -> None:
    """Insert ``rows`` into RECORD_SQL's table ``table``: MULTI_ROWS at a time in one
    statement, the rest one by one."""
    whole = len(rows) // MULTI_ROWS * MULTI_ROWS
    if whole:
        sql, width = MULTI_SQL[table]
        values = [v for row in rows[:whole] for v in row]
        step = MULTI_ROWS * width
        for i in range(0, len(values), step):
            db.execute(sql, values[i:i + step])
    if whole < len(rows):
        db.executemany(RECORD_SQL[table], rows[whole:])


_NO_PM: dict = {}


def reading(run_id: int, rec: dict, trace: list) -> list:
    """What the writer needs of one reading, taken from its record in the run's process:
    one flat list of plain values, cheaper to build, pickle and unpickle than the
    record's dicts or a tuple for each prediction. ``trace``: its agent cycles' records
    in a TraceRecorder's flat layout (core/trace.py InPlace: each record's agent, cycle,
    time and number of values, then its raw entries), which the caller gives away. The
    layout (``rows`` reads it): the belief's and the recommendation's columns (HEAD
    values); the number of predictions, then (value, time, region, danger) each; the
    number of pain entries, then (class, code, level) each; the trace, last."""
    pm = rec.get("pain_matrix") or _NO_PM
    notes = rec.get("reassessment")  # holds and reassessments of a first recommendation
    out = [run_id, rec["seq"], rec["joint"], rec["time"], rec["value"], rec["belief"],
           rec.get("special"), rec.get("exteroceptive", False), rec["warning"],
           rec.get("interval"), rec["mind_state"], rec["cdv"], rec["region"],
           pm.get("painorg"), pm.get("sigdist"), pm.get("consciousness_modifier"),
           pm.get("response"), rec.get("stop_now", False),
           json.dumps(notes) if notes else None]
    predictions = rec["predictions"]
    out.append(len(predictions))
    for p in predictions:  # appended one by one: no tuple made for each
        out.append(p["value"])
        out.append(p["time"])
        out.append(p["region"])
        out.append(p["danger"])
    pain = rec["pain"]
    out.append(len(pain))
    for p in pain:
        out.append(p["class"])
        out.append(p["code"])
        out.append(p["level"])
    out.append(trace)
    return out


_monotonic = time.monotonic  # read at every reading (Outbox.add)


class Outbox:
    """The run's queue of readings for the writer (asaf_bdi.database.Database holds one):
    each reading's columns taken as it comes (:func:`reading`), pickled ``pickle_every``
    at a time into the next message's buffer (one pickle after another made by one
    Pickler, whose memo they share; :func:`unpickled` reads them), and when the message
    is due. Its counts are fields, not a Python object's attributes: the run touches
    them at every reading (compiled, db_writer.pxd)."""

    def __init__(self, send_every: int, pickle_every: int, max_uncommitted: int,
                 send_s: float):
        self.send_every, self.pickle_every = send_every, pickle_every
        self.max_uncommitted, self.send_s = max_uncommitted, send_s
        self.queued = 0  # readings queued since the database was opened
        self.committed = 0  # and those the writer answered for (committed, or failed)
        self.n = 0  # readings queued and not yet written to the writer
        self.pending: list = []  # of those, the ones not yet pickled
        self.buf = self.pickler = None  # the next message's buffer, and its Pickler
        self.since = 0.0  # when the last message was written (send_s)

    def add(self, run_id, rec: dict, trace: list) -> int:
        """Queue one reading: 0 when that is all; 1 when the queue is due to go to the
        writer (``send_every`` readings, or ``send_s`` since the last message); 2 when it
        is due and the run must also wait for the writer (``max_uncommitted`` queued and
        not yet committed)."""
        pending = self.pending
        pending.append(reading(run_id, rec, trace))
        self.n += 1  # queued from here: should its pickling be interrupted, it stays
        self.queued += 1
        if len(pending) >= self.pickle_every:
            self.pickle_pending()
        if self.queued - self.committed >= self.max_uncommitted:
            return 2
        if self.n >= self.send_every or _monotonic() - self.since >= self.send_s:
            return 1
        return 0

    def pickle_pending(self) -> None:
        """Pickle the readings not yet pickled into the message's buffer, as one pickle.
        Interrupted (a Ctrl-C mid-way), the buffer is cut back to the pickles before it,
        which stay whole, and the readings stay pending."""
        pickler = self.pickler
        if pickler is None:
            self.buf = io.BytesIO()
            pickler = self.pickler = pickle.Pickler(self.buf, pickle.HIGHEST_PROTOCOL)
        buf = self.buf
        at = buf.tell()
        try:
            pickler.dump(self.pending)
        except BaseException:
            # what the pickle wrote goes (CPython's Pickler writes a pickle this small
            # only once it is whole; one past a frame, in parts); and a new Pickler: the
            # old one's memo names objects of the pickle cut off, which the writer never
            # reads (tests/test_hardening.py; the writer's Unpickler takes the new one's
            # numbers as they come)
            buf.seek(at)
            buf.truncate()
            self.pickler = pickle.Pickler(buf, pickle.HIGHEST_PROTOCOL)
            raise
        self.pending = []

    def message(self) -> bytes:
        """The queued readings as one message (b"" when none is queued); they stay
        queued until ``sent``."""
        if not self.n:
            return b""
        if self.pending:
            self.pickle_pending()
        return self.buf.getvalue()

    def sent(self) -> None:
        """The message is whole on the pipe: the readings leave the queue."""
        self.n = 0
        self.buf = self.pickler = None
        self.since = _monotonic()

    def drop(self) -> None:
        """Forget the readings queued and not written (the writer is gone)."""
        self.n = 0
        self.pending = []
        self.buf = self.pickler = None


HEAD = 19  # the values before the predictions' count in a reading (``reading``)


def rows(one: list) -> tuple:
    """The rows of one ``reading``, one list per table of RECORD_SQL."""
    (run_id, seq, joint, time_s, value, belief, special, extero, warning, interval,
     mind_state, cdv, region, painorg, sigdist, cm, response, stop_now,
     reassessment) = one[:HEAD]
    at = HEAD + 1
    end = at + 4 * one[HEAD]
    predictions = [(run_id, seq, joint, step, one[i], one[i + 1], one[i + 2], one[i + 3])
                   for step, i in enumerate(range(at, end, 4), 1)]
    at = end + 1
    end = at + 3 * one[end]
    pain = [(run_id, seq, joint, one[i], one[i + 1], one[i + 2]) for i in range(at, end, 3)]
    goals, steps, actions = [], [], []
    memo: dict = {}  # the reading's literal texts: its goal is shown by several entries
    trace = one[end]
    i, n = 0, len(trace)
    while i < n:  # a record: agent, cycle, time, its number of values, its entries
        head = (run_id, seq, joint, trace[i + 1])
        start = i + 4
        i = start + trace[i + 3]
        for e in raw_entries(trace[start:i]):
            field = FIELD_OF[e[0]]
            if field == "steps":
                steps.append(head + step_columns(e, memo))
            elif field == "selected":
                goals.append(head + selected_columns(e, memo))
            elif field == "actions":
                actions.append(head + action_columns(e))
    return (
        [(run_id, seq, joint, time_s, real(value), belief, special, int(extero))],
        predictions, pain,
        [(run_id, seq, joint, warning, interval, mind_state, cdv, region, painorg, sigdist,
          cm, response, int(stop_now), reassessment)],
        goals, steps, actions)


def unpickled(message: bytes) -> list:
    """The readings of one message: pickles of lists of readings one after another,
    made by one Pickler (a later one may name an object of an earlier one by its memo),
    read by one Unpickler."""
    buf = io.BytesIO(message)
    unpickler = pickle.Unpickler(buf)
    end = len(message)
    out = []
    while buf.tell() < end:
        out += unpickler.load()
    return out


def real(v):
    """A number SQLite can store as REAL, else None (NaN, a missing reading)."""
    return v if isinstance(v, (int, float)) and v == v else None


def start(path: str, busy_timeout_s: float, flush_s: float, batch: int):
    """Start the writer for the database at ``path``: (the run's end of the pipe,
    ``wait(timeout_s)``, which returns once the writer has ended or after ``timeout_s``).
    A fresh interpreter where the platform can hand it a socket (POSIX; killed if it
    outlasts the wait; asaf_bdi/helper.py), else multiprocessing's spawn."""
    if helper.can_spawn():
        return helper.spawn("asaf_bdi.db_writer",
                            [path, repr(busy_timeout_s), repr(flush_s), str(batch)])
    import multiprocessing
    ctx = multiprocessing.get_context("spawn")
    ours, theirs = ctx.Pipe()
    child = ctx.Process(target=serve, name="asaf-db-writer", daemon=True,
                        args=(path, theirs, busy_timeout_s, flush_s, batch))
    child.start()
    theirs.close()
    return ours, child.join


def main(argv: list) -> None:
    """The writer interpreter's entry: ``FD PATH BUSY_TIMEOUT_S FLUSH_S BATCH``."""
    from multiprocessing.connection import Connection
    fd, path, busy, flush_s, batch = argv
    serve(path, Connection(int(fd)), float(busy), float(flush_s), int(batch))


def serve(path: str, conn, busy_timeout_s: float, flush_s: float, batch: int) -> None:
    """Make and commit the rows of the readings that come over ``conn`` until STOP or
    the run's end of it closes."""
    # Ctrl-C reaches the whole terminal's process group, and SIGTERM the whole group when
    # `timeout`, systemd or a `kill -- -PGID` sends it: the run stops on it and tells the
    # writer (STOP, or the pipe closing), which must not die first with its batch. The
    # run's end always ends it (the pipe closes, even on kill -9 of the run).
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    try:  # the run's cycle comes first when the two share a core
        os.nice(helper.NICE)
    except (AttributeError, OSError):
        pass
    # None, bound as NULL: CPython's sqlite3 (3.11) looks every parameter that is not an
    # int, float or str up as a type to adapt, and a reading has about six Nones; with an
    # adapter registered for None (a C call that gives None back) the lookup is found at
    # once. Storing 2,000 readings: 295,600 -> 283,100 instructions a reading. The
    # process is the writer's own, so the registration touches no one else.
    sqlite3.register_adapter(type(None), {}.get)
    collector.begin()  # what the writer was set up with, out of the collector's walks
    db = sqlite3.connect(path, timeout=busy_timeout_s)
    db.execute(f"PRAGMA busy_timeout = {int(busy_timeout_s * 1000)}")
    db.execute("PRAGMA synchronous=NORMAL")
    db.execute("PRAGMA foreign_keys=ON")
    # Checkpoint the WAL into the file when it holds CHECKPOINT_PAGES pages, not SQLite's
    # default 1,000: a checkpoint copies each page once however often the batches wrote
    # it, and the tables' last pages are written by every batch.
    db.execute(f"PRAGMA wal_autocheckpoint = {CHECKPOINT_PAGES}")
    pending: list = []
    deadline = 0.0
    last_message = time.monotonic()  # when the run last sent something
    waiting = helper.readable(conn)  # a message (or the run's end) to read

    def answer(text: str) -> bool:
        try:
            conn.send_bytes(text.encode("utf-8"))
            return True
        except (EOFError, OSError):
            return False  # the run is gone: what was committed stays

    def commit(always: bool = False) -> bool:
        if not pending:
            return answer("ok 0") if always else True
        n = len(pending)
        try:
            with db:
                for table, per_reading in enumerate(zip(*pending)):
                    params = [row for rows in per_reading for row in rows]
                    if params:
                        insert(db, table, params)
            text = f"ok {n}"
        except Exception as err:  # noqa: BLE001 - the run reports it; this must not die
            text = f"error {n} {str(err) or type(err).__name__}"
        pending.clear()
        return answer(text)

    try:
        if not answer("ok 0"):  # started: the run may go on (Database.ready)
            return
        while True:
            timeout = None if not pending else max(0.0, deadline - time.monotonic())
            if pending and (len(pending) >= batch or timeout == 0.0):
                if not commit():
                    return
                continue
            try:
                message = conn.recv_bytes() if waiting(0) else None
            except (EOFError, OSError):
                commit()  # the run is gone (killed): keep what it sent
                return
            if message is None:  # nothing sent: sleep rather than wait on the pipe
                now = time.monotonic()
                pause = POLL_S if now - last_message < IDLE_AFTER_S else IDLE_POLL_S
                time.sleep(pause if timeout is None else min(pause, timeout))
                continue
            last_message = time.monotonic()
            if message == FLUSH or message == STOP:
                if not commit(always=True) or message == STOP:
                    return
                continue
            try:
                readings = unpickled(message)
            except Exception as err:  # noqa: BLE001 - a message that cannot be read
                if not answer(f"error 0 a message the writer cannot read: {err}"):
                    return
                continue
            for one in readings:
                try:
                    made = rows(one)
                except Exception as err:  # noqa: BLE001 - a reading whose rows cannot be made
                    if not answer(f"error 1 {str(err) or type(err).__name__}"):
                        return
                    continue
                if not pending:
                    deadline = time.monotonic() + flush_s
                pending.append(made)
    finally:
        db.close()
