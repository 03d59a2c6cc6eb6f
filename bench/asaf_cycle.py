"""Per-reading cost of a full Robot Mind cycle, with the database on and off.

    .venv/bin/python bench/asaf_cycle.py [--readings 2000] [--runs 5] [--instructions]

A full cycle per reading: special check, pattern data acquisition, prediction, SPD,
the warning and pain events into the agent, the agent's cycles running spd.plan, and,
with the database on, the reading's rows and trace records written and committed. The
readings are a seeded 0.2 Hz elbow swing sampled at 0.52 s that stays below the faulty
region, so no Stop Now cuts the run short; a push every 40 readings makes it warn.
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
    steps = [b - a for a, b in zip(marks, marks[1:])]
    return (len(res.records) / (done - marks[0]),
            sum(1 for r in res.records if r["warning"] != "none"), steps, marks[0] - start,
            took, end - done)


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
                rate, warned, took, before, decisions, after = full(csv, path)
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
    print(f"\nthe database costs {1e6 / on - 1e6 / off:.0f} us per reading "
          f"({off / on:.1f}x the cycle without it); p99 and p99.9: the time from one "
          f"reading's record to the next's, the decision included")
    return 0


if __name__ == "__main__":
    sys.exit(main())
