"""How long `asaf-bdi check` takes on a 1 MB plan file, clean and with 100 errors.

Three files of about 1 MB are written to a temporary folder, each made of copies of one
event-goal pair and its plan (the shape of the shipped plans):
- clean: no mistake;
- syntax: 100 of the items have a syntax error (`=>>`), spread over the file;
- semantic: 100 plans remove a belief nobody declared.

Each is checked `--repeat` times by a fresh `asaf-bdi check` process (start-up included);
the report prints the median wall time. In the same run it times Lark's own LALR parser
with its tree and a Transformer over the same grammar on the clean file, the parser
asaf-bdi used before its table-driven engine, and prints the ratio.

    .venv/bin/python bench/check_speed.py            (make bench-check)
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ITEM = ("belief b{i}(x);\ngoal g{i}(X);\non +b{i}(X) => g{i}(X);\n"
        "plan g{i}(X) {{\n    mind.alert(future_pain, \"hello {i}\");\n    -{gone}{i}(X);\n}}\n\n")
SIZE = 1_000_000
ERRORS = 100


def plan_file(kind: str) -> str:
    items, i, size = [], 0, 0
    while size < SIZE:
        items.append(ITEM.format(i=i, gone="b"))
        size += len(items[-1])
        i += 1
    step = len(items) // ERRORS
    for k in range(0, step * ERRORS, step):
        if kind == "syntax":
            items[k] = items[k].replace("=>", "=>>")
        elif kind == "semantic":
            items[k] = ITEM.format(i=k, gone="nobody")
    return 'include "asaf:spd.plan";\n' + "".join(items)


def check_once(path: Path) -> tuple[float, str]:
    exe = Path(sys.executable).with_name("asaf-bdi")
    t0 = time.perf_counter()
    done = subprocess.run([str(exe), "check", str(path)], capture_output=True, text=True)
    took = time.perf_counter() - t0
    last = (done.stdout.strip().splitlines() or [""])[-1]
    return took, last


def lark_reference(text: str) -> float:
    from lark import Lark, Transformer

    from asaf_bdi.lang.parser import grammar_text

    class Nothing(Transformer):  # a Transformer that builds no AST: Lark's walk alone
        def __default__(self, data, children, meta):
            return None
    lark = Lark(grammar_text(), parser="lalr", lexer="contextual", propagate_positions=True,
                maybe_placeholders=False)
    t0 = time.perf_counter()
    Nothing().transform(lark.parse(text))
    return time.perf_counter() - t0


def engine(text: str) -> float:
    from asaf_bdi.lang.parser import parse
    t0 = time.perf_counter()
    module, diags = parse(text, "clean.plan")
    assert module is not None and not diags
    return time.perf_counter() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        print(f"asaf-bdi check on ~1 MB plan files, median of {args.repeat} fresh processes")
        for kind in ("clean", "syntax", "semantic"):
            path = Path(tmp) / f"{kind}.plan"
            path.write_text(plan_file(kind), encoding="utf-8")
            runs = [check_once(path) for _ in range(args.repeat)]
            took = statistics.median(t for t, _ in runs)
            print(f"  {kind:<9} {path.stat().st_size / 1e6:.2f} MB  {took:5.2f} s   "
                  f"{runs[0][1]}")
        text = (Path(tmp) / "clean.plan").read_text(encoding="utf-8")
        ours = statistics.median(engine(text) for _ in range(args.repeat))
        lark = statistics.median(lark_reference(text) for _ in range(args.repeat))
        print(f"parse of the clean file in this process: engine {ours:.2f} s (AST built), "
              f"Lark LALR + tree + Transformer {lark:.2f} s (no AST built): "
              f"{lark / ours:.1f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
