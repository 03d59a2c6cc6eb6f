"""python-agentspeak 0.2.2 running the peer program. Run by bench/peer.py inside the
benchmark's own environment (bench/.venv-peer): agentspeak is GPL and not a dependency.

Prints one JSON object: counts, the actions in order (percept, name) and per-run timings.
"""

from __future__ import annotations

import io
import json
import os
import sys
import time

import agentspeak
import agentspeak.runtime
import agentspeak.stdlib
from agentspeak import Literal, Trigger, GoalType
from agentspeak.runtime import Intention

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from peer_input import readings  # noqa: E402

SOURCE = """
prev(0.0).

+joint(V) : prev(Prev) <-
    P = V + (V - Prev);
    -+prev(V);
    if (P > 1.5621) {
        !protect;
    } else {
        if (P > 1.3857) {
            .alert("future");
        }
    }.

+!protect <-
    .set_stiffness(1.0);
    .say("stop").
"""


def build(counts, lat, log):
    """The agent; each action is counted and goes into ``log`` as [the percept's index
    (the latencies taken so far), its name], as bench/peer.py logs asaf-bdi's."""
    actions = agentspeak.Actions(agentspeak.stdlib.actions)

    @actions.add(".set_stiffness", 1)
    def _stiff(agent, term, intention):
        counts["set_stiffness"] += 1
        log.append([len(lat), "set_stiffness"])
        yield

    @actions.add(".say", 1)
    def _say(agent, term, intention):
        counts["say"] += 1
        log.append([len(lat), "say"])
        yield

    @actions.add(".alert", 1)
    def _alert(agent, term, intention):
        counts["alert"] += 1
        log.append([len(lat), "alert"])
        yield

    env = agentspeak.runtime.Environment()
    source = io.StringIO(SOURCE)
    source.name = "peer.asl"
    return env.build_agent(source, actions)


def one_run(values):
    counts = {"set_stiffness": 0, "say": 0, "alert": 0}
    lat, log = [], []
    agent = build(counts, lat, log)
    old = None
    clock = time.perf_counter
    start = clock()
    for v in values:
        t0 = clock()
        if old is not None:
            agent.call(Trigger.removal, GoalType.belief, old, Intention())
        old = Literal("joint", (v,))
        agent.call(Trigger.addition, GoalType.belief, old, Intention())
        while agent.step():
            pass
        lat.append(clock() - t0)
    total = clock() - start
    counts["protect"] = counts["say"]
    return counts, total, lat, log


def main():
    values = readings(int(sys.argv[1]) if len(sys.argv) > 1 else 20_000)
    runs = int(sys.argv[2]) if len(sys.argv) > 2 else 1
    out = []
    for _ in range(runs):
        counts, total, lat, log = one_run(values)
        out.append({"counts": counts, "total_s": total, "latencies_s": lat, "log": log})
    json.dump({"version": getattr(agentspeak, "__version__", "0.2.2"), "runs": out}, sys.stdout)


if __name__ == "__main__":
    main()
