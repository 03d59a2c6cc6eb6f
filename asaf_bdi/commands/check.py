"""``asaf-bdi check FILE...``: parse and check .plan files, every problem at its place."""

from __future__ import annotations

from asaf_bdi.commands import SUMMARIES
from asaf_bdi.commands.common import registry_for_checking
from asaf_bdi.lang.diagnostics import render_all


def add(sub) -> None:
    c = sub.add_parser("check", help=SUMMARIES["check"],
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
    c.set_defaults(func=run)


def run(args) -> int:
    from asaf_bdi.api import check
    reg = registry_for_checking(args.robot, args.manifest)
    errors = warnings = 0
    for path in args.files:
        prog = check(path, registry=reg)
        if prog.diagnostics:
            print(render_all(prog.diagnostics))
        errors += len(prog.errors)
        warnings += len(prog.diagnostics) - len(prog.errors)
    files = len(args.files)
    summary = f"{errors} error(s), {warnings} warning(s) in {files} file(s)"
    print(summary if errors or warnings else f"ok: {files} file(s) checked, no problems")
    return 1 if errors else 0
