"""How long a command takes to start: `asaf-bdi check plans/spd.plan` and `asaf-bdi --help`,
each run `--repeat` times by a fresh process.

    .venv/bin/python bench/startup.py [--repeat 20]            (make bench-startup)

Before the timed runs each command runs once untimed, as any second call on a user's
machine: that run writes the bytecode caches and the parser's tables to the user cache.
The child processes run with PYTHONDONTWRITEBYTECODE unset, so that a machine which sets it
does not time Python compiling every module again. Each timed run must do its job: check
must report the plan clean and --help must list every command; otherwise the benchmark
fails. The report prints the median, the fastest and the 90th percentile against the
targets (check at most 250 ms, --help at most 100 ms), and exits 1 when a median misses
its target.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from harness import REPO, machine, use_project_python  # noqa: E402

use_project_python(__file__)

sys.path.insert(0, str(REPO))
from asaf_bdi.cli import COMMANDS  # noqa: E402

TARGETS = {"check": 0.250, "help": 0.100}


def _check_ok(out: str) -> bool:
    return out.strip().endswith("ok: 1 file(s) checked, no problems")


def _help_ok(out: str) -> bool:
    return all(f"    {name} " in out or f"    {name}\n" in out for name in COMMANDS)


CASES = {
    "check": (["check", str(REPO / "plans" / "spd.plan")], _check_ok),
    "help": (["--help"], _help_ok),
}


def run_once(exe: str, argv: list, env: dict) -> tuple[float, str, int]:
    t0 = time.perf_counter()
    done = subprocess.run([exe, *argv], capture_output=True, text=True, env=env)
    return time.perf_counter() - t0, done.stdout, done.returncode


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=20, help="timed runs of each (20)")
    args = ap.parse_args()
    exe = str(Path(sys.executable).with_name("asaf-bdi"))
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    print(f"# asaf-bdi start-up, {args.repeat} runs of each; {machine()}")
    failed = False
    for name, (argv, ok) in CASES.items():
        _, out, rc = run_once(exe, argv, env)  # writes the caches
        times = []
        for _ in range(args.repeat):
            took, out, rc = run_once(exe, argv, env)
            if rc != 0 or not ok(out):
                print(f"{name}: the run did not do its job (exit {rc}):\n{out[-2000:]}")
                return 2
            times.append(took)
        times.sort()
        median = statistics.median(times)
        p90 = times[min(len(times) - 1, int(0.9 * len(times)))]
        target = TARGETS[name]
        verdict = "meets" if median <= target else "MISSES"
        failed |= median > target
        shown = " ".join(["asaf-bdi", *argv]).replace(str(REPO) + "/", "")
        print(f"{shown:<32} median {median * 1000:6.1f} ms  fastest {times[0] * 1000:6.1f}"
              f"  p90 {p90 * 1000:6.1f}  target {target * 1000:.0f} ms: {verdict}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
