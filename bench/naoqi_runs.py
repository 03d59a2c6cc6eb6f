"""End-to-end runs over NAOqi on loopback: seeded hand-pushes (the protective mind, and
no mind) and seeded empathy runs (SPD, up and down), each against a fresh virtual NAO of
`asaf-bdi sim serve` in its own process, in real time; then link faults.

    .venv/bin/python bench/naoqi_runs.py --seeds 10 --link-seeds 8

Prints, per row: runs, entries into the faulty region, decisions, and the medians of the
lead (for empathy: the unminded twin's entry time minus the Observer's Stop Now) and of
the late or skipped samples.

Link faults: hand-pushes with the protective mind while the virtual NAO freezes, drops
its connections or reboots (``sim serve --link-fault``), and while its whole process is
stopped (``kill -STOP``, then ``kill -CONT``: its physics stops too, and catches up when
it resumes), at the moments of robots/nao/bench.py's LINK_MOMENTS of each seed's
approach, for durations drawn from the seed. Per row: the runs whose link was back at
least PROTECT_LEAD_S before the push without the mind enters, and their entries (the
target is 0); the others, their entries and what the mind said.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import signal
import statistics
import subprocess
import sys
import tempfile
import time

from asaf_nao.bench import LINK_DURATIONS_S, LINK_MOMENTS, PROTECT_LEAD_S, episode_summary
from asaf_nao.naoqi_server import Served

LINK_KINDS = ("freeze", "drop", "reboot", "sigstop")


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


def unminded_entry(seed: int) -> tuple:
    """(push start, entry) of the virtual NAO's push of ``seed`` without the mind: the
    same world in this process (the virtual NAO's sensor has no noise)."""
    s = episode_summary(dict(scenario="hand-push", seed=seed, mind=False, noise_std=0.0))
    return s["push_start_s"], s["faulty_region_entry_s"]


def link_fault_run(kind: str, seed: int, i: int) -> dict:
    """One hand-push over NAOqi with the link fault ``kind`` at moment ``i`` of the seed's
    approach; the client's summary, with ``fault`` (its times on the scenario's clock)
    and ``entry_s`` (the push without the mind)."""
    onset, entry = unminded_entry(seed)
    at = round(onset + LINK_MOMENTS[i % len(LINK_MOMENTS)] * (entry - onset), 3)
    dur = round(random.Random(f"naoqi-link-{kind}-{seed}").uniform(*LINK_DURATIONS_S), 3)
    served = ["--link-fault", kind, "--link-fault-at", str(at), "--link-fault-for", str(dur)] \
        if kind != "sigstop" else []
    with Served("--seed", str(seed), *served) as nao, tempfile.TemporaryFile("w+") as lines:
        # the lines go to a file: a pipe nobody reads while the robot is stopped would fill
        # and block the run
        client = subprocess.Popen([sys.executable, "-m", "asaf_bdi.cli", "run", "--no-db",
                                   "--json", "--robot-url", nao.url, "--seed", str(seed)],
                                  stdout=lines, stderr=subprocess.DEVNULL, text=True)
        if kind == "sigstop":
            _stop_at(nao, at, dur)
        client.wait(timeout=120)
        lines.seek(0)
        s = json.loads(lines.read().strip().splitlines()[-1])
    s["fault"] = {"kind": kind, "at_s": at, "duration_s": dur}
    s["entry_s"] = entry
    return s


def _stop_at(nao, at: float, dur: float) -> None:
    """Stop the virtual NAO's process once its scenario reaches ``at``, for ``dur`` s."""
    import qi
    session = qi.Session()
    session.connect(nao.url)
    scenario = session.service("ASAFScenario")
    while not scenario.status()["started"] or scenario.status()["time_s"] < at:
        time.sleep(0.002)
    session.close()
    os.kill(nao.proc.pid, signal.SIGSTOP)
    time.sleep(dur)
    os.kill(nao.proc.pid, signal.SIGCONT)


def link_back_s(s: dict):
    """When the client's link was back, on the scenario's clock; the fault's end when the
    link was never lost (a freeze answered late)."""
    backs = [t for t, what, _ in s["link_events"] if what == "back"]
    if not s["link_events"]:
        return s["fault"]["at_s"] + s["fault"]["duration_s"]
    return backs[-1] + s["robot_time_at_start_s"] if backs else None


def link_rows(seeds: int) -> list:
    rows = []
    for kind in LINK_KINDS:
        outs = [link_fault_run(kind, seed, seed) for seed in range(seeds)]
        ok, no = [], []
        for s in outs:
            back = link_back_s(s)
            (ok if back is not None and back <= s["entry_s"] - PROTECT_LEAD_S else no).append(s)
        said: dict = {}
        for s in no:
            said["stop now"] = said.get("stop now", 0) + (s["stop_s"] is not None)
        rows.append({"kind": kind, "runs": len(outs),
                     "durations_s": [min(s["fault"]["duration_s"] for s in outs),
                                     max(s["fault"]["duration_s"] for s in outs)],
                     "in_time": len(ok),
                     "in_time_entered": sum(1 for s in ok if s["entered_faulty_region"]),
                     "worst_margin_rad": min((s["faulty_region_low_rad"] - s["peak_elbow_rad"]
                                              for s in ok), default=None),
                     "too_late": len(no),
                     "too_late_entered": sum(1 for s in no if s["entered_faulty_region"]),
                     "too_late_stopped": sum(1 for s in no if s["stop_s"] is not None),
                     "outages": [[round(t, 3), w] for s in outs for t, w, _ in s["link_events"]]})
    return rows


def _median(values):
    return statistics.median(values) if values else None


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--link-seeds", type=int, default=8,
                    help="hand-pushes per link fault (0: none)")
    ap.add_argument("--only-links", action="store_true", help="only the link faults")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    if args.link_seeds:
        links = link_rows(args.link_seeds)
        print(f"link faults over NAOqi on loopback, {args.link_seeds} pushes per row, "
              f"{time.perf_counter() - t0:.0f} s in all")
        print(f"| link fault | runs | lasting | link back {PROTECT_LEAD_S:g} s before the "
              "unminded entry | entered | worst margin | link back later | entered | "
              "decided Stop Now |")
        print("|---|---:|---|---:|---:|---:|---:|---:|---:|")
        for r in links:
            d = r["durations_s"]
            m = "-" if r["worst_margin_rad"] is None else f"{r['worst_margin_rad']:+.3f} rad"
            print(f"| {r['kind']} | {r['runs']} | {d[0]:.2f}-{d[1]:.2f} s | {r['in_time']} | "
                  f"**{r['in_time_entered']}** | {m} | {r['too_late']} | "
                  f"{r['too_late_entered']} | {r['too_late_stopped']} |")
        if args.only_links:
            return 0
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
