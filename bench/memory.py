"""Memory over a long replay: `asaf-bdi replay` of a CSV with --rows readings (1,000,000
by default), without the database and with it, then `asaf-bdi report` of the stored run,
each in its own process; prints each one's peak resident memory and time.

    .venv/bin/python bench/memory.py [--rows N] [--no-db-only]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def write_csv(path: Path, rows: int) -> Path:
    with path.open("w") as fh:
        fh.write("seq,time_s,value_rad\n")
        for i in range(1, rows + 1):  # 10 ms readings, a slow swing that never hurts
            fh.write(f"{i},{(i - 1) * 0.01:.2f},{0.5 + 0.001 * ((i // 100) % 50):.5f}\n")
    return path


def measure(argv: list, env: dict) -> tuple[float, float]:
    """(seconds, peak RSS in MB) of one asaf-bdi command in a fresh process."""
    start = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-m", "asaf_bdi.cli", *argv], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _, status, usage = os.wait4(proc.pid, 0)  # this child's own resource use
    proc.returncode = os.waitstatus_to_exitcode(status)
    took = time.perf_counter() - start
    if proc.returncode != 0:
        raise SystemExit(f"asaf-bdi {' '.join(argv)} exited {proc.returncode}")
    return took, usage.ru_maxrss / 1024  # KB on Linux


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--rows", type=int, default=1_000_000)
    p.add_argument("--no-db-only", action="store_true")
    args = p.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="asaf-memory-") as tmp:
        tmp = Path(tmp)
        data = write_csv(tmp / "long.csv", args.rows)
        env = dict(os.environ, ASAF_BDI_DB=str(tmp / "asaf.sqlite"))
        rows = [("replay, no database",
                 ["replay", str(data), "--no-db", "--no-halt", "--json"])]
        if not args.no_db_only:
            rows += [("replay, stored", ["replay", str(data), "--no-halt", "--json"]),
                     ("report of that run", ["report", "last", "--out", str(tmp / "r")])]
        print(f"memory benchmark: {args.rows:,} readings; peak resident memory of each "
              f"command, in its own process")
        for name, cmd in rows:
            took, peak = measure(cmd, env)
            print(f"  {name:22} {took:8.1f} s   peak {peak:8.0f} MB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
