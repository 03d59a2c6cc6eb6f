"""How a percept's cost grows with the program: indexed matching against the plain paths.

    .venv/bin/python bench/matching.py [--sizes 10,100,1000,10000] [--percepts 2000]

Five shapes, each at N = 10 ... 10,000, where a plain interpreter's work grows with N:
- pairs:  N pairs `on +sample(k_i, V) => g(k_i, V)`; a percept matches one;
- plans:  N plans `plan g(k_i, V)`; the goal of a percept has one applicable;
- query:  N beliefs `mode(x_i, k_i)`; a plan's context `mode(X, K)` with K known (a
          ground argument that is not the first);
- equal:  N beliefs `q(k_i, w_i)`; a context `q(A, W) and A == K` (an equality that fixes
          the query's first argument);
- while:  N intentions waiting on an action, each with `while level_i(L) and L < 5`;
          a percept changes one of the level beliefs.
Each shape runs indexed (the default) and on the plain paths (every pair and plan tried,
queries by their first argument only, every waiting intention reassessed), in this one
invocation, and prints the time a percept takes (median of --runs runs) against N, and
the growth from the smallest N to the largest. Each run must do its job: the actions it
took are counted against what the percepts ask for, and a run that did otherwise stops
the benchmark (exit status 2). Fewer percepts are timed on the plain paths at large N.

A larger N costs some time at the same work (bigger dicts, fewer cache hits), so with
--instructions the indexed runs are counted by valgrind's callgrind instead (a run of
--percepts less one of a tenth of them: the set-up cancels out), which the memory's
speed does not move: flat there is flat work. That mode holds the target: the count at
the largest N at most FLAT times the smallest's, for every shape (exit status 1 when
not).
"""

from __future__ import annotations

import argparse
import random
import statistics
import sys
import time
from contextlib import contextmanager
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from harness import (REPO, counted_per, have_callgrind, machine,  # noqa: E402
                     use_project_python)

use_project_python(__file__)
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "tests"))

from asaf_bdi.asaf import actions as mind  # noqa: E402
from asaf_bdi.core import compile as C, cycle, queries  # noqa: E402
from asaf_bdi.core.agent import Agent  # noqa: E402
from asaf_bdi.core.values import Atom  # noqa: E402
from asaf_bdi.plugins.registry import ActionHandle, Registry  # noqa: E402
from asaf_bdi.program import load_string  # noqa: E402

FLAT = 1.5  # the indexed cost at the largest N, at most this many times the smallest's


class Bench:
    """A registry with a counting action (bench.ok) and one that waits (bench.later)."""

    def __init__(self):
        self.done = 0
        self.reg = mind.register(Registry())
        # one sample belief at a time (key 0: each percept replaces the last), so that the
        # belief base does not grow with the names a run meets
        self.reg.declare_percept("sample", ("name", "value"), "a percept", "bench", key=0)
        self.reg.declare_percept("tick", ("value",), "a percept of no pair", "bench", key=0)

        @self.reg.action("bench.ok", (("i", "any"),), "counts")
        def ok(ctx, i):
            self.done += 1

        @self.reg.action("bench.later", (("i", "any"),), "never completes")
        def later(ctx, i):
            return ActionHandle()


def program(shape: str, n: int) -> str:
    k = [f"k{i}" for i in range(n)]
    if shape == "pairs":
        return ("goal g(K, V);\nplan g(K, V) { bench.ok(K); }\n"
                + "".join(f"on +sample({x}, V) => g({x}, V);\n" for x in k))
    if shape == "plans":
        return ("goal g(K, V);\non +sample(K, V) => g(K, V);\n"
                + "".join(f"plan g({x}, V) {{ bench.ok({i}); }}\n" for i, x in enumerate(k)))
    if shape == "query":
        return ("belief mode(a, b);\ngoal h(K, V);\non +sample(K, V) => h(K, V);\n"
                "plan h(K, V) if mode(X, K) { bench.ok(X); }\nplan h(K, V) { succeed; }\n")
    if shape == "equal":
        return ("belief q(a, b);\ngoal h(K, V);\non +sample(K, V) => h(K, V);\n"
                "plan h(K, V) if q(A, W) and A == K { bench.ok(W); }\n"
                "plan h(K, V) { succeed; }\n")
    if shape == "while":
        return ("goal w(K);\non +sample(K, V) => w(K);\n"
                + "".join(f"belief level{i}(a);\n" for i in range(n))
                + "".join(f"plan w({x}) while level{i}(L) and L < 5 {{ bench.later({i}); }}\n"
                          for i, x in enumerate(k)))
    raise ValueError(shape)


def setup(shape: str, n: int):
    bench = Bench()
    prog = load_string(program(shape, n), bench.reg, file=f"{shape}.plan").raise_on_errors()
    agent = Agent(prog, bench.reg, seed=0)
    beliefs = agent.beliefs
    if shape == "query":
        for i in range(n):
            beliefs.add(("current", "mode", 2), (Atom(f"x{i}"), Atom(f"k{i}")))
    elif shape == "equal":
        for i in range(n):
            beliefs.add(("current", "q", 2), (Atom(f"k{i}"), Atom(f"w{i}")))
    elif shape == "while":
        for i in range(n):
            beliefs.add(("current", f"level{i}", 1), (0,))
        for i in range(n):
            agent.push_percept("sample", (Atom(f"k{i}"), 0.0))
            agent.run_until_idle()
        if len(agent.waiting) != n:
            raise SystemExit(f"while, N={n}: {len(agent.waiting)} intentions wait, not {n}")
    return bench, agent


def bare(shape: str, n: int, percepts: int) -> None:
    """One indexed run, nothing timed (for --instructions, under callgrind)."""
    bench, agent = setup(shape, n)
    rng = random.Random(0)
    for i in range(percepts):
        j = rng.randrange(n)
        if shape == "while":
            agent.beliefs.replace(("current", f"level{j}", 1), (i % 5,))
            agent.push_percept("tick", (i,))
        else:
            agent.push_percept("sample", (Atom(f"k{j}"), float(i)))
        agent.run_until_idle()
    want = 0 if shape == "while" else percepts
    if bench.done != want:
        raise SystemExit(f"{shape}, N={n}: {bench.done} actions, not {want}")


def instructions(sizes: list, percepts: int) -> int:
    if not have_callgrind():
        return 2
    commands = {(shape, n): (lambda p, shape=shape, n=n: [
        sys.executable, __file__, "--bare", shape, str(n), str(p)])
        for shape in SHAPES for n in sizes}
    per = counted_per(commands, percepts, percepts // 10)
    print(f"# instructions a percept, indexed: a run of {percepts} percepts less one of "
          f"{percepts // 10}, callgrind\n# {machine()}")
    print(f"{'shape':<7} " + " ".join(f"{'N=' + format(n, ','):>12}" for n in sizes)
          + f" {'growth':>8}")
    flat = True
    for shape in SHAPES:
        row = [per[(shape, n)][0] for n in sizes]
        growth = row[-1] / row[0]
        flat &= growth <= FLAT
        print(f"{shape:<7} " + " ".join(f"{x:>12,.0f}" for x in row)
              + f" {growth:>7.2f}x" + ("" if growth <= FLAT else "  NOT flat"))
    print(f"(growth: the largest N's count over the smallest's; flat is at most {FLAT}x)")
    return 0 if flat else 1


def timed(shape: str, n: int, percepts: int, seed: int) -> float:
    """Seconds a percept, over ``percepts`` of them; SystemExit(2) when the run's actions
    are not the ones asked for."""
    bench, agent = setup(shape, n)
    rng = random.Random(seed)
    picks = [rng.randrange(n) for _ in range(percepts)]
    names = [Atom(f"k{j}") for j in picks]
    push, run = agent.push_percept, agent.run_until_idle
    if shape == "while":
        keys = [("current", f"level{j}", 1) for j in picks]
        replace = agent.beliefs.replace
        start = time.perf_counter()
        for i, key in enumerate(keys):
            replace(key, (i % 5,))  # a new level, under 5: the condition still holds
            push("tick", (i,))
            run()
        took = time.perf_counter() - start
        if len(agent.waiting) != n or bench.done:
            raise SystemExit(f"while, N={n}: {len(agent.waiting)} wait after the run, "
                             f"not {n}")
        return took / percepts
    start = time.perf_counter()
    for i, name in enumerate(names):
        push("sample", (name, float(i)))
        run()
    took = time.perf_counter() - start
    if bench.done != percepts:
        print(f"{shape}, N={n}: {bench.done} actions for {percepts} percepts", file=sys.stderr)
        raise SystemExit(2)
    return took / percepts


@contextmanager
def plain_paths():
    saved = C.INDEX_MIN, queries.INDEX_ANY, cycle.REASSESS_WATCHED
    C.INDEX_MIN, queries.INDEX_ANY, cycle.REASSESS_WATCHED = 10 ** 9, False, False
    try:
        yield
    finally:
        C.INDEX_MIN, queries.INDEX_ANY, cycle.REASSESS_WATCHED = saved


SHAPES = ("pairs", "plans", "query", "equal", "while")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", default="10,100,1000,10000")
    ap.add_argument("--percepts", type=int, default=2000)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--instructions", action="store_true",
                    help="count the indexed runs' instructions a percept with callgrind "
                         "instead of timing both paths (some minutes)")
    ap.add_argument("--bare", nargs=3, metavar=("SHAPE", "N", "PERCEPTS"),
                    help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.bare:
        bare(args.bare[0], int(args.bare[1]), int(args.bare[2]))
        return 0
    sizes = [int(s) for s in args.sizes.split(",")]
    if args.instructions:
        return instructions(sizes, args.percepts)
    print(f"# a percept's cost against N, indexed and on the plain paths; median of "
          f"{args.runs} runs\n# {machine()}")
    print(f"{'shape':<7} {'N':>7} {'indexed':>12} {'plain':>12} {'plain/indexed':>14}")
    for shape in SHAPES:
        first = last = None
        for n in sizes:
            ours = statistics.median(timed(shape, n, args.percepts, r) for r in range(args.runs))
            few = max(20, min(args.percepts, 200_000 // n))  # the plain paths grow with N
            with plain_paths():
                theirs = statistics.median(timed(shape, n, few, r) for r in range(args.runs))
            print(f"{shape:<7} {n:>7,} {ours * 1e6:>9.1f} us {theirs * 1e6:>9.1f} us "
                  f"{theirs / ours:>13.1f}x")
            first = ours if first is None else first
            last = ours
        print(f"{shape:<7} indexed: {last / first:.2f}x from N={sizes[0]:,} to "
              f"N={sizes[-1]:,}")
    print("(time a percept also grows with the memory a larger program takes; "
          "--instructions counts the work alone, against the flatness target)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
