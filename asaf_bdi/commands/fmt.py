"""``asaf-bdi fmt FILE...``: .plan files rewritten in canonical form, comments kept."""

from __future__ import annotations

import sys
from pathlib import Path

from asaf_bdi.commands import SUMMARIES
from asaf_bdi.lang.diagnostics import render_all


def add(sub) -> None:
    f = sub.add_parser("fmt", help=SUMMARIES["fmt"],
                       description="Rewrite .plan files in canonical form, keeping comments. "
                       "Files with syntax errors are left untouched.")
    f.add_argument("files", nargs="+", metavar="FILE")
    g = f.add_mutually_exclusive_group()
    g.add_argument("--check", action="store_true",
                   help="change nothing; show what would change, as a unified diff, and "
                        "exit 1 if a file is not in canonical form")
    g.add_argument("--stdout", action="store_true", help="print the result instead of writing")
    f.set_defaults(func=run)


def run(args) -> int:
    from asaf_bdi.lang.formatter import fmt
    from asaf_bdi.lang.loader import display_name, read_source
    from asaf_bdi.lang.parser import parse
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
                import difflib
                print(f"{name}: not in canonical form")
                sys.stdout.writelines(difflib.unified_diff(
                    text.splitlines(keepends=True), out.splitlines(keepends=True),
                    fromfile=name, tofile=f"{name} (canonical)"))
                status = 1
        elif out != text:
            path.write_text(out, encoding="utf-8")
            print(f"formatted {name}")
    return status
