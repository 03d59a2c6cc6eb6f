"""How the empathic decision depends on how fast the person moves the Mediator's arm.

    .venv/bin/python bench/empathy_speeds.py [--runs 20] [--seed 0]

`asaf-bdi bench empathy` uses the person of robot.yaml (the hand at 0.08-0.25 m/s). This
sweeps slower bands too, for SPD and for the shipped Pain Matrix Observer (Booster
predicted_advance), both directions, and prints one table row per band, model and
direction. The push lasts long enough at each band for the hand to travel as far as it
does at the default speeds. A band is the range the seeded person draws a speed from.
"""

from __future__ import annotations

import argparse
import copy
import sys
import time

from asaf_nao import load_config
from asaf_nao.empathy import EmpathyRun, World, run, summarise

from asaf_bdi.plugins.discovery import build_registry

BANDS = ((0.02, 0.05), (0.05, 0.08), (0.08, 0.25))
MODELS = ("spd", "pain_matrix")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=20, help="seeded runs per row")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    base = load_config()
    human = base["empathy"]["human"]
    mean = sum(human["speed_m_s"]) / 2
    registry = build_registry(["nao"])
    print("| hand speed | model | direction | decided before entry | would have entered | "
          "decided | lead median | lead min |")
    print("|---|---|---|---|---|---|---|---|")
    t0 = time.perf_counter()
    for lo, hi in BANDS:
        cfg = copy.deepcopy(base)
        stretch = max(1.0, mean / ((lo + hi) / 2))
        cfg["empathy"]["human"]["speed_m_s"] = [lo, hi]
        cfg["empathy"]["human"]["duration_s"] = [d * stretch for d in human["duration_s"]]
        world = World(cfg)
        try:
            for model in MODELS:
                for direction in ("up", "down"):
                    outs = [run(EmpathyRun(direction, model, args.seed + i), world=world,
                                registry=registry).summary for i in range(args.runs)]
                    r = summarise(outs, model, direction)
                    fmt = lambda v: "-" if v is None else f"{v:.2f} s"  # noqa: E731
                    label = model if model == "spd" else f"{model} ({r['booster']})"
                    print(f"| {lo:g}-{hi:g} m/s | {label} | {direction} | "
                          f"{r['stop_before_entry']}/{r['runs']} | {r['would_enter']} | "
                          f"{r['decided']} | {fmt(r['lead_s_median'])} | {fmt(r['lead_s_min'])} |",
                          flush=True)
        finally:
            world.close()
    print(f"\n{time.perf_counter() - t0:.0f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
