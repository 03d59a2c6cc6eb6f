"""End-to-end runs over NAOqi on loopback: seeded hand-pushes (the protective mind, and
no mind) and seeded empathy runs (SPD, up and down), each against a fresh virtual NAO of
`asaf-bdi sim serve` in its own process, in real time.

    .venv/bin/python bench/naoqi_runs.py --seeds 10

Prints, per row: runs, entries into the faulty region, decisions, and the medians of the
lead (for empathy: the unminded twin's entry time minus the Observer's Stop Now) and of
the late or skipped samples.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time

from asaf_nao.naoqi_server import Served


def _client(*args) -> dict:
    done = subprocess.run([sys.executable, "-m", "asaf_bdi.cli", "run", "--no-db", "--json",
                           *args], capture_output=True, text=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def hand_push(seed: int, mind: bool) -> dict:
    with Served("--seed", str(seed)) as nao:
        return _client("--robot-url", nao.url, "--seed", str(seed),
                       *([] if mind else ["--no-mind"]))


def empathy(seed: int, direction: str) -> dict:
    with Served("--robots", "2", "--seed", str(seed), "--direction", direction) as scene:
        return _client("--scenario", "empathy", "--direction", direction, "--seed", str(seed),
                       "--robot-url", scene.mediator_url, "--observer-url", scene.observer_url)


def _median(values):
    return statistics.median(values) if values else None


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10)
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    rows = []
    for mind in (True, False):
        outs = [hand_push(seed, mind) for seed in range(args.seeds)]
        rows.append({"run": f"hand-push, {'protective mind' if mind else 'no mind'}",
                     "runs": len(outs),
                     "entered": sum(1 for s in outs if s.get("entered_faulty_region")),
                     "decided": sum(1 for s in outs if s.get("stop_s") is not None),
                     "lead_median_s": None,
                     "late_or_skipped_median": _median([s["late_samples"] + s["skipped_samples"]
                                                        for s in outs])})
    for direction in ("up", "down"):
        outs = [empathy(seed, direction) for seed in range(args.seeds)]
        entered = [s for s in outs if s["mediator_faulty_entry_s"] is not None]
        leads = [s["unattended_entry_s"] - s["observer_stop_s"] for s in outs
                 if s["observer_stop_s"] is not None and s["unattended_entry_s"] is not None]
        rows.append({"run": f"empathy SPD, arm moved {direction}", "runs": len(outs),
                     "entered": len(entered),
                     "decided": sum(1 for s in outs if s["observer_stop_s"] is not None),
                     "lead_median_s": _median(leads), "late_or_skipped_median": None})
    print(f"over NAOqi on loopback, {args.seeds} seeds per row, "
          f"{time.perf_counter() - t0:.0f} s in all")
    print("| run | runs | entered the faulty region | decided Stop Now | lead median | "
          "late or skipped samples (median) |")
    print("|---|---:|---:|---:|---:|---:|")
    for r in rows:
        lead = "-" if r["lead_median_s"] is None else f"{r['lead_median_s']:.2f} s"
        late = "-" if r["late_or_skipped_median"] is None else f"{r['late_or_skipped_median']:g}"
        print(f"| {r['run']} | {r['runs']} | {r['entered']} | {r['decided']} | {lead} | {late} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
