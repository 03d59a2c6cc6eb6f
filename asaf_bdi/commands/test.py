"""``asaf-bdi test PLAN [--properties FILE.py]``: property tests of a plan
(asaf_bdi.testing, docs/testing.md)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from asaf_bdi.commands import SUMMARIES

DESCRIPTION = """\
Feed generated readings of a joint through a plan (the Robot Mind of --model when the
plan declares the pain dictionary; a plain agent on joint(J, V, T) percepts otherwise) and
check properties of what it did. The defaults: no unhandled failure on any readings; no
body.* or nao.* action before a warning, a pain or an alert; no Stop Now at rest.
--properties adds the @asaf_bdi.testing.prop functions of a Python file. A property that
does not hold is reported with the smallest example found, written as a CSV that
asaf-bdi replays. Exit status 1 when a property does not hold."""


def add(sub) -> None:
    from asaf_bdi.commands.common import COUNT, SEED
    t = sub.add_parser("test", help=SUMMARIES["test"], description=DESCRIPTION,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    t.add_argument("plan", metavar="PLAN")
    t.add_argument("--properties", action="append", metavar="FILE.py", default=[],
                   help="a Python file of @prop properties (repeatable)")
    t.add_argument("--model", choices=["spd", "pain-matrix"], default="spd",
                   help="the Robot Mind's pain model (default spd)")
    t.add_argument("--examples", type=COUNT, default=100,
                   help="examples per property (default 100)")
    t.add_argument("--seed", type=SEED, default=0,
                   help="seeds the examples: the same seed draws the same ones (default 0)")
    t.add_argument("--no-defaults", action="store_true",
                   help="run only the --properties, not the three defaults")
    t.add_argument("--out", metavar="DIR", default="out/test",
                   help="where the smallest failing examples are written (default out/test)")
    t.set_defaults(func=run)


def _load_properties(path: Path, user_error) -> list:
    from asaf_bdi import testing
    try:
        return testing.load_properties(path)
    except testing.PropertiesError as err:
        raise user_error(str(err)) from None


def run(args) -> int:
    from asaf_bdi import testing
    from asaf_bdi.asaf.config import ConfigError
    from asaf_bdi.commands.common import UserError
    from asaf_bdi.lang.diagnostics import render_all
    from asaf_bdi.program import load
    plan = Path(args.plan)
    model = args.model.replace("-", "_")
    program = load(plan, testing.registry(["replay"]))
    if program.diagnostics:
        print(render_all(program.diagnostics), file=sys.stderr)
    if not program.ok:
        raise UserError(f"{plan}: not tested: {len(program.errors)} error(s)")
    props = [] if args.no_defaults else list(testing.DEFAULTS)
    for f in args.properties:
        props += _load_properties(Path(f), UserError)
    if not props:
        raise UserError("nothing to test: --no-defaults and no --properties")
    mind = testing.is_mind_plan(program)
    try:  # a plan that cannot run at all says so once, before any property
        testing.runnable(program, model)
    except ConfigError as err:
        raise UserError(f"{plan}: cannot run in the Robot Mind: {err}") from None
    print(f"asaf-bdi test: {program.root}, "
          f"{'the Robot Mind, model ' + model if mind else 'a plain agent on joint percepts'}"
          f", {args.examples} examples per property, seed {args.seed}")
    failed = 0
    out = Path(args.out)
    for fn in props:
        spec = fn.asaf_property
        try:
            n = testing.verify(program, fn, model=model, examples=args.examples, seed=args.seed)
        except ConfigError as err:
            raise UserError(f"{plan}: cannot run in the Robot Mind: {err}") from None
        except testing.PropertyFailed as err:
            failed += 1
            out.mkdir(parents=True, exist_ok=True)
            csv = out / f"{plan.stem}-{_slug(spec.name)}.csv"
            csv.write_text(err.example.to_csv(), encoding="utf-8")
            again = (f"asaf-bdi replay {csv} --plan {program.root} --model {args.model} "
                     f"--no-halt" if mind else
                     f"asaf-bdi run {program.root} --sensor replay --data {csv}")
            why = str(err.error) or type(err.error).__name__
            print(f"FAIL {spec.name}: {why}")
            print(f"     smallest example: {err.example.what} ({len(err.example)} readings)")
            print(f"     written to {csv}; see it again: {again}")
            continue
        print(f"ok   {spec.name}: held on {n} examples")
    print(f"{len(props) - failed} of {len(props)} properties held")
    return 1 if failed else 0


def _slug(name: str) -> str:
    return "".join(c if c.isalnum() else "-" for c in name.lower()).strip("-")
