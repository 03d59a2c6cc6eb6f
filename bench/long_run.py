"""Memory of a long simulated run: `asaf-bdi run` at 10 ms, storing, for an hour of
simulated time (the hand push, then --settle of rest), in its own process; prints the
resident memory of the run (its process and the database's writer) against the readings
taken, the peak, and checks that the run did its job.

    .venv/bin/python bench/long_run.py [--hours 1] [--period 0.01] [--every 20000] [--naoqi]

With --naoqi the run is `asaf-bdi run --robot-url URL --duration S` against `asaf-bdi sim
serve` (the hand push, then the arm at rest) in its own process, in real time: an hour
takes an hour. The RSS is the run's and its writer's, not the server's.

A run keeps no record of its readings (the summary counts as it goes and the plots draw
bounded series, asaf_bdi/plugins/series.py), so its memory stays flat however long it
runs. The benchmark fails (exit 1) when the arm was not stiffened, the elbow entered its
faulty region, the run stored fewer readings than it took, or no report was written.
"""

from __future__ import annotations

import argparse
import json
import os
import sqlite3
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from harness import machine, use_project_python  # noqa: E402

use_project_python(__file__)


def tree_rss_kb(pid: int) -> int:
    """The resident memory of a process and its descendants (Linux /proc), in KB."""
    total, todo = 0, [pid]
    while todo:
        p = todo.pop()
        try:
            status = Path(f"/proc/{p}/status").read_text()
            total += int(next(line.split()[1] for line in status.splitlines()
                              if line.startswith("VmRSS:")))
            for task in Path(f"/proc/{p}/task").iterdir():
                todo += [int(c) for c in (task / "children").read_text().split()]
        except (OSError, StopIteration, ValueError):
            continue  # it ended meanwhile
    return total


def serve():
    """`asaf-bdi sim serve` (the hand push, seed 0) in its own process, its output read
    so that it never blocks on a full pipe."""
    import threading
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "robots"))
    from asaf_nao.naoqi_server import Served
    served = Served("--scenario", "hand-push", "--seed", "0")
    threading.Thread(target=lambda: [None for _ in served.proc.stdout], daemon=True).start()
    return served


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--hours", type=float, default=1.0, help="simulated time (default 1)")
    p.add_argument("--period", type=float, default=0.01)
    p.add_argument("--every", type=int, default=20_000, help="readings between samples")
    p.add_argument("--naoqi", action="store_true",
                   help="over NAOqi, against `asaf-bdi sim serve` in its own process, in "
                        "real time: --hours of wall time")
    args = p.parse_args(argv)
    if not Path("/proc/self/status").exists():
        raise SystemExit("bench/long_run.py reads /proc: it runs on Linux")
    served = None
    with tempfile.TemporaryDirectory(prefix="asaf-long-run-") as tmp:
        tmp = Path(tmp)
        db = tmp / "long.sqlite"
        if args.naoqi:
            served = serve()
            how = ["--robot-url", served.url, "--duration", str(args.hours * 3600)]
        else:
            how = ["--settle", str(args.hours * 3600)]
        cmd = [sys.executable, "-m", "asaf_bdi.cli", "run", "--period", str(args.period),
               *how, "--db", str(db), "--out", str(tmp / "out"), "--json"]
        shown = " ".join(how).replace(served.url, "URL") if served else " ".join(how)
        print(f"long run: `asaf-bdi run --period {args.period:g} {shown} --json`, storing"
              f"{' (sim serve at URL)' if served else ''}; {machine()}")
        print(f"  {'readings':>10} {'simulated':>10} {'wall':>8} {'RSS (run + writer)':>20}")
        start = time.perf_counter()
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True,
                                stderr=subprocess.DEVNULL)
        readings, curve, last, t = 0, [], None, 0.0
        for line in proc.stdout:
            last = line
            if line.startswith('{"seq"'):
                readings += 1
                if readings % args.every == 0:
                    rss = tree_rss_kb(proc.pid)
                    curve.append((readings, rss))
                    t = json.loads(line)["time"]
                    print(f"  {readings:>10,} {t:>9.0f}s {time.perf_counter() - start:>7.0f}s "
                          f"{rss / 1024:>17.1f} MB", flush=True)
        _, status, usage = os.wait4(proc.pid, 0)
        if served is not None:
            served.stop()
        code = os.waitstatus_to_exitcode(status)
        took = time.perf_counter() - start
        if code != 0 or last is None:
            raise SystemExit(f"the run exited {code}")
        s = json.loads(last)
        stored = sqlite3.connect(db).execute("SELECT count(*) FROM beliefs").fetchone()[0]
        report = Path(s["report"]) if "report" in s else None  # a NAOqi run writes none
        problems = [why for bad, why in (
            (s["stiffened_s"] is None, "the arm was never stiffened"),
            (s["entered_faulty_region"], "the elbow entered its faulty region"),
            (stored != s["readings"], f"{stored} readings stored of {s['readings']}"),
            (not args.naoqi and not (report / "report.md").is_file(), "no report was written"))
            if bad]
        peak = max([usage.ru_maxrss] + [rss for _, rss in curve]) / 1024
        first = curve[0][1] if curve else 0
        slope = ((curve[-1][1] - first) / (curve[-1][0] - curve[0][0]) * 1000
                 if len(curve) > 1 else 0.0)
        print(f"  {s['readings']:,} readings (over {t:.0f} s simulated) in "
              f"{took:.0f} s; peak {peak:.1f} MB (the run's own peak: "
              f"{usage.ru_maxrss / 1024:.1f} MB); from the first sample to the last "
              f"{(curve[-1][1] - first) / 1024 if curve else 0:+.1f} MB, "
              f"{slope:+.2f} KB per 1,000 readings")
        print(f"  the arm stiffened at {s['stiffened_s']}, entered: "
              f"{s['entered_faulty_region']}; {stored:,} readings stored"
              + (f"; report in {report.name}/" if report else ""))
        for why in problems:
            print(f"  FAILED: {why}")
        return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
