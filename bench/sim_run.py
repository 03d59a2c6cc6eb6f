"""Real-time factor of the simulated hand push, storing its run and not, and where a
reading's time goes.

    .venv/bin/python bench/sim_run.py [--runs 8] [--period 0.01] [--seed 0] [--instructions]

Each round runs the same episode (`asaf-bdi run --period 0.01 --seed 0`'s hand push on
the embedded defaults: the protective profile, SPD) three ways, one after another, in
one process: storing its run in a fresh SQLite database (opened with its writer before
the episode, as the commands open it), without the database, and the simulator alone
with no mind. Reported for each: the real-time factor the run reports (simulated time
over the loop's wall time), its median and range over the rounds; with the database,
also counted until every reading is committed (the loop plus the wait for the writer's
last commit); and the loop's time a reading split into the physics steps
(ArmSim.step), the mind's decision (RobotMind.perceive), storing (Database.record) and
the rest of the loop (the person's push, the encoder, the records). Rounds alternate the
three ways so that the machine's drift falls on all of them.

With --instructions, the same three ways are counted by valgrind's callgrind instead of
timed (the machine's speed does not move the counts): a reading's instructions, split
into the engine's physics steps, the engine's state queries (the joint angle, the hand's
frame), the decision, storing and the rest, and the writer process's.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from contextlib import ExitStack, contextmanager
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(Path(__file__).resolve().parent))
from harness import (callgrind_split, counted_per, have_callgrind, machine,  # noqa: E402
                     use_project_python, watching)

use_project_python(__file__)

sys.path.insert(0, str(REPO))
from asaf_bdi.asaf.mind import RobotMind  # noqa: E402
from asaf_bdi.database import Database  # noqa: E402
from asaf_nao.scenario import Context, Episode, run_episode  # noqa: E402
from asaf_nao.sim import ArmSim  # noqa: E402

PARTS = (("physics steps", ArmSim, "step"), ("decision", RobotMind, "perceive"),
         ("storing", Database, "record"))


@contextmanager
def timed(spent: dict):
    """Add the time spent in each of PARTS' methods to ``spent``, by part."""
    with ExitStack() as stack:
        for name, cls, attr in PARTS:
            stack.enter_context(watching(cls, attr, lambda a, b, name=name: spent.__setitem__(
                name, spent[name] + b - a)))
        yield spent


def one(ctx, ep: Episode, db_path) -> dict:
    """One episode: its real-time factors, readings and the time of each part."""
    db = Database(db_path, writer=True) if db_path else None
    spent = {name: 0.0 for name, _, _ in PARTS}
    with timed(spent):
        out = run_episode(ep, ctx, db=db)
    s = out.summary
    committed = None
    if db is not None:
        start = time.perf_counter()
        db.flush()  # every reading committed
        committed = s["sim_time_s"] / (s["wall_time_s"] + time.perf_counter() - start)
        db.close()
    return {"rtf": s["real_time_factor"], "committed": committed,
            "readings": len(out.angles), "wall": s["wall_time_s"], "spent": spent,
            "summary": s}


class BrokenRun(Exception):
    """A timed run that did not do its job: its figure would measure something else."""


def did_its_job(name: str, s: dict) -> str:
    """What the run did, in words; BrokenRun when a run with the mind did not protect
    the arm (the stiffening succeeded, the elbow stayed out of its faulty region) or the
    control did not show that there was something to protect."""
    if not s["mind"]:
        if not s["entered_faulty_region"]:
            raise BrokenRun(f"{name}: without the mind the elbow stayed out of its faulty "
                            f"region, so the push tests no protection")
        return f"{name}: the elbow entered its faulty region at {s['faulty_region_entry_s']:.3f} s"
    if s["stiffened_s"] is None:
        raise BrokenRun(f"{name}: the arm was never stiffened ({s['stiffen_error']})")
    if s["entered_faulty_region"]:
        raise BrokenRun(f"{name}: the elbow entered its faulty region at "
                        f"{s['faulty_region_entry_s']:.3f} s")
    return (f"{name}: Stop Now at {s['stop_s']:.3f} s, the arm stiffened at "
            f"{s['stiffened_s']:.3f} s, the elbow stayed out (peak {s['peak_elbow_rad']:.4f} "
            f"rad, region from {s['faulty_region_low_rad']:g} rad)")


def ways_of(seed: int, period: float) -> dict:
    return {"storing its run": Episode(seed=seed, period_s=period),
            "without the database": Episode(seed=seed, period_s=period),
            "simulator alone, no mind": Episode(seed=seed, period_s=period, mind=False)}


def bare(way: str, episodes: int, seed: int, period: float) -> None:
    """``episodes`` of one way in this process, nothing timed (for --instructions);
    storing, into one database opened with its writer before the first, so that what a
    reading costs is not lost among a database's opening and a writer's start."""
    ep = ways_of(seed, period)[way]
    ctx = Context()
    with tempfile.TemporaryDirectory() as tmp:
        db = Database(Path(tmp) / "runs.sqlite", writer=True) \
            if way == "storing its run" else None
        for _ in range(episodes):
            run_episode(ep, ctx, db=db)
        if db is not None:
            db.close()
    ctx.close()


# the C functions each part of a reading is counted in (bench/harness.py, callgrind_split)
SPLIT = {"engine steps": r"^pybullet_(stepSimulation|applyExternalForce)$",
         "engine queries": r"^pybullet_get",
         "decision": r"^__pyx_pw_.*Mind\w*_\d+perceive$",  # MindCore.perceive
         "storing": r"^__pyx_pw_.*Database_\d+record$"}


def instructions(seed: int, period: float) -> int:
    """Print a reading's instructions in each way: 3 episodes less 1 in one process
    (the set-up, the first episode's warm-up included, cancels out; storing, an
    episode's own start and end of its run are left in), split by SPLIT."""
    if not have_callgrind():
        return 2
    # each way's readings an episode (storing changes none of the run's decisions)
    runs = {way: run_episode(ep) for way, ep in ways_of(seed, period).items()}
    try:
        for way, out in runs.items():
            did_its_job(way, out.summary)
    except BrokenRun as err:
        print(f"sim_run: not counted: {err}", file=sys.stderr)
        return 1
    readings = {way: len(out.angles) for way, out in runs.items()}
    ways = {way: lambda n, way=way: [sys.executable, __file__, "--bare", way, str(n),
                                     "--seed", str(seed), "--period", str(period)]
            for way in readings}
    # a writer process only when storing; the other ways start none
    got = counted_per(ways, 3, 1, children=True,
                      count=lambda argv, children: callgrind_split(argv, SPLIT, children))
    counts = sorted(set(readings.values()))
    print(f"\nsimulated hand push in instructions a reading, seed {seed}, sampled every "
          f"{period:g} s ({' or '.join(map(str, counts))} readings an episode): 3 episodes "
          f"less 1 in one process, callgrind, PYTHONHASHSEED=0, OPENBLAS_NUM_THREADS=1")
    print(f"machine: {machine()}\n")
    cols = ("all", *SPLIT, "the rest", "the writer")
    print(f"{'':26}" + "".join(f"{c:>15}" for c in cols))
    for way in ways:
        per = {k: v / readings[way] for k, v in got[way].items()}
        rest = per["all"] - sum(per[k] for k in SPLIT)
        cells = [per["all"], *(per[k] for k in SPLIT), rest]
        writer = f"{per['children']:>15,.0f}" if way == "storing its run" else f"{'-':>15}"
        print(f"{way:26}" + "".join(f"{c:>15,.0f}" for c in cells) + writer)
    print("\n(the engine: PyBullet's calls, the steps with the push's force and the state "
          "read back; the decision: RobotMind.perceive, the agent's cycles included; "
          "storing: the run's share, Database.record; the rest: the scenario's loop, the "
          "person's push, the encoder and the records; the writer: the process that makes "
          "the rows and commits them. The decision and storing show only where those "
          "modules are compiled)")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=8)
    ap.add_argument("--period", type=float, default=0.01)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--instructions", action="store_true",
                    help="count a reading's instructions with valgrind's callgrind instead "
                         "of timing it (a few minutes)")
    ap.add_argument("--bare", nargs=2, metavar=("WAY", "EPISODES"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.bare:
        bare(args.bare[0], int(args.bare[1]), args.seed, args.period)
        return 0
    if args.instructions:
        return instructions(args.seed, args.period)
    ctx = Context()
    ways = ways_of(args.seed, args.period)
    results: dict = {name: [] for name in ways}
    with tempfile.TemporaryDirectory() as tmp:
        run_episode(ways["without the database"], ctx)  # warm: imports, the plan's load
        for i in range(args.runs):
            print(f"round {i + 1}/{args.runs} ...", file=sys.stderr, flush=True)
            for name, ep in ways.items():
                path = Path(tmp) / f"run{i}.sqlite" if name == "storing its run" else None
                results[name].append(one(ctx, ep, path))
    ctx.close()
    try:
        checked = {name: {did_its_job(name, r["summary"]) for r in runs}
                   for name, runs in results.items()}
    except BrokenRun as err:
        print(f"sim_run: not measured: {err}", file=sys.stderr)
        return 1
    readings = results["without the database"][0]["readings"]
    print(f"\nsimulated hand push, seed {args.seed}, sampled every {args.period:g} s "
          f"({readings} readings), {args.runs} alternated rounds, one process")
    print(f"machine: {machine()}\n")
    print(f"{'':28} {'real-time factor':>17} {'range':>13} {'until committed':>16}")
    for name, runs in results.items():
        rtf = [r["rtf"] for r in runs]
        done = [r["committed"] for r in runs if r["committed"] is not None]
        tail = f"{statistics.median(done):>15.0f}x" if done else f"{'-':>16}"
        print(f"{name:28} {statistics.median(rtf):>16.0f}x "
              f"{min(rtf):>6.0f}-{max(rtf):.0f}x {tail}")
    print("\nwhat the timed runs did (every round the same):")
    for name, said in checked.items():
        if len(said) != 1:
            print(f"sim_run: not measured: the rounds of {name!r} differ: {sorted(said)}",
                  file=sys.stderr)
            return 1
        print(f"  {next(iter(said))}")
    print("\nthe loop's time a reading (medians over the rounds):")
    head = "".join(f"{name:>15}" for name, _, _ in PARTS)
    print(f"{'':28} {'all':>9}{head} {'the rest':>10}")
    for name, runs in results.items():
        n = runs[0]["readings"]
        per = {part: statistics.median(r["spent"][part] for r in runs) / n * 1e6
               for part, _, _ in PARTS}
        total = statistics.median(r["wall"] for r in runs) / n * 1e6
        cells = "".join(f"{per[part]:>12.1f} us" for part, _, _ in PARTS)
        print(f"{name:28} {total:>6.1f} us{cells} {total - sum(per.values()):>7.1f} us")
    print("\n(the decision includes the agent's cycles; storing is the run's share of it, "
          "the writer process commits on its own)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
