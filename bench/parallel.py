"""What spreading episodes buys on this machine: ``bench safety`` on one process, on N
local processes and on a local Ray, and each runner's overhead per task.

    python bench/parallel.py [--episodes 10] [--workers 2] [--tasks 2000]

The safety run is ``asaf-bdi bench safety --model spd --profile protective --margins
0.0,0.05`` with ``--episodes N``, timed from start to end, the runner's start-up
included (Ray's is reported apart); each runner's outcomes must be the one process's, or
the benchmark stops. The overhead per task is the time to map a function
that does nothing over ``--tasks`` items, divided by the number of tasks.
"""

from __future__ import annotations

import argparse
import io
import json
import os
import sys
import time


from asaf_bdi.parallel import Processes, RayRunner, Serial  # noqa: E402
from asaf_bdi.safety import safety as safety_benchmark  # noqa: E402


def nothing(x):
    return x


_FIRST: list = []  # the first runner's report, which every other must give too


def safety(runner, episodes: int) -> float:
    """The run's time; SystemExit when its report differs from the first runner's (a
    runner that lost or changed episodes would be timed doing less)."""
    out = io.StringIO()
    start = time.perf_counter()
    safety_benchmark(episodes=episodes, model="spd", profile="protective", margins=[0.0, 0.05],
                 as_json=True, stream=out, runner=runner)
    took = time.perf_counter() - start
    rows = [{k: v for k, v in json.loads(line).items() if k != "real_time_factor"}
            for line in out.getvalue().splitlines()]  # the outcomes, not their speed
    if not _FIRST:
        _FIRST.append(rows)
    elif rows != _FIRST[0]:
        raise SystemExit(f"{type(runner).__name__}: its safety report differs from the "
                         f"one process's: the episodes did not run alike")
    return took


def overhead(runner, n: int) -> float:
    runner.map(nothing, range(runner.workers * 4))  # warm: the workers are up
    start = time.perf_counter()
    runner.map(nothing, range(n))
    return (time.perf_counter() - start) / n


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--episodes", type=int, default=10)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--tasks", type=int, default=2000)
    args = ap.parse_args()
    print(f"machine: {os.cpu_count()} cores; bench safety (SPD, protective, 2 margins), "
          f"--episodes {args.episodes} of each kind, row and margin")
    serial = safety(Serial(), args.episodes)
    print(f"  1 process:            {serial:7.1f} s")
    with Processes(args.workers) as pool:
        local = safety(pool, args.episodes)
        per_task_local = overhead(pool, args.tasks)
    print(f"  {args.workers} local processes:   {local:7.1f} s   speed-up {serial / local:.2f}x")
    try:
        start = time.perf_counter()
        ray = RayRunner(None, args.workers)
        ray_start = time.perf_counter() - start
    except Exception as err:  # noqa: BLE001 - no Ray here: say so, measure the rest
        print(f"  Ray: not measured ({err})")
        ray = None
    if ray is not None:
        with ray:
            on_ray = safety(ray, args.episodes)
            per_task_ray = overhead(ray, args.tasks)
        print(f"  local Ray, {ray.workers} CPUs:  {on_ray:7.1f} s   speed-up {serial / on_ray:.2f}x "
              f"(Ray's start-up, {ray_start:.1f} s, not included)")
    print(f"overhead per task ({args.tasks} tasks that do nothing): "
          f"{args.workers} local processes {per_task_local * 1e6:.0f} us"
          + (f", Ray {per_task_ray * 1e6:.0f} us" if ray is not None else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
