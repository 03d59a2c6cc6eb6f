"""What a hard kill (kill -9) can lose, tested for real: `asaf-bdi replay` and
`asaf-bdi run` are killed at seeded random moments while they print readings; then the
database must pass SQLite's integrity check, hold every printed reading but at most
Database.MAX_UNCOMMITTED of them, and show the run as interrupted once reopened."""

from __future__ import annotations

import json
import os
import random
import signal
import sqlite3
import subprocess
import sys
from contextlib import contextmanager
from pathlib import Path

import pytest

from asaf_bdi.database import Database

BOUND = Database.MAX_UNCOMMITTED  # readings printed but not yet committed, at most



@contextmanager
def _cut_short(why: str, after_s: float = 30):
    """A wait for ever inside the block raises TimeoutError(why) after ``after_s``, and
    again every second (a replay that hangs in its end flushes twice)."""
    def waited(*_):
        raise TimeoutError(why)
    before = signal.signal(signal.SIGALRM, waited)
    signal.setitimer(signal.ITIMER_REAL, after_s, 1)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, before)

def _long_csv(path: Path, n: int = 6000) -> Path:
    rows = ["seq,time_s,value_rad"] + [f"{i},{(i - 1) * 0.01:.2f},{0.5 + 0.2 * ((i // 50) % 2)}"
                                       for i in range(1, n + 1)]
    path.write_text("\n".join(rows) + "\n")
    return path


def _kill_after(argv, lines: int, is_reading, env) -> list:
    """Start the command, kill -9 it once it has printed ``lines`` reading lines, and
    return every reading line it printed."""
    proc = subprocess.Popen([sys.executable, "-u", "-m", "asaf_bdi.cli", *map(str, argv)],
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
                            env=env)
    seen = []
    try:
        for line in proc.stdout:
            if is_reading(line):
                seen.append(line)
                if len(seen) >= lines:
                    proc.send_signal(signal.SIGKILL)
                    break
    finally:
        proc.wait(timeout=60)
    seen += [line for line in proc.stdout.read().splitlines() if is_reading(line)]
    assert proc.returncode == -signal.SIGKILL, "the command ended before it was killed"
    return seen


def _check(db_path: Path, printed: int) -> None:
    con = sqlite3.connect(db_path)
    assert con.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    con.close()
    db = Database(db_path)  # the stale-run check runs on open
    run = db.run("last")
    stored = len(db.rows("beliefs", run["id"]))
    assert run["status"] == "interrupted"
    assert printed - BOUND <= stored, f"printed {printed}, stored {stored}"
    db.close()


def _env(tmp_path):
    env = dict(os.environ)
    env["ASAF_BDI_DB"] = str(tmp_path / "unused.sqlite")
    return env


@pytest.mark.parametrize("kill_seed", [1, 2, 3])
def test_kill_9_of_a_replay_loses_at_most_the_bound(tmp_path, kill_seed):
    data = _long_csv(tmp_path / "long.csv")
    db = tmp_path / "k.sqlite"
    lines = random.Random(kill_seed).randint(50, 4000)
    seen = _kill_after(["replay", data, "--db", db, "--no-halt"], lines,
                       lambda line: line[:4].strip().isdigit(), _env(tmp_path))
    _check(db, len(seen))


@pytest.mark.parametrize("kill_seed", [1, 2])
def test_kill_9_of_a_simulated_run_loses_at_most_the_bound(tmp_path, kill_seed):
    pytest.importorskip("pybullet")
    db = tmp_path / "r.sqlite"
    lines = random.Random(kill_seed).randint(20, 200)
    seen = _kill_after(["run", "--json", "--db", db, "--out", tmp_path, "--seed", kill_seed],
                       lines, lambda line: line.startswith('{"seq"'), _env(tmp_path))
    assert all(json.loads(line)["seq"] for line in seen)
    _check(db, len(seen))


def test_sigterm_marks_the_run_interrupted_at_once(tmp_path):
    data = _long_csv(tmp_path / "long.csv")
    db = tmp_path / "t.sqlite"
    proc = subprocess.Popen([sys.executable, "-u", "-m", "asaf_bdi.cli", "replay", str(data),
                             "--db", str(db), "--no-halt"], stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, text=True, env=_env(tmp_path))
    for n, line in enumerate(proc.stdout):
        if n > 100:
            proc.send_signal(signal.SIGTERM)
            break
    proc.stdout.read()
    proc.wait(timeout=60)
    assert proc.returncode == 128 + signal.SIGTERM
    con = sqlite3.connect(db)  # read as it is: no stale-run check
    assert con.execute("SELECT status FROM runs ORDER BY id DESC").fetchone()[0] == "interrupted"


def test_ctrl_c_to_the_terminal_keeps_every_printed_reading(tmp_path):
    """Ctrl-C reaches the run and its writer process alike (one process group): the
    writer ignores it, and commits what the run sends it as the run stops."""
    data = _long_csv(tmp_path / "long.csv")
    db = tmp_path / "c.sqlite"
    proc = subprocess.Popen([sys.executable, "-u", "-m", "asaf_bdi.cli", "replay", str(data),
                             "--db", str(db), "--no-halt"], stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, text=True, env=_env(tmp_path),
                            start_new_session=True)
    seen = []
    for line in proc.stdout:
        if line[:4].strip().isdigit():
            seen.append(line)
            if len(seen) > 300:
                os.killpg(proc.pid, signal.SIGINT)
                break
    seen += [line for line in proc.stdout.read().splitlines() if line[:4].strip().isdigit()]
    proc.wait(timeout=60)
    assert proc.returncode == 130
    con = sqlite3.connect(db)
    run_id, status = con.execute("SELECT id, status FROM runs ORDER BY id DESC").fetchone()
    stored = con.execute("SELECT count(*) FROM beliefs WHERE run_id = ?", (run_id,)).fetchone()[0]
    assert status == "interrupted" and stored >= len(seen)


@pytest.mark.parametrize("side", ["answer", "readings"])
def test_an_interrupt_that_tears_a_message_on_the_pipe_loses_no_reading(tmp_path, side):
    """Ctrl-C can come in the middle of a message on the pipe to the writer, so that the
    next one would be read from the wrong byte: the database then ends that writer, which
    commits every whole reading it got (a new one starts for the next run)."""
    from asaf_bdi.plugins.replay_episode import replay
    db = Database(tmp_path / "t.sqlite", writer=True)

    def interrupt(rec):
        if rec["seq"] != 30:
            return
        conn = db._pipe
        if side == "answer":  # half an answer's header read, then Ctrl-C
            def torn(*_):
                conn._recv(2)
                raise KeyboardInterrupt
            conn.recv_bytes = torn
            db.flush()
        else:  # Ctrl-C as the run starts a write: nothing of it went out
            def torn(*_):
                raise KeyboardInterrupt
            conn.send_bytes = torn
            db.flush()

    data = str(_long_csv(tmp_path / "long.csv", 100))
    with pytest.raises(KeyboardInterrupt):
        replay(data, db=db, on_record=interrupt, halt=False)
    run = db.run("last")
    stored = [b["seq"] for b in db.rows("beliefs", run["id"])]
    assert run["status"] == "interrupted"
    # a torn answer loses nothing; a torn write, the readings it carried
    assert stored == list(range(1, 31)) if side == "answer" else stored == sorted(stored)
    replay(data, db=db, halt=False)  # a new writer for the next run
    assert len(db.rows("beliefs", db.run("last")["id"])) == 100
    db.close()


def test_ctrl_c_while_an_answer_is_read_counts_the_answer(tmp_path):
    """Ctrl-C that arrives while the run reads the writer's answer is held until the
    answer is whole, then raised: the answer still counts, so the run's end does not wait
    for commits the writer has already reported (it waited for ever)."""
    from asaf_bdi.plugins.replay_episode import replay
    db = Database(tmp_path / "a.sqlite", writer=True)

    def interrupt(rec):
        if rec["seq"] != 30:
            return
        conn = db._pipe
        real = conn.recv_bytes

        def ctrl_c_mid_read(*args):
            conn.recv_bytes = real  # once
            signal.raise_signal(signal.SIGINT)  # arrives now; the read goes on
            return real(*args)
        conn.recv_bytes = ctrl_c_mid_read
        db.flush()

    with _cut_short("the run's end waits for commits the writer already reported"), \
            pytest.raises(KeyboardInterrupt):
        replay(str(_long_csv(tmp_path / "long.csv", 100)), db=db, on_record=interrupt,
               halt=False)
    assert db._box.committed == db._box.queued  # every answer read was counted
    run = db.run("last")
    assert run["status"] == "interrupted"
    assert [b["seq"] for b in db.rows("beliefs", run["id"])] == list(range(1, 31))
    db.close()


def test_ctrl_c_just_before_a_write_to_the_writer_keeps_its_readings(tmp_path, monkeypatch):
    """Ctrl-C pending as the run starts a write to the writer is raised as the hold on
    interrupts begins, before anything is sent: the readings stay queued and the run's
    end sends them (it lost them and waited for ever for their commits)."""
    from asaf_bdi import database
    from asaf_bdi.plugins.replay_episode import replay
    db = Database(tmp_path / "b.sqlite", writer=True)
    real = database.HeldSignals

    class PendingCtrlC(real):
        def __enter__(self):  # the pending Ctrl-C runs at the hold's first line
            database.HeldSignals = real  # once
            raise KeyboardInterrupt

    def interrupt(rec):
        if rec["seq"] == 30:
            monkeypatch.setattr(database, "HeldSignals", PendingCtrlC)
            db.flush()

    with _cut_short("the run's end waits for readings it never sent"), \
            pytest.raises(KeyboardInterrupt):
        replay(str(_long_csv(tmp_path / "long.csv", 100)), db=db, on_record=interrupt,
               halt=False)
    run = db.run("last")
    assert run["status"] == "interrupted"
    assert [b["seq"] for b in db.rows("beliefs", run["id"])] == list(range(1, 31))
    db.close()


def test_ctrl_c_during_a_write_to_the_writer_waits_for_the_write(tmp_path):
    """Ctrl-C that arrives while the run writes readings to the pipe is held until the
    message is whole, then raised: every reading sent is stored."""
    from asaf_bdi.plugins.replay_episode import replay
    db = Database(tmp_path / "h.sqlite", writer=True)
    sent = []

    def interrupt(rec):
        if rec["seq"] != 30:
            return
        conn = db._pipe
        real = conn.send_bytes

        def ctrl_c_mid_write(buf):
            conn.send_bytes = real  # once
            signal.raise_signal(signal.SIGINT)  # arrives now; the write goes on
            real(buf)
            sent.append(len(buf))
        conn.send_bytes = ctrl_c_mid_write
        db.flush()

    with pytest.raises(KeyboardInterrupt):
        replay(str(_long_csv(tmp_path / "long.csv", 100)), db=db, on_record=interrupt,
               halt=False)
    run = db.run("last")
    assert sent and run["status"] == "interrupted"
    assert [b["seq"] for b in db.rows("beliefs", run["id"])] == list(range(1, 31))
    db.close()


# ---- at a robot's 10 ms sensing: what a hard kill or a SIGTERM of the group loses

REALTIME_BOUND = 5  # readings: 50 ms at 10 ms sensing (Database.SEND_S + FLUSH_S + a poll)


def kill_during_a_naoqi_run(tmp_path: Path, how: str, after: int) -> tuple:
    """``asaf-bdi run --robot-url`` on a virtual NAO at rest, storing, stopped once it has
    printed ``after`` readings: ``how`` is "run" (kill -9 of the run alone), "group"
    (kill -9 of its process group: the run and its writer) or "term" (SIGTERM to the
    group). Returns (readings printed, readings stored, the run's exit status)."""
    from asaf_nao.naoqi_server import Served
    db = tmp_path / f"{how}-{after}.sqlite"
    with Served("--scenario", "rest") as nao:
        proc = subprocess.Popen([sys.executable, "-u", "-m", "asaf_bdi.cli", "run",
                                 "--robot-url", nao.url, "--json", "--db", str(db),
                                 "--duration", "20"],
                                stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
                                env=_env(tmp_path), start_new_session=True)
        printed = 0
        try:
            for line in proc.stdout:
                printed += line.startswith('{"seq"')
                if printed >= after:
                    if how == "run":
                        proc.send_signal(signal.SIGKILL)
                    else:
                        os.killpg(proc.pid, signal.SIGKILL if how == "group" else
                                  signal.SIGTERM)
                    break
            printed += sum(line.startswith('{"seq"') for line in proc.stdout)
        finally:
            proc.wait(timeout=60)
    con = sqlite3.connect(db)
    assert con.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    stored = con.execute("SELECT count(*) FROM beliefs").fetchone()[0]
    con.close()
    return printed, stored, proc.returncode


@pytest.mark.parametrize("how, after", [("run", 60), ("group", 90), ("group", 150),
                                        ("term", 120)])
def test_a_kill_at_10_ms_sensing_loses_at_most_50_ms_of_readings(tmp_path, how, after):
    pytest.importorskip("qi")
    pytest.importorskip("pybullet")
    printed, stored, code = kill_during_a_naoqi_run(tmp_path, how, after)
    assert printed - REALTIME_BOUND <= stored <= printed + 1, (printed, stored)
    if how == "term":
        assert code == 128 + signal.SIGTERM  # the run unwound and said so
        assert stored >= printed  # its writer outlived the group's SIGTERM: nothing lost
    else:
        assert code == -signal.SIGKILL
