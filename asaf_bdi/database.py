"""The Database (Table 4.1; docs/rules.md, section 11): one SQLite file, WAL mode.

Permanent data: the pre-defined values (pain dictionary, faulty joint regions, awareness
regions, parameters, primitive actions) and every recorded trial of the thesis, seeded
from the files shipped in the package. Temporary data, per run and per reading: beliefs,
predictions, pain, recommendations, goals, intentions and actions. A writer process
makes each reading's rows and commits them in batches (``Database.record``,
asaf_bdi/db_writer.py); a run killed mid-way loses at most its last MAX_UNCOMMITTED
readings (docs/asaf.md, "The database").

The schema is versioned (``PRAGMA user_version``) and migrated forward on open.
Location: ``--db PATH``, else ``$ASAF_BDI_DB``, else the platform's data folder.
"""

from __future__ import annotations

import csv
import json
import os
import socket
import sqlite3
import sys
import time
from pathlib import Path
from typing import Optional

from . import db_writer
from .helper import HeldSignals, readable
from .migrations import MIGRATIONS, SCHEMA_VERSION
from .resources import shipped

__all__ = ["MIGRATIONS", "SCHEMA_VERSION", "Database", "DatabaseError", "default_path"]

BUSY_TIMEOUT_S = 30.0  # how long a writer waits for another process's write lock


class DatabaseError(Exception):
    """What keeps the database from being used; the message says what and what to do.
    ``damaged``: the file itself is not a sound asaf-bdi database (only then is moving
    it away the advice)."""

    def __init__(self, message: str, damaged: bool = False):
        super().__init__(message)
        self.damaged = damaged


def explain(path, err: BaseException) -> DatabaseError:
    """A clear DatabaseError for what SQLite (or the file system under it) said."""
    text = str(err)
    low = text.lower()
    if isinstance(err, UnicodeDecodeError) or "not utf-8" in low:
        return DatabaseError(f"{path}: the database is damaged or is not an asaf-bdi "
                             f"database: {text}", damaged=True)
    if "readonly" in low or "read-only" in low:
        return DatabaseError(f"{path}: the database is read-only ({text}); reading it works, "
                             "but a run cannot be stored in it: give --db a file you can "
                             "write, or --no-db")
    if "disk is full" in low or "database or disk is full" in low or \
            getattr(err, "errno", None) == 28:
        return DatabaseError(f"{path}: the disk is full ({text}); free some space or give "
                             "--db a file on another disk; what was committed is kept")
    if "unable to open" in low or isinstance(err, PermissionError):
        return DatabaseError(f"{path}: cannot open the database ({text}); check that its "
                             "folder exists and that you may read it (and write it, to store "
                             "runs)")
    if "locked" in low or "busy" in low:
        return DatabaseError(f"{path}: the database is locked by another process ({text}); "
                             "try again when it is done")
    if "malformed" in low or "not a database" in low or "encrypted" in low or \
            "corrupt" in low or "no such table" in low or "no such column" in low:
        return DatabaseError(f"{path}: the database is damaged or is not an asaf-bdi "
                             f"database ({text})", damaged=True)
    return DatabaseError(f"{path}: the database failed: {text}")


def _text(raw: bytes) -> str:
    """A TEXT value read from the database; one that is not UTF-8 is a DataError (a
    damaged file), not a UnicodeDecodeError from deep inside a command."""
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as err:
        raise sqlite3.DataError(f"it holds text that is not UTF-8 (byte {err.start} of a "
                                "value)") from None


def _alive(pid: int) -> bool:
    """Whether a process of this host with this id exists."""
    if not isinstance(pid, int) or not 0 < pid <= _MAX_PID:
        return False  # no process can have it: the row was written by something else
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True  # it exists: another user's
    except (OverflowError, ValueError):
        return False
    return True


_MAX_PID = 2 ** 22  # the largest process id Linux gives (pid_max's ceiling); macOS's is lower


def default_path() -> Path:
    env = os.environ.get("ASAF_BDI_DB")
    if env:
        return Path(env).expanduser()
    if sys.platform == "win32":
        base = Path(os.environ.get("LOCALAPPDATA") or Path.home() / "AppData" / "Local")
    elif sys.platform == "darwin":
        base = Path.home() / "Library" / "Application Support"
    else:
        base = Path(os.environ.get("XDG_DATA_HOME") or Path.home() / ".local" / "share")
    return base / "asaf-bdi" / "asaf.sqlite"


class Database:
    # The writer process commits the readings sent to it in one transaction (multi-row
    # INSERTs per table, db_writer.insert) FLUSH_S seconds after the first of them came,
    # or as soon as BATCH readings wait. The cycle waits for it only when MAX_UNCOMMITTED
    # readings are sent and not yet committed (docs/asaf.md, "The database").
    BATCH = 64
    FLUSH_S = 0.03
    MAX_UNCOMMITTED = 3 * BATCH
    # The run writes what it has queued to the writer in one message every SEND_EVERY
    # readings, or at once when its last message is SEND_S old: a write to the pipe costs
    # more than pickling the reading, so a run storing as fast as it can sends 64 at a
    # time, and one sensing every 10 ms sends each reading as it comes. A reading printed
    # at 10 ms sensing is so committed within SEND_S + FLUSH_S plus a poll of the writer,
    # under 50 ms: a hard kill of the run's whole process group loses at most the last
    # 5 readings (docs/asaf.md, "The database").
    SEND_EVERY = 64
    SEND_S = 0.005
    # The queued readings are pickled PICKLE_EVERY at a time as they come, not all at
    # once as the message leaves (a pause of the cycle every SEND_EVERY readings, which
    # was its reading-to-reading p99), and not one by one (a pickle's own cost each).
    PICKLE_EVERY = 8

    def __init__(self, path: Optional[Path] = None, writer: bool = False):
        """``writer``: start the writer process now (``start_writer``), for a database
        opened to store runs."""
        self.path = Path(path) if path is not None else default_path()
        self._pipe = None  # to the writer process, once it is started
        # readable(timeout_s): whether the writer's answer (or its end) is there to read
        # (helper.readable)
        self._readable = None
        self._wait_writer = None  # wait(timeout_s) for the writer process to end
        self._failure: Optional[str] = None
        # the readings queued for the writer (db_writer.Outbox): those sent and not yet,
        # and those it answered for (committed, or failed), since this database was opened
        self._box = db_writer.Outbox(self.SEND_EVERY, self.PICKLE_EVERY,
                                     self.MAX_UNCOMMITTED, self.SEND_S)
        # an interrupt tore a message on the pipe, the run's or the writer's (_stop_writer)
        self._torn_send = self._torn_recv = False
        self._heard = False  # an answer came from the writer: it has started (ready)
        self.read_only = False  # opened for reading only: the file or its folder is
        try:
            if self.path.exists() and not self.path.is_file():
                raise DatabaseError(f"{self.path}: not a database file (a folder, a device or "
                                    "a pipe); give --db a file, or --no-db")
            self.path.parent.mkdir(parents=True, exist_ok=True)
            try:
                self._open()
            except sqlite3.OperationalError as err:
                if not self._read_only_reason(err):
                    raise
                try:
                    self._open(read_only="ro")
                except sqlite3.OperationalError:
                    # a WAL database whose folder cannot be written: its shared-memory
                    # file cannot be made, and nobody can be writing it either
                    self._open(read_only="immutable")
        except DatabaseError:
            raise
        except (sqlite3.Error, OSError, UnicodeDecodeError) as err:
            raise explain(self.path, err) from None
        if writer and self.read_only:
            self.conn.close()
            raise DatabaseError(f"{self.path}: the database is read-only (the file or its "
                                "folder cannot be written); reading it works, but a run cannot "
                                "be stored in it: give --db a file you can write, or --no-db")
        if writer:
            self.start_writer()

    def _open(self, read_only: str = "") -> None:
        """Connect, set WAL up and migrate; ``read_only`` ("ro", or "immutable" where the
        folder cannot be written either), only check that the schema is this asaf-bdi's."""
        if read_only:
            from urllib.parse import quote
            mode = "mode=ro" if read_only == "ro" else "immutable=1"
            self.conn = sqlite3.connect(f"file:{quote(str(self.path.resolve()))}?{mode}",
                                        uri=True, check_same_thread=False,
                                        timeout=BUSY_TIMEOUT_S)
        else:
            self.conn = sqlite3.connect(str(self.path), check_same_thread=False,
                                        timeout=BUSY_TIMEOUT_S)
        self.conn.text_factory = _text
        self.conn.execute(f"PRAGMA busy_timeout = {int(BUSY_TIMEOUT_S * 1000)}")
        if read_only:
            self.read_only = True
            if self._check_version() != SCHEMA_VERSION:
                raise DatabaseError(f"{self.path}: the database is read-only and its schema "
                                    f"(version {self.version}) is older than this asaf-bdi's "
                                    f"({SCHEMA_VERSION}): it cannot be brought up to date; "
                                    "copy it somewhere you can write and open the copy")
            return
        self._wal()
        self.conn.execute("PRAGMA synchronous=NORMAL")
        self.conn.execute("PRAGMA foreign_keys=ON")
        self.migrate()
        digest = shipped_digest()
        if self.conn.execute("SELECT sha256 FROM shipped WHERE name = 'seed'").fetchone() \
                != (digest,):
            self.seed(digest)
        self.mark_stale_runs()

    def _read_only_reason(self, err) -> bool:
        """Whether opening for writing failed only because the file or its folder cannot
        be written, while the file is there to be read."""
        low = str(err).lower()
        return self.path.is_file() and ("readonly" in low or "read-only" in low
                                        or "unable to open" in low
                                        or not os.access(self.path.parent, os.W_OK)
                                        or not os.access(self.path, os.W_OK))

    def _wal(self) -> None:
        """Switch to WAL. SQLite does not wait for a lock on a journal mode change (no busy
        handler), so a database that another process is creating is retried until
        BUSY_TIMEOUT_S."""
        deadline = time.monotonic() + BUSY_TIMEOUT_S
        while True:
            try:
                self.conn.execute("PRAGMA journal_mode=WAL")
                return
            except sqlite3.OperationalError as err:
                if "locked" not in str(err) or time.monotonic() > deadline:
                    raise
                time.sleep(0.02)

    # ---- schema
    @property
    def version(self) -> int:
        return self.conn.execute("PRAGMA user_version").fetchone()[0]

    def migrate(self) -> None:
        """Bring the schema to SCHEMA_VERSION. Under the write lock (BEGIN IMMEDIATE) the
        version is read again, so two processes opening a new database at once create it
        once: the second waits for the first and finds it done."""
        if self._check_version() == SCHEMA_VERSION:
            return
        conn = self.conn
        level, conn.isolation_level = conn.isolation_level, None  # transactions by hand
        try:
            conn.execute("BEGIN IMMEDIATE")
            try:
                for version in range(self._check_version() + 1, SCHEMA_VERSION + 1):
                    for statement in MIGRATIONS[version].split(";"):
                        if statement.strip():
                            conn.execute(statement)
                    conn.execute(f"PRAGMA user_version = {version}")
                conn.execute("COMMIT")
            except BaseException:
                conn.execute("ROLLBACK")
                raise
        finally:
            conn.isolation_level = level

    def _check_version(self) -> int:
        current = self.version
        if current < 0:
            raise DatabaseError(f"{self.path}: schema version {current} is not one asaf-bdi "
                                "ever wrote: it is not an asaf-bdi database, or it is damaged",
                                damaged=True)
        if current > SCHEMA_VERSION:
            raise DatabaseError(f"{self.path}: schema version {current} is newer than this "
                                f"asaf-bdi ({SCHEMA_VERSION}); upgrade asaf-bdi")
        return current

    # ---- permanent data
    def seed(self, digest: Optional[str] = None) -> None:
        """The recorded trials of the thesis and the pre-defined values of the shipped
        plans (data: asaf_bdi/predefined.py), as this package ships them. A database an
        older asaf-bdi seeded holds its copies: they are replaced (the shipped trials'
        readings and labels, every pre-defined table), in one transaction, and the
        digest of what it now holds is stored. Trials recorded with ``run --no-mind``
        and every run are left as they are."""
        from .asaf.config import thesis_initial_cdvs
        from .predefined import load_rows

        with shipped("data", "thesis_trials.csv").open(newline="") as fh:
            rows = list(csv.DictReader(fh))
        cdvs = thesis_initial_cdvs()
        trials: dict = {}
        for r in rows:
            trials.setdefault(r["trial"], (r["scenario"], r["interaction"], r["model"],
                                           r["joint"], r["source"], cdvs.get(r["trial"]),
                                           r["trial"]))
        with self.conn:
            conn = self.conn
            conn.executemany("UPDATE trials SET scenario = ?, interaction = ?, model = ?, "
                             "joint = ?, source = ?, initial_cdv = ? WHERE id = ?",
                             trials.values())
            conn.executemany("INSERT OR IGNORE INTO trials (scenario, interaction, model, "
                             "joint, source, initial_cdv, id) VALUES (?,?,?,?,?,?,?)",
                             trials.values())
            conn.executemany("DELETE FROM trial_readings WHERE trial_id = ?",
                             [(t,) for t in trials])
            conn.executemany(
                "INSERT INTO trial_readings VALUES (?,?,?,?)",
                [(r["trial"], int(r["seq"]), float(r["time_s"]) if r["time_s"] else None,
                  float(r["value_rad"])) for r in rows])
            data = load_rows()
            for table, width in (("pain_definitions", 4), ("faulty_regions", 6),
                                 ("awareness_regions", 4), ("parameters", 3),
                                 ("primitive_actions", 4)):
                marks = ",".join("?" * width)
                conn.execute(f"DELETE FROM {table}")
                conn.executemany(f"INSERT INTO {table} VALUES ({marks})",
                                 [tuple(row) for row in data[table]])
            conn.execute("INSERT OR REPLACE INTO shipped VALUES ('seed', ?)",
                         (digest or shipped_digest(),))

    def trials(self) -> list[dict]:
        cur = self.conn.execute(
            "SELECT t.id, t.scenario, t.interaction, t.model, t.joint, t.source, t.initial_cdv, "
            "count(r.seq) "
            "FROM trials t JOIN trial_readings r ON r.trial_id = t.id GROUP BY t.id "
            "ORDER BY t.rowid")
        keys = ("id", "scenario", "interaction", "model", "joint", "source", "initial_cdv",
                "readings")
        return [dict(zip(keys, row)) for row in cur]

    def trial(self, trial_id: str) -> Optional[dict]:
        for t in self.trials():
            if t["id"] == trial_id:
                return t
        return None

    def trial_readings(self, trial_id: str) -> list[tuple]:
        return self.conn.execute("SELECT seq, time_s, value_rad FROM trial_readings WHERE "
                                 "trial_id = ? ORDER BY seq", (trial_id,)).fetchall()

    # ---- temporary data
    def start_run(self, **run) -> int:
        """A new run, ``running``; its readings will be recorded, so the writer process
        starts now if it has not (``start_writer``), and the run is not under way until it
        has (``ready``)."""
        self.start_writer()
        self.ready()
        with self.conn:
            cur = self.conn.execute(
                "INSERT INTO runs (started, source, trial_id, model, predictor, joint, plan, "
                "seed, initial_cdv, exteroceptive, status, profile, pid, host) "
                "VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?)",
                (time.time(), run["source"], run.get("trial_id"), run["model"], run["predictor"],
                 run.get("joint"), run["plan"], run["seed"], run.get("initial_cdv"),
                 int(run.get("exteroceptive", False)), "running", run.get("profile"),
                 os.getpid(), socket.gethostname()))
            return cur.lastrowid

    def store_program(self, run_id: int, program) -> None:
        """A run's plan library: its source files with their hashes, the whole program as
        one text, and its event-goal pairs (``program``: a checked ``program.Program``)."""
        from .program import flattened, pairs_of
        whole = flattened(program)
        with self.conn:
            self.conn.execute("UPDATE runs SET program = ?, program_sha256 = ? WHERE id = ?",
                              (whole, _sha256(whole), run_id))
            self.conn.executemany(
                "INSERT OR REPLACE INTO run_plans VALUES (?,?,?,?)",
                [(run_id, file, _sha256(text), text) for file, text in program.files().items()])
            self.conn.executemany("INSERT OR REPLACE INTO run_pairs VALUES (?,?,?,?,?)",
                                  [(run_id, i, text, at, priority) for i, (text, at, priority)
                                   in enumerate(pairs_of(program))])

    def plan_library(self, run_id: int) -> dict:
        """What a run stored of its plans: {"files": [(file, sha256, lines)], "pairs":
        [(pair, at, priority)], "program": text or None, "sha256": ...}."""
        row = self.conn.execute("SELECT program, program_sha256 FROM runs WHERE id = ?",
                                (run_id,)).fetchone()
        files = [(f, h, text.count("\n") + (not text.endswith("\n") and bool(text)))
                 for f, h, text in self.conn.execute(
                     "SELECT file, sha256, text FROM run_plans WHERE run_id = ? ORDER BY rowid",
                     (run_id,))]
        pairs = self.conn.execute("SELECT pair, at, priority FROM run_pairs WHERE run_id = ? "
                                  "ORDER BY idx", (run_id,)).fetchall()
        return {"program": row[0] if row else None, "sha256": row[1] if row else None,
                "files": files, "pairs": [tuple(p) for p in pairs]}

    def store_trial(self, trial: dict, rows: list) -> None:
        """A recorded interaction as a trial: its metadata (the keys of ``trials()``) and
        its (seq, time_s, value_rad) rows."""
        with self.conn:
            self.conn.execute("INSERT INTO trials VALUES (?,?,?,?,?,?,?)",
                              (trial["id"], trial["scenario"], trial["interaction"],
                               trial["model"], trial["joint"], trial["source"],
                               trial.get("initial_cdv")))
            self.conn.executemany("INSERT INTO trial_readings VALUES (?,?,?,?)",
                                  [(trial["id"], seq, t, db_writer.real(v)) for seq, t, v in rows])

    def store_recording(self, source: str, joint: str, seed: int, interaction: str,
                        described: str, rows: list) -> str:
        """A run without the mind (the offline pipeline: record first, replay later): a
        run row, and its (seq, time_s, value) rows as the trial ``run-N``, whose id it
        returns."""
        run_id = self.start_run(source=source, model="none", predictor="none", joint=joint,
                                plan="", seed=seed, initial_cdv=None, exteroceptive=False,
                                profile=None)
        trial = f"run-{run_id}"
        self.store_trial({"id": trial, "scenario": "online", "interaction": interaction,
                          "model": "none", "joint": joint, "source": described}, rows)
        self.finish_run(run_id, "completed", None)
        return trial

    def run_readings(self, run_id: int, joint: str) -> list[tuple]:
        """The (seq, time_s, value) readings a run stored of one joint."""
        self.flush()
        return self.conn.execute("SELECT seq, time_s, value FROM beliefs WHERE run_id = ? AND "
                                 "joint = ? ORDER BY seq", (run_id, joint)).fetchall()

    def record(self, run_id: int, rec: dict, trace: list) -> None:
        """Queue one reading and the agent cycles it caused for the writer process, which
        makes their rows and commits them with its next batch. ``trace``: those cycles'
        records in a TraceRecorder's flat layout (core/trace.py InPlace.take), given away
        to the database; ``[]`` for none. What is queued goes to the
        writer pickled, in one write every SEND_EVERY readings or SEND_S seconds. The run
        waits only when MAX_UNCOMMITTED readings are queued and not yet committed."""
        if self._failure is not None:
            raise self._write_failed()
        if self._torn_send or self._torn_recv:
            self._stop_writer()
        if self._pipe is None:
            self.start_writer()
        # its columns taken now, as plain values: the record is the caller's once this
        # returns (what they hold, the trace's entries, the caller gives away)
        due = self._box.add(run_id, rec, trace)
        if due:
            self._send()
            if due == 2:  # MAX_UNCOMMITTED queued and not committed: wait for one
                self._answers(until=self._box.queued - self.MAX_UNCOMMITTED + 1)
            else:
                self._answers()

    def _write_failed(self) -> DatabaseError:
        """What the writer's failure means for the user (a full disk is not damage)."""
        err = explain(self.path, RuntimeError(self._failure))
        return DatabaseError(str(err).replace(f"{self.path}: ", f"{self.path}: writing "
                                              "failed: ", 1), damaged=err.damaged)

    def _send(self) -> None:
        """Write the queued readings to the writer, as one message; they leave the queue
        once it is whole (_write)."""
        message = self._box.message()
        if message:
            self._write(message, queue=True)

    def _write(self, message: bytes, queue: bool = False) -> None:
        """One message to the writer, whole: an interrupt is held until it is sent.
        ``queue``: it carries the queued readings, which leave the queue inside the hold
        once the message is whole. A Ctrl-C that came before the hold began is raised as it begins, with
        nothing sent and the queue kept; one held meanwhile is raised as it ends, the
        queue emptied (emptied before the write, a queue lost so left the run's last
        flush waiting for ever for readings it had counted)."""
        with HeldSignals():  # a held interrupt is raised as this ends, the message whole
            try:
                self._pipe.send_bytes(message)
            except (EOFError, OSError) as err:
                self._failure = f"the writer process stopped ({err})"
                raise self._write_failed() from None
            except BaseException:  # an interrupt the handlers could not hold, mid-write
                self._torn_send = True
                raise
            if queue:
                self._box.sent()

    def ready(self) -> None:
        """Wait until the writer process has opened the database: it answers ``ok 0``
        then, before anything else. A run's first readings so do not wait for it to start
        (some 40 ms, more than a replay's setup): storing 2,000 readings as fast as they
        came, the run stopped at its 192nd for 24 to 42 ms (three runs) when it did not
        wait here."""
        if self._pipe is not None and not self._torn_send and not self._torn_recv:
            self._answers(started=True)

    def _answers(self, until: Optional[int] = None, started: bool = False) -> None:
        """Read the writer's answers: those waiting; with ``until``, every answer until
        that many readings are committed; with ``started``, until the writer's first
        answer has come (or, for both, until the writer failed or stopped)."""
        pipe, readable = self._pipe, self._readable
        while True:
            if started or until is not None:
                if self._failure is not None or (
                        self._heard if started else self._box.committed >= until):
                    return
            elif not readable(0):
                return
            while not readable(0.5):  # waited for with Ctrl-C let through
                pass
            with HeldSignals():  # read, once there, with it held
                try:
                    text = pipe.recv_bytes().decode("utf-8")
                except (EOFError, OSError) as err:
                    self._failure = self._failure or f"the writer process stopped ({err})"
                    return
                except BaseException:  # an interrupt the handlers could not hold, mid-read
                    self._torn_recv = True
                    raise
                # counted before the block ends, where a Ctrl-C held during the read is
                # raised: an answer read and not counted left the run's last flush
                # waiting for commits the writer had already reported
                self._heard = True
                status, n, *detail = text.split(" ", 2)
                self._box.committed += int(n)
                if status != "ok":
                    self._failure = self._failure or (detail[0] if detail else status)

    def start_writer(self) -> None:
        """Start the writer, a process that makes the rows and commits them
        (asaf_bdi/db_writer.py), unless it runs. It takes some 40 ms to start; a reading
        sent before then waits in the pipe, and the run waits once the pipe is full. So a
        command that will store a run opens its database with ``writer=True``, before its
        setup (plans, simulator); ``start_run`` starts it otherwise."""
        if self._pipe is None:
            self._pipe, self._wait_writer = db_writer.start(str(self.path), BUSY_TIMEOUT_S,
                                                      self.FLUSH_S, self.BATCH)
            self._readable = readable(self._pipe)
            self._heard = False

    def _stop_writer(self) -> None:
        """Send what is queued, then STOP, read the answers, close the pipe and wait for
        the writer to end. After an interrupt tore a message on the pipe (possible only
        off the main thread, see HeldSignals), neither side can read the other's next
        one: then what cannot be said is skipped (the queue and STOP after a torn write,
        the answers after a torn read), and closing the pipe makes the writer commit every
        whole reading it got before it ends. A new one starts with the next reading."""
        torn = self._torn_send or self._torn_recv
        try:
            if not self._torn_send:
                self._send()
                self._write(db_writer.STOP)
                if not torn:
                    self._answers(until=self._box.queued)
        except (EOFError, OSError, DatabaseError):
            pass
        self._box.drop()
        self._pipe.close()
        self._wait_writer(BUSY_TIMEOUT_S)
        self._pipe = self._readable = None
        if torn:
            self._box.committed = self._box.queued  # all the writer will ever commit
        self._torn_send = self._torn_recv = False

    def flush(self) -> None:
        """Wait until every reading queued is committed."""
        if self._torn_send or self._torn_recv:
            self._stop_writer()
        if self._pipe is not None and self._box.committed < self._box.queued \
                and self._failure is None:
            try:
                self._send()
                self._write(db_writer.FLUSH)
            except (EOFError, OSError, DatabaseError) as err:
                self._failure = self._failure or f"the writer process stopped ({err})"
            self._answers(until=self._box.queued)
        if self._failure is not None:
            raise self._write_failed()

    # ---- sweeps (asaf_bdi/sweep.py)
    def sweep_id(self, name: str, digest: str, config: str) -> int:
        """The sweep of this configuration (``digest``), made on first use."""
        with self.conn:
            self.conn.execute("INSERT OR IGNORE INTO sweeps (name, digest, config, created) "
                              "VALUES (?,?,?,?)", (name, digest, config, time.time()))
        return self.conn.execute("SELECT id FROM sweeps WHERE digest = ?",
                                 (digest,)).fetchone()[0]

    def sweep_done(self, sweep_id: int) -> set:
        """(point, scenario, seed) of every episode the sweep has stored."""
        return set(self.conn.execute("SELECT point, scenario, seed FROM sweep_episodes "
                                     "WHERE sweep_id = ?", (sweep_id,)))

    def store_sweep_episodes(self, sweep_id: int, rows: list) -> None:
        """(point, scenario, seed, params JSON, summary JSON) rows, in one transaction."""
        with self.conn:
            self.conn.executemany("INSERT OR REPLACE INTO sweep_episodes (sweep_id, point, "
                                  "scenario, seed, params, summary) VALUES (?,?,?,?,?,?)",
                                  [(sweep_id, *row) for row in rows])

    def sweep_summaries(self, sweep_id: int) -> list:
        """(point, scenario, summary) of every stored episode, in point and seed order."""
        return [(point, scenario, json.loads(summary)) for point, scenario, summary in
                self.conn.execute("SELECT point, scenario, summary FROM sweep_episodes WHERE "
                                  "sweep_id = ? ORDER BY point, scenario, seed", (sweep_id,))]

    def store_calibration(self, name: str, result: dict) -> int:
        with self.conn:
            return self.conn.execute("INSERT INTO calibrations (name, made, result) VALUES "
                                     "(?,?,?)", (name, time.time(), json.dumps(result))).lastrowid

    def calibration(self, name: str) -> Optional[dict]:
        row = self.conn.execute("SELECT result FROM calibrations WHERE name = ? ORDER BY id DESC "
                                "LIMIT 1", (name,)).fetchone()
        return json.loads(row[0]) if row else None

    def mark_stale_runs(self) -> int:
        """Runs left "running" by a process of this host that no longer exists (killed
        with kill -9, or a crash) become "interrupted". Returns how many."""
        host = socket.gethostname()
        stale = [rid for rid, pid in self.conn.execute(
            "SELECT id, pid FROM runs WHERE status = 'running' AND host = ?", (host,))
            if pid is None or not _alive(pid)]
        if stale:
            with self.conn:
                self.conn.executemany("UPDATE runs SET status = 'interrupted' WHERE id = ?",
                                      [(rid,) for rid in stale])
        return len(stale)

    def finish_run(self, run_id: int, status: str, stop_seq: Optional[int]) -> None:
        self.flush()
        with self.conn:
            self.conn.execute("UPDATE runs SET status = ?, stop_seq = ?, finished = ? WHERE id = ?",
                              (status, stop_seq, time.time(), run_id))

    def run(self, ref: str) -> Optional[dict]:
        """A run by id, or ``last``."""
        self.flush()
        if ref == "last":
            row = self.conn.execute("SELECT * FROM runs ORDER BY id DESC LIMIT 1").fetchone()
        else:
            try:
                row = self.conn.execute("SELECT * FROM runs WHERE id = ?", (int(ref),)).fetchone()
            except (ValueError, OverflowError):  # not a number, or no run could have that id
                return None
        if row is None:
            return None
        cols = [d[0] for d in self.conn.execute("SELECT * FROM runs LIMIT 0").description]
        return dict(zip(cols, row))

    READING_TABLES = ("beliefs", "predictions", "pain", "recommendations", "goals",
                      "intentions", "actions")
    # the tables clustered on their primary key (no rowid: migration 10), by that key's order
    CLUSTERED = {"beliefs": "seq, joint", "predictions": "seq, joint, step",
                 "recommendations": "seq, joint"}

    def runs(self, *, profile: Optional[str] = None, model: Optional[str] = None,
             source: Optional[str] = None, status: Optional[str] = None,
             limit: Optional[int] = None) -> list[dict]:
        """The stored runs, newest first, each with how many readings it stored (a run
        without the mind: those of the trial it recorded); only
        those of ``profile``, ``model`` (spd, pain_matrix), ``status`` and whose source
        (a trial, a CSV, ``sim:SCENARIO``) contains ``source``, if given."""
        self.flush()
        where, params = [], []
        for column, value in (("r.profile", profile), ("r.model", model),
                              ("r.status", status)):
            if value is not None:
                where.append(f"{column} = ?")
                params.append(value.replace("-", "_") if column == "r.model" else value)
        if source is not None:
            where.append("instr(r.source, ?) > 0")
            params.append(source)
        sql = ("SELECT r.*, coalesce(nullif((SELECT count(*) FROM beliefs b WHERE b.run_id "
               "= r.id), 0), (SELECT count(*) FROM trial_readings t WHERE t.trial_id = 'run-' "
               "|| r.id)) AS readings FROM runs r" + (" WHERE " + " AND ".join(where) if where else "") +
               " ORDER BY r.id DESC" + (" LIMIT ?" if limit is not None else ""))
        cur = self.conn.execute(sql, params + ([int(limit)] if limit is not None else []))
        cols = [d[0] for d in cur.description]
        return [dict(zip(cols, row)) for row in cur]

    def delete_runs(self, ids) -> list[int]:
        """Delete the runs of ``ids`` with everything they stored (their readings, the
        mind's rows, their plans) and the trial a run recorded (``run-N``, from a run
        without the mind); the ids that were there. A run still under way is refused
        (DatabaseError)."""
        self.flush()
        ids = sorted({int(i) for i in ids})
        marks = ",".join("?" * len(ids))
        found = {rid: status for rid, status in self.conn.execute(
            f"SELECT id, status FROM runs WHERE id IN ({marks})", ids)} if ids else {}
        running = [rid for rid, status in found.items() if status == "running"]
        if running:
            raise DatabaseError(f"run {running[0]} is under way (status running); stop it "
                                f"first, or run asaf-bdi runs again once it has ended")
        gone = sorted(found)
        if not gone:
            return []
        marks = ",".join("?" * len(gone))
        with self.conn:
            for table in self.READING_TABLES + ("run_plans", "run_pairs"):
                self.conn.execute(f"DELETE FROM {table} WHERE run_id IN ({marks})", gone)
            recorded = [f"run-{rid}" for rid in gone]
            trial_marks = ",".join("?" * len(recorded))
            self.conn.execute(f"DELETE FROM trial_readings WHERE trial_id IN ({trial_marks})",
                              recorded)
            self.conn.execute(f"DELETE FROM trials WHERE id IN ({trial_marks})", recorded)
            self.conn.execute(f"DELETE FROM runs WHERE id IN ({marks})", gone)
        return gone

    def rows(self, table: str, run_id: int, seqs=None, joint: Optional[str] = None) -> list[dict]:
        """A run's rows of one table, in reading order; only those of ``seqs`` and of
        ``joint`` if given."""
        self.flush()
        if table not in self.READING_TABLES:
            raise ValueError(table)
        where, params = "run_id = ?", [run_id]
        if joint is not None:
            where += " AND joint = ?"
            params.append(joint)
        if seqs is not None:
            seqs = sorted(seqs)
            where += f" AND seq IN ({','.join('?' * len(seqs))})"
            params += seqs
        order = self.CLUSTERED.get(table, "seq, rowid")  # rows of a reading as written
        cur = self.conn.execute(f"SELECT * FROM {table} WHERE {where} ORDER BY {order}",
                                params)
        cols = [d[0] for d in cur.description]
        return [dict(zip(cols, r)) for r in cur]

    def readings(self, run_id: int, joint: Optional[str] = None) -> tuple[int, Optional[int]]:
        """(how many readings a run stored, the seq of its last), of one joint if given."""
        self.flush()
        return self.conn.execute("SELECT count(*), max(seq) FROM beliefs WHERE run_id = ?1 "
                                 "AND (?2 IS NULL OR joint = ?2)", (run_id, joint)).fetchone()

    def joints(self, run_id: int) -> list[str]:
        """The joints a run stored readings of."""
        self.flush()
        return [j for (j,) in self.conn.execute(
            "SELECT DISTINCT joint FROM beliefs WHERE run_id = ? ORDER BY joint", (run_id,))]

    def eventful(self, run_id: int, limit: int, joint: Optional[str] = None) -> list[int]:
        """The first ``limit`` seqs of a run with pain, an action or a warning (of one
        joint if given)."""
        self.flush()
        return [seq for (seq,) in self.conn.execute(
            "SELECT seq FROM pain WHERE run_id = ?1 AND (?3 IS NULL OR joint = ?3) UNION "
            "SELECT seq FROM actions WHERE run_id = ?1 AND status != 'dispatched' "
            "AND (?3 IS NULL OR joint = ?3) UNION "
            "SELECT seq FROM recommendations WHERE run_id = ?1 AND warning != 'none' "
            "AND (?3 IS NULL OR joint = ?3) ORDER BY seq LIMIT ?2", (run_id, limit, joint))]

    def close(self) -> None:
        """Commit what was queued, stop the writer, close the file."""
        if self._pipe is not None:
            self._stop_writer()
        self.conn.close()


def shipped_digest() -> str:
    """The digest of the data a database is seeded with: the thesis's trials and the
    pre-defined values, as the package ships them."""
    import hashlib
    h = hashlib.sha256()
    for name in ("thesis_trials.csv", "trials.yaml", "predefined.json"):
        h.update(shipped("data", name).read_bytes())
    return h.hexdigest()


def _sha256(text: str) -> str:
    import hashlib
    return hashlib.sha256(text.encode("utf-8")).hexdigest()

