"""Per-reading cost of a full Robot Mind cycle, with the database on and off.

    .venv/bin/python bench/asaf_cycle.py [--readings 2000] [--runs 5] [--instructions]

A full cycle per reading: special check, pattern data acquisition, prediction, SPD,
the warning and pain events into the agent, the agent's cycles running spd.plan, and,
with the database on, the reading's rows and trace records written and committed. The
readings are a seeded 0.2 Hz elbow swing sampled at 0.52 s that stays below the faulty
region, so no Stop Now cuts the run short; a push every 40 readings makes it warn.

Each timed run must do its job: both ways warn at the same readings, and the run stored
is in the database whole (completed, a row of each reading, its warnings and actions);
otherwise the benchmark stops with exit status 2. The last lines give the database's
rate and p99 against the targets.
"""

from __future__ import annotations

import argparse
import math
import random
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from harness import (counted_per, have_callgrind, machine, use_project_python,  # noqa: E402
                     watching)

use_project_python(__file__)

from asaf_bdi.asaf.config import from_program
from asaf_bdi.asaf.mind import RobotMind
from asaf_bdi.plugins.replay_episode import replay
from asaf_bdi.core.agent import Agent
from asaf_bdi.database import Database
from asaf_bdi.plugins.discovery import build_registry
from asaf_bdi.program import load
from asaf_bdi.resources import shipped


RATE_TARGET = 0.8  # the full cycle storing, against the same without the database
P99_TARGET = 2.0  # its reading-to-reading p99, against the same without the database


def write_trial(path: Path, n: int) -> Path:
    rng = random.Random(3)
    q = 2 * math.pi / 4096  # 12-bit quantisation
    lines = ["seq,time_s,value_rad"]
    for i in range(n):
        t = 0.52 * i
        v = 0.75 + 0.6 * math.sin(2 * math.pi * 0.2 * t) + rng.gauss(0, 0.004)
        if i % 40 == 39:
            v += 0.12  # a push: the predictions reach the region, the mind warns
        lines.append(f"{i + 1},{t:.2f},{round(v / q) * q:.5f}")
    path.write_text("\n".join(lines) + "\n")
    return path


def kernels_only(csv: Path) -> float:
    registry = build_registry(["replay"])
    program = load(shipped("plans", "spd.plan"), registry).raise_on_errors()
    from asaf_bdi.plugins.replay import load_readings
    readings = load_readings(csv, joint="RElbowRoll")
    mind = RobotMind(Agent(program, registry), from_program(Agent(program, registry).program))
    start = time.perf_counter()
    for r in readings:
        mind.assess(r.joint, r.seq, r.time, r.value)
    return len(readings) / (time.perf_counter() - start)


def full(csv: Path, db_path) -> tuple:
    """(readings/s from the first reading until the last is done: recorded, and with the
    database on, committed; readings with a warning; the time each reading took (one
    record to the next); the setup time before the first reading: loading the plan,
    opening and seeding the database; the time each decision took; the teardown: the
    run's end marked in the database, the writer stopped and the file closed)."""
    start = time.perf_counter()
    db = Database(db_path, writer=True) if db_path else None  # as the commands open it
    marks: list = []
    took: list = []
    flushed: list = []
    with watching(RobotMind, "perceive", lambda a, b: took.append(b - a)), \
            watching(Database, "flush", lambda a, b: flushed.append(b)):
        res = replay(str(csv), joint="RElbowRoll", halt=False, db=db,
                     on_start=lambda _: marks.append(time.perf_counter()),
                     on_record=lambda _: marks.append(time.perf_counter()))
    if db:
        db.close()
    end = time.perf_counter()
    done = flushed[-1] if db else marks[-1]
    # marks[0] is replay's on_start, before the run's setup (the database's writer
    # started and waited for, the run and its program stored); the readings are timed
    # from the first one's record, so the rate counts the readings after it
    first = marks[1]
    steps = [b - a for a, b in zip(marks[1:], marks[2:])]
    if db_path:
        stored_all(db_path, res.records)
    return ((len(res.records) - 1) / (done - first),
            sum(1 for r in res.records if r["warning"] != "none"), steps, first - start,
            took, end - done)


class BrokenRun(Exception):
    """A timed run that did not do its job: its figure would measure something else."""


def stored_all(db_path: Path, records: list) -> None:
    """BrokenRun unless the database holds the run whole: marked as ended (not
    interrupted), a belief and a recommendation for every reading, the same warnings as
    the records, and the agent's actions."""
    import sqlite3
    with sqlite3.connect(db_path) as c:
        (run_id, status), = c.execute("SELECT id, status FROM runs")
        counts = {t: c.execute(f"SELECT count(*) FROM {t} WHERE run_id = ?", (run_id,))
                  .fetchone()[0] for t in ("beliefs", "recommendations")}
        warned = c.execute("SELECT count(*) FROM recommendations WHERE run_id = ? AND "
                           "warning != 'none'", (run_id,)).fetchone()[0]
        acted = c.execute("SELECT count(DISTINCT seq) FROM actions WHERE run_id = ?",
                          (run_id,)).fetchone()[0]
    want = sum(1 for r in records if r["warning"] != "none")
    if status not in ("completed", "halted") or set(counts.values()) != {len(records)} or warned != want \
            or not acted:
        raise BrokenRun(f"the database holds run {run_id} {status}, {counts} rows for "
                        f"{len(records)} readings, {warned} warnings of {want}, actions "
                        f"at {acted} readings")


def _spin(n: int) -> int:
    s = 0
    for i in range(n):
        s += i * i
    return s


def fixed_loop(like_s: float, count: int) -> list:
    """The times of ``count`` passes of a loop of plain Python that does the same work
    each time, sized to take about ``like_s`` a pass: the spread this machine gives a
    task of the decision's size by itself (a reference for the decision's p99)."""
    clock, n = time.perf_counter, 1000
    start = clock()
    for _ in range(20):
        _spin(n)
    n = max(1, round(n * like_s / ((clock() - start) / 20)))
    out = []
    for _ in range(count):
        t = clock()
        _spin(n)
        out.append(clock() - t)
    return out


def pct(xs, q):
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(q * len(xs)))]


def bare(readings: int, store: bool) -> None:
    """One replay of the swing, nothing timed (for --instructions, under callgrind)."""
    with tempfile.TemporaryDirectory() as tmp:
        csv = write_trial(Path(tmp) / "swing.csv", readings)
        # Under callgrind the run goes some 50 times slower, and every reading would
        # leave on its own, at SEND_S: counted so, the cost would be the sends of a run
        # sensing every 5 ms or slower. A run storing as fast as it can, the one timed,
        # sends SEND_EVERY readings at a time: counted so here.
        Database.SEND_S = float("inf")
        db = Database(Path(tmp) / "run.sqlite", writer=True) if store else None
        replay(str(csv), joint="RElbowRoll", halt=False, db=db)
        if db:
            db.close()


def instructions(readings: int) -> int:
    """Print the full cycle's instructions a reading, database off and on (the run's
    process and the writer's), counted by callgrind: a replay of ``readings`` less one of
    two."""
    if not have_callgrind():
        return 2
    modes = {mode: lambda n, mode=mode: [sys.executable, __file__, "--bare", mode,
                                         "--readings", str(n)] for mode in ("off", "db")}
    per = counted_per(modes, readings, 2, children=True)  # the writer, with the database
    off, on = per["off"], per["db"]
    print(f"\nRobot Mind cycle in instructions: a replay of {readings} readings less one of "
          f"2, callgrind, PYTHONHASHSEED=0, OPENBLAS_NUM_THREADS=1")
    print(f"machine: {machine()}\n")
    print(f"{'':28} {'the run':>12} {'the writer':>12}")
    print(f"{'full cycle, database off':28} {off[0]:>12,.0f}")
    writer = f"{on[1]:>12,.0f}" if len(on) > 1 else f"{'-':>12}"
    print(f"{'full cycle, database on':28} {on[0]:>12,.0f} {writer}")
    print("\n(instructions a reading; with the database on they spread by a few thousand "
          "from run to run, with the two processes' timing)")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--readings", type=int, default=2000)
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--instructions", action="store_true",
                    help="count the cycle's instructions a reading with valgrind's callgrind "
                         "instead of timing it (a few minutes; the machine's speed does not "
                         "move the counts)")
    ap.add_argument("--bare", choices=("off", "db"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.bare:
        bare(args.readings, args.bare == "db")
        return 0
    if args.instructions:
        return instructions(args.readings)
    with tempfile.TemporaryDirectory() as tmp:
        csv = write_trial(Path(tmp) / "swing.csv", args.readings)
        res = {"kernels only": [], "full cycle, database off": [], "full cycle, database on": []}
        steps = {"full cycle, database off": [], "full cycle, database on": []}
        setup = {"full cycle, database off": [], "full cycle, database on": []}
        teardown = {"full cycle, database off": [], "full cycle, database on": []}
        decided = {"full cycle, database off": [], "full cycle, database on": []}
        warned = 0
        loop: list = []
        for i in range(args.runs):
            print(f"run {i + 1}/{args.runs} ...", file=sys.stderr, flush=True)
            res["kernels only"].append(kernels_only(csv))
            for name, path in (("full cycle, database off", None),
                               ("full cycle, database on", Path(tmp) / f"run{i}.sqlite")):
                try:
                    rate, got, took, before, decisions, after = full(csv, path)
                except BrokenRun as err:
                    print(f"{name}: the run did not do its job: {err}", file=sys.stderr)
                    return 2
                if warned and got != warned:
                    print(f"{name}: {got} readings warned, the other way {warned}",
                          file=sys.stderr)
                    return 2
                warned = got
                res[name].append(rate)
                steps[name] += took
                setup[name].append(before)
                teardown[name].append(after)
                decided[name] += decisions
            # the machine's own spread, timed between the runs, as often as the decisions
            loop += fixed_loop(statistics.median(decided["full cycle, database off"]),
                               len(decisions))
    print(f"\nRobot Mind cycle: {args.readings} readings (SPD, {warned} with a warning), "
          f"median of {args.runs} runs; readings/s from the first reading until the last "
          f"is done (with the database on: committed); setup (plan, database) and teardown "
          f"(the run's end stored, the writer stopped, the file closed) excluded, "
          f"reported apart")
    print(f"{'':28} {'readings/s':>12} {'per reading':>12} {'p99':>9} {'p99.9':>9} "
          f"{'setup':>9} {'teardown':>9}")
    for name, rates in res.items():
        m = statistics.median(rates)
        tail = (f"{pct(steps[name], 0.99) * 1e6:>6.0f} us {pct(steps[name], 0.999) * 1e6:>6.0f} us "
                f"{statistics.median(setup[name]) * 1e3:>6.0f} ms "
                f"{statistics.median(teardown[name]) * 1e3:>6.1f} ms" if name in steps else "")
        print(f"{name:28} {m:>12,.0f} {1e6 / m:>9.0f} us {tail}")
    print("\nthe decision alone (RobotMind.perceive: the kernels and the agent's cycles, "
          "up to the reading's record; storing it follows):")
    print(f"{'':28} {'median':>9} {'p99':>9} {'p99.9':>9}")
    for name, took in (*decided.items(), ("a fixed loop, for reference", loop)):
        print(f"{name:28} {statistics.median(took) * 1e6:>6.0f} us "
              f"{pct(took, 0.99) * 1e6:>6.0f} us {pct(took, 0.999) * 1e6:>6.0f} us")
    print("(a fixed loop: plain Python doing the same work each pass, sized to the "
          "decision's median without the database and timed between the runs as often: "
          "its p99 is what this machine's noise alone gives a task of that size)")
    off = statistics.median(res["full cycle, database off"])
    on = statistics.median(res["full cycle, database on"])
    p99 = {name: pct(steps[name], 0.99) for name in steps}
    tail = p99["full cycle, database on"] / p99["full cycle, database off"]
    print(f"\nthe database costs {1e6 / on - 1e6 / off:.0f} us per reading; p99 and p99.9: "
          f"the time from one reading's record to the next's, the decision included")
    print(f"with the database: {on / off:.2f}x the rate without it (target at least "
          f"{RATE_TARGET}x: {'meets' if on / off >= RATE_TARGET else 'misses'}), its p99 "
          f"{tail:.2f}x (target at most {P99_TARGET}x: "
          f"{'meets' if tail <= P99_TARGET else 'misses'}); every run was stored whole")
    return 0


if __name__ == "__main__":
    sys.exit(main())
