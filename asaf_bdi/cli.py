"""The ``asaf-bdi`` command line."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from . import __version__
from .lang.diagnostics import PlanError, render_all

EPILOG = """\
examples:
  asaf-bdi check plans/examples/elbow_guard.plan     report every error with file:line:col
  asaf-bdi fmt --check plans/*.plan                  are the files in canonical form?
  asaf-bdi run plans/examples/elbow_guard.plan --sensor replay \\
      --data plans/examples/online-push-1.csv        feed recorded readings to a plan
  asaf-bdi run ... --json | head                     one trace record per cycle, JSON lines
  asaf-bdi actions                                   what plans may call, by plugin

A .plan file declares beliefs and goals, maps events to goals (event-goal pairs) and
gives plans with AND/OR logic; docs/plan-language.md is the reference.
"""


class UserError(Exception):
    """A mistake the user can fix: printed without a traceback, exit status 1."""


def _registry(robots=None, bind=True):
    from .plugins.discovery import PluginError, build_registry
    from .plugins.manifest import ManifestError
    try:
        return build_registry(robots, bind=bind)
    except (PluginError, ManifestError) as err:
        raise UserError(str(err)) from None


def _with_manifests(registry, manifests):
    from .plugins.manifest import ManifestError, declare, load_manifest
    for path in manifests or ():
        try:
            declare(registry, load_manifest(Path(path)))
        except (ManifestError, ValueError) as err:
            raise UserError(str(err)) from None
    return registry


def cmd_check(args) -> int:
    from .program import load
    registry = _with_manifests(_registry(args.robot or None, bind=False), args.manifest)
    errors = warnings = 0
    for path in args.files:
        prog = load(path, registry)
        if prog.diagnostics:
            print(render_all(prog.diagnostics))
        errors += len(prog.errors)
        warnings += len(prog.diagnostics) - len(prog.errors)
    files = len(args.files)
    summary = f"{errors} error(s), {warnings} warning(s) in {files} file(s)"
    print(summary if errors or warnings else f"ok: {files} file(s) checked, no problems")
    return 1 if errors else 0


def cmd_fmt(args) -> int:
    from .lang.formatter import fmt
    from .lang.loader import display_name, read_source
    from .lang.parser import parse
    status = 0
    for path in args.files:
        path = Path(path)
        name = display_name(path)
        text, why = read_source(path)
        if text is None:
            print(f"{name}: cannot read: {why}", file=sys.stderr)
            status = 1
            continue
        comments: list = []
        module, diags = parse(text, name, comments=comments)
        if module is None:
            print(render_all(diags), file=sys.stderr)
            print(f"{name}: not formatted: fix the syntax errors first", file=sys.stderr)
            status = 1
            continue
        out = fmt(module, comments)
        if args.stdout:
            sys.stdout.write(out)
        elif args.check:
            if out != text:
                print(f"{name}: not in canonical form")
                status = 1
        elif out != text:
            path.write_text(out, encoding="utf-8")
            print(f"formatted {name}")
    return status


def cmd_actions(args) -> int:
    registry = _registry(args.robot or None, bind=False)
    by_plugin: dict = {}
    for spec in registry.actions.values():
        by_plugin.setdefault(spec.plugin, []).append(spec)
    for plugin in sorted(by_plugin):
        print(f"{plugin}:")
        for spec in sorted(by_plugin[plugin], key=lambda s: s.name):
            print(f"  {spec.signature()}\n      {spec.doc}")
    print("percepts (beliefs plugins provide):")
    for (name, arity), spec in sorted(registry.percepts.items()):
        print(f"  {name}({', '.join(spec.params)})  [{spec.plugin}] {spec.doc}")
    return 0


def cmd_run(args) -> int:
    from .core.agent import Agent
    from .plugins import replay
    from .program import load
    if args.sensor != "replay":
        raise UserError(f"unknown sensor {args.sensor!r}; this version runs the replay sensor")
    registry = _registry(["replay"])
    plan = Path(args.plan)
    prog = load(plan, registry)
    if prog.diagnostics:
        print(render_all(prog.diagnostics), file=sys.stderr)
    if not prog.ok:
        raise UserError(f"{plan}: not run: {len(prog.errors)} error(s)")
    data = Path(args.data) if args.data else replay.default_data()
    try:
        readings = replay.load_readings(data, trial=args.trial, joint=args.joint)
    except replay.ReplayError as err:
        raise UserError(str(err)) from None

    out = sys.stdout
    trace = (lambda rec: out.write(json.dumps(rec) + "\n")) if args.json else None
    agent = Agent(prog, registry, seed=args.seed, name=plan.stem, trace=trace)
    if not args.json:
        agent.on_output = lambda e: print(f"  t={e['time']:.2f}s  {e['kind']} "
                                          f"[{e.get('level', '')}] {e['text']}")
        agent.on_unhandled = lambda e: print(
            f"  unhandled failure of {e['goal']}: {e['error']}: {e['message']} ({e['at']})",
            file=sys.stderr)
        print(f"asaf-bdi run: {plan} on {len(readings)} reading(s) from {data}, seed {args.seed}")
    cycles = replay.feed(agent, readings, max_cycles=args.max_cycles)
    summary = {"plan": str(plan), "data": str(data), "seed": args.seed, "readings": len(readings),
               "cycles": cycles, "intentions": agent._next_intention,
               "outputs": agent.outputs, "unhandled_failures": agent.unhandled_failures,
               "idle": agent.idle}
    if args.json:
        out.write(json.dumps({"summary": summary}) + "\n")
    else:
        print(f"done: {cycles} cycle(s), {agent._next_intention} intention(s), "
              f"{len(agent.outputs)} output(s), {len(agent.unhandled_failures)} unhandled "
              f"failure(s)")
        if not agent.idle:
            print(f"  stopped with work left: a reading took more than {args.max_cycles} cycles",
                  file=sys.stderr)
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="asaf-bdi", formatter_class=argparse.RawDescriptionHelpFormatter, epilog=EPILOG,
        description="A robot mind that predicts harm to its joints, feels synthetic pain and "
                    "acts on it: the Adaptive Self-Awareness Framework as a BDI agent with "
                    "declarative .plan files.")
    p.add_argument("--version", action="version", version=f"asaf-bdi {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")

    c = sub.add_parser("check", help="check .plan files and report every problem",
                       description="Parse and check .plan files (and what they include). Every "
                       "problem is reported as file:line:col with the line and a caret. Exit "
                       "status 1 when there is an error; warnings alone exit 0.")
    c.add_argument("files", nargs="+", metavar="FILE")
    c.add_argument("--robot", action="append", metavar="NAME",
                   help="check against this robot plugin's actions and percepts (repeatable; "
                        "default: every installed robot)")
    c.add_argument("--manifest", action="append", metavar="ROBOT.yaml",
                   help="also declare what this robot manifest declares, e.g. for a plugin you "
                        "are writing (repeatable)")
    c.set_defaults(func=cmd_check)

    f = sub.add_parser("fmt", help="rewrite .plan files in canonical form",
                       description="Rewrite .plan files in canonical form, keeping comments. "
                       "Files with syntax errors are left untouched.")
    f.add_argument("files", nargs="+", metavar="FILE")
    g = f.add_mutually_exclusive_group()
    g.add_argument("--check", action="store_true",
                   help="change nothing; exit 1 if a file is not in canonical form")
    g.add_argument("--stdout", action="store_true", help="print the result instead of writing")
    f.set_defaults(func=cmd_fmt)

    r = sub.add_parser("run", help="run a plan on a sensor",
                       formatter_class=argparse.RawDescriptionHelpFormatter,
                       description="Run a plan in the reasoning cycle. With the replay sensor "
                       "each recorded reading becomes a joint(Name, Value, Time) percept and "
                       "the mind runs until idle before the next one.",
                       epilog="example:\n  asaf-bdi run plans/examples/elbow_guard.plan "
                              "--sensor replay --data plans/examples/online-push-1.csv")
    r.add_argument("plan", metavar="PLAN", help="the .plan file to run")
    r.add_argument("--sensor", default="replay", help="where percepts come from (default replay)")
    r.add_argument("--data", metavar="FILE.csv",
                   help="readings for the replay sensor: columns seq,time_s,value_rad "
                        "(default: the thesis's online push trial 1)")
    r.add_argument("--trial", metavar="ID", help="the trial to replay from a multi-trial CSV")
    r.add_argument("--joint", metavar="NAME", help="joint name for the readings "
                   "(default: the CSV's joint column, else 'joint')")
    r.add_argument("--seed", type=int, default=0, help="seed of the agent's random generator")
    r.add_argument("--json", action="store_true",
                   help="stream one trace record per cycle as JSON lines, then a summary")
    r.add_argument("--max-cycles", type=int, default=10_000, metavar="N",
                   help="cycles allowed per reading before moving on (default 10000)")
    r.set_defaults(func=cmd_run)

    a = sub.add_parser("actions", help="list the actions and percepts plugins register")
    a.add_argument("--robot", action="append", metavar="NAME")
    a.set_defaults(func=cmd_actions)
    return p


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return args.func(args)
    except UserError as err:
        print(f"asaf-bdi: {err}", file=sys.stderr)
        return 1
    except PlanError as err:
        print(render_all(err.diagnostics), file=sys.stderr)
        return 1
    except BrokenPipeError:
        return 0


if __name__ == "__main__":
    sys.exit(main())
