"""The database's writer process: it commits the readings' rows the run sends it, on a
core of its own, so that the run's cycle never waits for SQLite nor for the GIL that
SQLite's Python bindings hold while they bind rows (asaf_bdi.database.Database).

It reads from its end of a pipe: a batch (one tuple of row lists per reading, in the
order of ``SQL``), then answers with ("ok", readings) once that batch is committed, or
("error", message). ``None`` ends it; so does the pipe closing (the run was killed): a
batch it has received by then is still committed. It imports nothing of asaf-bdi's, so
that it starts fast.
"""

from __future__ import annotations

import sqlite3


def serve(path: str, sql: tuple, conn, busy_timeout_s: float, parent_end=None) -> None:
    """``parent_end``: the run's end of the pipe, which a forked writer inherits and must
    close, or it would never see the run's end."""
    if parent_end is not None:
        parent_end.close()
    db = sqlite3.connect(path, timeout=busy_timeout_s)
    db.execute(f"PRAGMA busy_timeout = {int(busy_timeout_s * 1000)}")
    db.execute("PRAGMA synchronous=NORMAL")
    db.execute("PRAGMA foreign_keys=ON")
    try:
        while True:
            try:
                batch = conn.recv()
            except (EOFError, OSError):
                return  # the run is gone
            if batch is None:
                return
            try:
                with db:
                    for statement, per_reading in zip(sql, zip(*batch)):
                        params = [row for rows in per_reading for row in rows]
                        if params:
                            db.executemany(statement, params)
                answer = ("ok", len(batch))
            except Exception as err:  # noqa: BLE001 - the run reports it; this must not die
                answer = ("error", str(err) or type(err).__name__)
            try:
                conn.send(answer)
            except (EOFError, OSError):
                return
    finally:
        db.close()
