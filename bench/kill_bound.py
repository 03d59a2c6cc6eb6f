"""What a hard kill or a SIGTERM loses at a robot's 10 ms sensing: `asaf-bdi run
--robot-url` on a virtual NAO at rest, storing, stopped after a seeded number of printed
readings by kill -9 of the run alone, kill -9 of its process group (the run and its
database writer) and SIGTERM of its group (what `timeout` and systemd send).

    .venv/bin/python bench/kill_bound.py --trials 30

Prints, per way of stopping: trials, the most readings printed and not stored, the
median, and the exit statuses seen. The bound is 5 readings (50 ms).
"""

from __future__ import annotations

import argparse
import random
import statistics
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from test_kill import REALTIME_BOUND, kill_during_a_naoqi_run  # noqa: E402

WAYS = {"run": "kill -9 of the run", "group": "kill -9 of the process group",
        "term": "SIGTERM of the process group"}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=30)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    rng = random.Random(args.seed)
    t0 = time.perf_counter()
    print("| stopped by | trials | readings lost, most | median | exit statuses |")
    print("|---|---:|---:|---:|---|")
    worst = 0
    for how, what in WAYS.items():
        lost, codes = [], Counter()
        with tempfile.TemporaryDirectory() as tmp:
            for i in range(args.trials):
                printed, stored, code = kill_during_a_naoqi_run(Path(tmp), how,
                                                                rng.randint(20, 250))
                lost.append(max(0, printed - stored))
                codes[code] += 1
        worst = max(worst, max(lost))
        print(f"| {what} | {args.trials} | {max(lost)} | {statistics.median(lost):g} | "
              + ", ".join(f"{c} x{n}" for c, n in sorted(codes.items())) + " |", flush=True)
    print(f"\nbound {REALTIME_BOUND} readings; worst {worst}; "
          f"{time.perf_counter() - t0:.0f} s in all")
    return 0 if worst <= REALTIME_BOUND else 1


if __name__ == "__main__":
    sys.exit(main())
