"""The peer benchmark: one pain-response program on asaf-bdi and on python-agentspeak.

    make bench            (or: .venv/bin/python bench/peer.py [--runs 5] [--n 20000])

Both frameworks run the peer benchmark's program (bench/peer.plan
here, the AgentSpeak original in bench/agentspeak_side.py) on the same 20,000 readings,
interleaved run by run in one invocation. python-agentspeak 0.2.2 is GPL, so it lives
in its own environment, bench/.venv-peer, made on first use; it is not a dependency of
asaf-bdi. Each side must report the plain loop's counts, and every side must take the
same actions at the same percepts as asaf-bdi, or the comparison is void (exit 1).

With --instructions, each side is counted in machine instructions a percept instead
(valgrind's callgrind: a run of 2,000 percepts less a run of none), which the machine's
speed does not move: each side's loop as the timed runs go, a clock read around every
percept on both sides; the helper process's row is not counted (callgrind follows one
process).

Reported: percepts/s (median of the runs, a fresh agent each run), per-percept latency
(median and p99 over all runs) and the ratio of asaf-bdi's percepts/s to
python-agentspeak's, measured in the same invocation: asaf-bdi with the trace off, the
same through the reference driver of the cycle (the named steps, what the fused loop
must equal: the fused loop's speed-up is why there are two), with
every cycle's record kept in memory, written as JSON lines by the run's process, and
written by a helper process (two processes; counted until the helper's last line); and
the floor (bench/floor.py): the peer program written out by hand as the smallest BDI loop
that does its steps, for how much asaf-bdi's generality costs.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
PEER_ENV = HERE / ".venv-peer"
PEER_PACKAGE = "agentspeak==0.2.2"

sys.path.insert(0, str(HERE))
from harness import counted_per, have_callgrind, machine, use_project_python  # noqa: E402

use_project_python(__file__)

from floor import floor_run  # noqa: E402
from peer_input import N, plain_loop, readings  # noqa: E402

from asaf_bdi.core.agent import Agent  # noqa: E402
from asaf_bdi.asaf import actions as mind  # noqa: E402
from asaf_bdi.plugins.manifest import declare, load_manifest  # noqa: E402
from asaf_bdi.plugins.registry import Registry  # noqa: E402
from asaf_bdi.program import load  # noqa: E402


def peer_python() -> Path:
    python = PEER_ENV / "bin" / "python"
    if not python.exists():
        print(f"setting up {PEER_ENV.relative_to(REPO)} with {PEER_PACKAGE} ...", flush=True)
        subprocess.run([sys.executable, "-m", "venv", str(PEER_ENV)], check=True)
        subprocess.run([str(python), "-m", "pip", "install", "--quiet",
                        "--disable-pip-version-check", PEER_PACKAGE], check=True)
    return python


def ours_setup(lat: list, log: list):
    """The program, its registry and the action counts; each action also goes into
    ``log`` as [the percept's index (the latencies taken so far), its name]."""
    counts = {"set_stiffness": 0, "say": 0, "alert": 0}
    reg = mind.register(Registry())
    declare(reg, load_manifest(HERE / "robot.yaml"))

    def counter(name):
        def action(ctx, arg):
            counts[name] += 1
            log.append([len(lat), name])
        return action

    for name in counts:
        reg.bind(f"bench.{name}", counter(name))

    program = load(HERE / "peer.plan", reg).raise_on_errors()
    return program, reg, counts


def reference_idle(agent, max_cycles: int = 10_000) -> int:
    """Agent.run_until_idle through the reference driver: ``cycle()``, the named steps of
    core/cycle.py, one cycle at a time until the agent is idle."""
    n = 0
    while n < max_cycles and not agent.idle:
        agent.cycle()
        n += 1
    return n


def ours_run(values, trace: str = "", reference: bool = False):
    """``reference``: the agent's cycles through its reference driver (reference_idle),
    not the fused loop. ``trace``: "" off; "memory": every cycle's record kept (trace.TraceRecorder, built
    lazily, never read); "jsonl": every record written as a JSON line to a file by the
    run's process (trace.JsonLinesWriter); "jsonl-helper": the same lines written by a
    helper process (trace_writer.JsonLinesProcess, as `run --json` writes them), its
    start before the clock and the wait for its last line within it."""
    import tempfile
    from asaf_bdi.core.trace import JsonLinesWriter, TraceRecorder
    from asaf_bdi.trace_writer import JsonLinesProcess
    lat, log = [], []
    program, reg, counts = ours_setup(lat, log)
    sink = out = None
    if trace == "memory":
        sink = TraceRecorder()
    elif trace == "jsonl":
        out = tempfile.TemporaryFile("w+", encoding="utf-8")
        sink = JsonLinesWriter(out)
    elif trace == "jsonl-helper":
        out = tempfile.TemporaryFile("w+", encoding="utf-8")
        sink = JsonLinesProcess(out)
    agent = Agent(program, reg, trace=sink)
    clock = time.perf_counter
    push, run = agent.push_percept, agent.run_until_idle
    if reference:
        run = lambda: reference_idle(agent)  # noqa: E731
    start = clock()
    for v in values:
        t0 = clock()
        push("joint", (v,))
        run()
        lat.append(clock() - t0)
    if sink is not None and hasattr(sink, "close"):
        sink.close()  # every line written
    total = clock() - start
    if out is not None:
        out.close()
    counts["protect"] = counts["say"]
    counts["log"] = log
    return counts, total, lat


def floor_side(values):
    """The hand-written floor (bench/floor.py), as a side: counts with its action log,
    seconds, latencies."""
    lat, log = [], []
    counts, total = floor_run(values, lat, log)
    counts["log"] = log
    return counts, total, lat


def plain_run(values):
    start = time.perf_counter()
    counts = plain_loop(values)
    return counts, time.perf_counter() - start


def peer_run(python: Path, n: int):
    out = subprocess.run([str(python), str(HERE / "agentspeak_side.py"), str(n), "1"],
                         check=True, capture_output=True, text=True)
    run = json.loads(out.stdout)["runs"][0]
    run["counts"]["log"] = run["log"]
    return run["counts"], run["total_s"], run["latencies_s"]


def pct(xs, q):
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(q * len(xs)))]


# --instructions: each side counted by valgrind's callgrind, which the machine's speed
# does not move: a run of COUNTED percepts less a run of none (the set-up cancels out)
COUNTED = 2000
TRACES = {"asaf-bdi": "", "asaf-bdi, trace in memory": "memory",
          "asaf-bdi, trace to JSON lines": "jsonl"}


def instructions(python: Path) -> int:
    """Print each side's instructions a percept, and the ratios to python-agentspeak."""
    if not have_callgrind():
        return 2
    sides = {name: lambda n, mode=mode: [sys.executable, __file__, "--one", mode or "off",
                                         "--n", str(n)] for name, mode in TRACES.items()}
    sides["python-agentspeak 0.2.2"] = lambda n: [str(python), str(HERE / "agentspeak_side.py"),
                                                  str(n), "1"]
    per = {name: n[0] for name, n in counted_per(sides, COUNTED, 0).items()}
    peer = per["python-agentspeak 0.2.2"]
    print(f"\npeer benchmark in instructions: {COUNTED} percepts less none, callgrind, "
          f"PYTHONHASHSEED=0, OPENBLAS_NUM_THREADS=1")
    print(f"machine: {machine()}\n")
    print(f"{'':30} {'instructions a percept':>23} {'python-agentspeak / this':>26}")
    for name, n in per.items():
        print(f"{name:30} {n:>23,.0f} {peer / n:>25.1f}x")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--n", type=int, default=N, help="number of percepts (default 20000)")
    ap.add_argument("--json", action="store_true", help="print the figures as one JSON object")
    ap.add_argument("--instructions", action="store_true",
                    help="count each side's instructions a percept with valgrind's callgrind "
                         "instead of timing it (a few minutes; the machine's speed does not "
                         "move the counts)")
    ap.add_argument("--one", choices=("off", "memory", "jsonl"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.one:  # one side's run for --instructions, under callgrind
        ours_run(readings(args.n), "" if args.one == "off" else args.one)
        return 0
    if args.instructions:
        return instructions(peer_python())

    values = readings(args.n)
    expected = plain_loop(values)
    python = peer_python()
    sides = {"asaf-bdi": [], "asaf-bdi, reference driver": [], "asaf-bdi, trace in memory": [],
             "asaf-bdi, trace to JSON lines": [], "asaf-bdi, JSON lines by helper": [],
             "python-agentspeak 0.2.2": [],
             "the floor: bench/floor.py": [],
             "plain Python loop": []}
    lats = {k: [] for k in sides}
    for i in range(args.runs):
        print(f"run {i + 1}/{args.runs} ...", file=sys.stderr, flush=True)
        for name, fn in (("asaf-bdi", lambda: ours_run(values)),
                         ("python-agentspeak 0.2.2", lambda: peer_run(python, args.n)),
                         ("asaf-bdi, reference driver",
                          lambda: ours_run(values, reference=True)),
                         ("asaf-bdi, trace in memory", lambda: ours_run(values, "memory")),
                         ("asaf-bdi, trace to JSON lines", lambda: ours_run(values, "jsonl")),
                         ("asaf-bdi, JSON lines by helper",
                          lambda: ours_run(values, "jsonl-helper")),
                         ("the floor: bench/floor.py", lambda: floor_side(values))):
            counts, total, lat = fn()
            got = {k: counts[k] for k in ("protect", "alert")}
            want = {k: expected[k] for k in ("protect", "alert")}
            if got != want:
                print(f"{name} counted {got}, the plain loop {want}: comparison void",
                      file=sys.stderr)
                return 1
            if name == "asaf-bdi":
                ours_log = counts["log"]
            elif counts["log"] != ours_log:  # the same actions at the same percepts
                first = next(i for i, (a, b) in enumerate(zip(counts["log"] + [None],
                                                                ours_log + [None])) if a != b)
                print(f"{name} acted differently from asaf-bdi from its action {first} on "
                      f"(percept, action): {counts['log'][first:first + 3]} against "
                      f"{ours_log[first:first + 3]}: comparison void", file=sys.stderr)
                return 1
            sides[name].append(args.n / total)
            lats[name].extend(lat)
        counts, total = plain_run(values)
        sides["plain Python loop"].append(args.n / total)

    med = {k: statistics.median(v) for k, v in sides.items()}
    peer = med["python-agentspeak 0.2.2"]
    ratio = med["asaf-bdi"] / peer
    result = {"machine": machine(), "percepts": args.n, "runs": args.runs,
              "counts": {"protect": expected["protect"], "alert": expected["alert"]},
              "percepts_per_s_median": med,
              "latency_us": {k: {"median": statistics.median(v) * 1e6, "p99": pct(v, 0.99) * 1e6}
                             for k, v in lats.items() if v},
              "ratio_vs_agentspeak": ratio,
              "ratio_reference_driver": med["asaf-bdi, reference driver"] / peer,
              "fused_over_reference": med["asaf-bdi"] / med["asaf-bdi, reference driver"],
              "ratio_trace_in_memory": med["asaf-bdi, trace in memory"] / peer,
              "ratio_trace_to_json_lines": med["asaf-bdi, trace to JSON lines"] / peer,
              "ratio_json_lines_by_helper": med["asaf-bdi, JSON lines by helper"] / peer,
              "floor_vs_agentspeak": med["the floor: bench/floor.py"] / peer,
              "floor_over_asaf_bdi": med["the floor: bench/floor.py"] / med["asaf-bdi"]}
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    print(f"\npeer benchmark: {args.n} percepts, median of {args.runs} runs, one invocation")
    print(f"machine: {result['machine']}")
    print(f"counts (all sides agree with the plain loop): protect {expected['protect']}, "
          f"alert {expected['alert']}\n")
    print(f"{'':30} {'percepts/s':>12} {'latency median':>15} {'p99':>10}")
    for name in sides:
        lat = result["latency_us"].get(name)
        lm = f"{lat['median']:.1f} us" if lat else "-"
        lp = f"{lat['p99']:.1f} us" if lat else "-"
        print(f"{name:30} {med[name]:>12,.0f} {lm:>15} {lp:>10}")
    print(f"\nratio asaf-bdi / python-agentspeak: {ratio:.2f}x with the trace off; "
          f"{result['ratio_trace_in_memory']:.2f}x with every cycle's record kept in memory "
          f"(built lazily, not read); {result['ratio_trace_to_json_lines']:.2f}x with every "
          f"record written to a file as a JSON line by the run's process; "
          f"{result['ratio_json_lines_by_helper']:.2f}x with the same lines formatted and "
          f"written by a helper process (two processes; `run --json` writes so), counted "
          f"until its last line is written")
    print(f"the floor (bench/floor.py, the peer program written out by hand as a minimal "
          f"BDI loop): {result['floor_vs_agentspeak']:.2f}x python-agentspeak, "
          f"{result['floor_over_asaf_bdi']:.2f}x asaf-bdi with the trace off")
    print(f"the fused loop (Agent.run_until_idle) against the reference driver (the named "
          f"steps, cycle() by cycle()): {result['fused_over_reference']:.2f}x the percepts/s "
          f"({result['ratio_reference_driver']:.2f}x python-agentspeak through the reference "
          f"driver)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
