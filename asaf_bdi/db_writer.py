"""The database's writer process: it turns the readings the run sends it into rows and
commits them, on a core of its own, so that the run's cycle waits neither for SQLite nor
for the GIL while rows are built, formatted and bound (asaf_bdi.database.Database).

The run sends one message per reading, as it happens (the writer reads them every
POLL_S, so the run's writes wake no one): the reading pickled (``run_id``,
its record, its agent cycles' raw trace entries). The writer keeps them and commits them
in one transaction every ``flush_s`` seconds after the first one waiting, or as soon as
``batch`` wait, then answers ``ok N`` (N readings committed), or ``error N message``
when the batch, or one reading's rows, failed. ``FLUSH`` asks it to commit what it has
now (it answers even when that is nothing); ``STOP``, or the pipe closing (the run was
killed), ends it, and what it has received by then is still committed: a reading the run
has sent is lost only with the machine.
"""

from __future__ import annotations

import os
import pickle
import sqlite3
import time

FLUSH = b"F"  # commit now, and answer
STOP = b"S"  # commit, answer and end
NICE = 10  # the writer's scheduling priority below the run's
# The writer looks at the pipe this often when it is empty, and sleeps in between: a
# writer blocked on the pipe would be woken by each reading the run sends, and on a
# virtual machine that wake-up made each of the run's writes cost tens of microseconds.
POLL_S = 0.005


def serve(path: str, sql: tuple, conn, busy_timeout_s: float, flush_s: float, batch: int,
          rows_of, parent_end=None) -> None:
    """``rows_of(run_id, rec, cycles)``: one tuple of row lists per reading, in the order
    of ``sql``. ``parent_end``: the run's end of the pipe, which a forked writer inherits
    and must close, or it would never see the run's end."""
    if parent_end is not None:
        parent_end.close()
    try:  # the run's cycle comes first when the two share a core
        os.nice(NICE)
    except (AttributeError, OSError):
        pass
    db = sqlite3.connect(path, timeout=busy_timeout_s)
    db.execute(f"PRAGMA busy_timeout = {int(busy_timeout_s * 1000)}")
    db.execute("PRAGMA synchronous=NORMAL")
    db.execute("PRAGMA foreign_keys=ON")
    pending: list = []
    deadline = 0.0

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
                for statement, per_reading in zip(sql, zip(*pending)):
                    params = [row for rows in per_reading for row in rows]
                    if params:
                        db.executemany(statement, params)
            text = f"ok {n}"
        except Exception as err:  # noqa: BLE001 - the run reports it; this must not die
            text = f"error {n} {str(err) or type(err).__name__}"
        pending.clear()
        return answer(text)

    try:
        while True:
            timeout = None if not pending else max(0.0, deadline - time.monotonic())
            if pending and (len(pending) >= batch or timeout == 0.0):
                if not commit():
                    return
                continue
            try:
                message = conn.recv_bytes() if conn.poll(0) else None
            except (EOFError, OSError):
                commit()  # the run is gone (killed): keep what it sent
                return
            if message is None:  # nothing sent: sleep rather than wait on the pipe
                time.sleep(POLL_S if timeout is None else min(POLL_S, timeout))
                continue
            if message == FLUSH or message == STOP:
                if not commit(always=True) or message == STOP:
                    return
                continue
            try:
                rows = rows_of(*pickle.loads(message))
            except Exception as err:  # noqa: BLE001 - a reading whose rows cannot be made
                if not answer(f"error 1 {str(err) or type(err).__name__}"):
                    return
                continue
            if not pending:
                deadline = time.monotonic() + flush_s
            pending.append(rows)
    finally:
        db.close()
