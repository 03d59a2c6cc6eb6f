"""The floor of the peer benchmark: the peer program's work written out by hand as the
smallest BDI loop that still does each step an interpreter must do.

    .venv/bin/python bench/floor.py [--n 20000]     (bench/peer.py prints it beside the others)

Per percept `joint(V)`, as asaf-bdi and python-agentspeak run bench/peer.plan:
- belief revision: the percept replaces the belief `joint(_)` in a belief base (a dict of
  belief keys to sets of argument tuples), which raises the event `+joint(V)`;
- the event goes into an event queue and is matched against the program's event-goal
  pairs (a dict from trigger to its pairs), adopting the goal `track(V)`;
- plan selection: `track`'s plan, whose context `prev(Prev)` is a query of the belief base
  that binds `Prev`;
- the intention's body: `P = V + (V - Prev)`, `-+prev(V)` (a belief update), then the
  OR block: `[P > 1.5621] !protect` (a sub-goal, whose plan calls two actions),
  `[P > 1.3857] bench.alert("future")`, `succeed`;
- actions through a table of named functions, which count and log them.

There is no interpretation in it: no compiled program, no trace, no generic intention
stack. It is what the peer program costs when nothing is general, so how far asaf-bdi
is from it is how much its generality costs. Each run must take the same actions at the
same percepts as the plain loop's counts say (bench/peer.py checks them against
asaf-bdi's, percept by percept).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from peer_input import ALERT_LIMIT, N, PROTECT_LIMIT, plain_loop, readings  # noqa: E402


def floor_run(values, lat: list, log: list) -> tuple:
    """(action counts, seconds): every percept through the loop above; ``lat`` gets each
    percept's latency, ``log`` each action as [percept index, name]."""
    counts = {"set_stiffness": 0, "say": 0, "alert": 0}

    def act(name):
        def run(arg):
            counts[name] += 1
            log.append([len(lat), name])
        return run
    actions = {"set_stiffness": act("set_stiffness"), "say": act("say"),
               "alert": act("alert")}
    beliefs: dict = {("joint", 1): set(), ("prev", 1): {(0.0,)}}
    events: list = []

    def protect():
        actions["set_stiffness"](1.0)
        actions["say"]("stop")

    def track(v):
        for (prev,) in beliefs[("prev", 1)]:  # the context: prev(Prev)
            break
        else:
            return False  # no applicable plan
        p = v + (v - prev)
        held = beliefs[("prev", 1)]  # -+prev(V)
        held.clear()
        held.add((v,))
        if p > PROTECT_LIMIT:  # the OR block, in order
            protect()
        elif p > ALERT_LIMIT:
            actions["alert"]("future")
        return True

    pairs = {("+", "joint", 1): [track]}  # on +joint(V) => track(V)
    clock = time.perf_counter
    start = clock()
    for v in values:
        t0 = clock()
        group = beliefs[("joint", 1)]  # belief revision: the percept replaces joint(_)
        group.clear()
        group.add((v,))
        events.append(("+", "joint", 1, (v,)))
        while events:  # the events into their pairs' goals, each goal's plan run
            kind, name, arity, args = events.pop()
            for plan in pairs.get((kind, name, arity), ()):
                plan(*args)
        lat.append(clock() - t0)
    total = clock() - start
    counts["protect"] = counts["say"]
    return counts, total


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=N)
    args = ap.parse_args()
    values = readings(args.n)
    lat, log = [], []
    counts, total = floor_run(values, lat, log)
    want = plain_loop(values)
    if {k: counts[k] for k in ("protect", "alert")} != {k: want[k] for k in ("protect", "alert")}:
        print(f"the floor counted {counts}, the plain loop {want}", file=sys.stderr)
        return 1
    print(f"floor: {args.n / total:,.0f} percepts/s ({args.n} percepts); protect "
          f"{counts['protect']}, alert {counts['alert']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
