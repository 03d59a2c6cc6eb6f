"""Real-time factor of the simulated hand push, storing its run and not, and where a
reading's time goes.

    .venv/bin/python bench/sim_run.py [--runs 8] [--period 0.01] [--seed 0]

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
from harness import machine, use_project_python, watching  # noqa: E402

use_project_python(__file__)

sys.path.insert(0, str(REPO))
from asaf_bdi.asaf.mind import RobotMind  # noqa: E402
from asaf_bdi.database import Database  # noqa: E402
from robots.nao.scenario import Context, Episode, run_episode  # noqa: E402
from robots.nao.sim import ArmSim  # noqa: E402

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
            "readings": len(out.angles), "wall": s["wall_time_s"], "spent": spent}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=8)
    ap.add_argument("--period", type=float, default=0.01)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    ctx = Context()
    ways = {"storing its run": Episode(seed=args.seed, period_s=args.period),
            "without the database": Episode(seed=args.seed, period_s=args.period),
            "simulator alone, no mind": Episode(seed=args.seed, period_s=args.period,
                                                mind=False)}
    results: dict = {name: [] for name in ways}
    with tempfile.TemporaryDirectory() as tmp:
        run_episode(ways["without the database"], ctx)  # warm: imports, the plan's load
        for i in range(args.runs):
            print(f"round {i + 1}/{args.runs} ...", file=sys.stderr, flush=True)
            for name, ep in ways.items():
                path = Path(tmp) / f"run{i}.sqlite" if name == "storing its run" else None
                results[name].append(one(ctx, ep, path))
    ctx.close()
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
