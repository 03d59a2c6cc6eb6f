"""The ``asaf-bdi`` command line: the top-level parser and the error handling every command
shares. Each command is a module of :mod:`asaf_bdi.commands` (``add`` its parser, ``run``
it), built on the Python API (:mod:`asaf_bdi.api`)."""

from __future__ import annotations

import argparse
import importlib
import os
import sqlite3
import sys

from . import __version__
from .commands.common import INTERNAL_EXIT, UserError
from .lang.diagnostics import PlanError, render_all

__all__ = ["INTERNAL_EXIT", "UserError", "build_parser", "main"]

EPILOG = """\
examples:
  asaf-bdi check plans/examples/elbow_guard.plan     report every error with file:line:col
  asaf-bdi fmt --check plans/*.plan                  are the files in canonical form?
  asaf-bdi run plans/examples/elbow_guard.plan --sensor replay \\
      --data plans/examples/online-push-1.csv        feed recorded readings to a plan
  asaf-bdi run ... --json | head                     one trace record per cycle, JSON lines
  asaf-bdi actions                                   what plans may call, by plugin
  asaf-bdi trials                                    the recorded trials of the thesis
  asaf-bdi replay online-push-1 --json               a trial through the Robot Mind
  asaf-bdi report last                               tables and plots of the last run

A .plan file declares beliefs and goals, maps events to goals (event-goal pairs) and
gives plans with AND/OR logic; docs/plan-language.md is the reference.
"""

COMMANDS = ("check", "fmt", "run", "bench", "sweep", "trials", "replay", "report", "sim",
            "actions", "test", "lsp")  # in the order --help lists them; each is asaf_bdi/commands/NAME.py


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="asaf-bdi", formatter_class=argparse.RawDescriptionHelpFormatter, epilog=EPILOG,
        description="A robot mind that predicts harm to its joints, feels synthetic pain and "
                    "acts on it: the Adaptive Self-Awareness Framework as a BDI agent with "
                    "declarative .plan files.")
    p.add_argument("--version", action="version", version=f"asaf-bdi {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        importlib.import_module(f"asaf_bdi.commands.{name}").add(sub)
    return p


def _stop_on_sigterm() -> None:
    """SIGTERM unwinds like Ctrl-C, so a stopped run still stores its completed readings."""
    import signal
    import threading
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, lambda signum, frame: sys.exit(128 + signum))


def _database_error(err) -> None:
    """Say what is wrong with the database; only a damaged one gets the advice to move
    it away (a read-only or full one is healthy, and moving it would lose its runs)."""
    advice = ("; move it away (asaf-bdi makes a new one) or name another with --db"
              if getattr(err, "damaged", False) else "")
    print(f"asaf-bdi: {err}{advice}", file=sys.stderr)


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    _stop_on_sigterm()
    from .database import DatabaseError
    try:
        return args.func(args)
    except KeyboardInterrupt:
        print("asaf-bdi: interrupted", file=sys.stderr)
        return 130
    except UserError as err:
        print(f"asaf-bdi: {err}", file=sys.stderr)
        return 1
    except PlanError as err:
        print(render_all(err.diagnostics), file=sys.stderr)
        return 1
    except BrokenPipeError:
        return 0
    except OSError as err:  # a file or folder the command was pointed at
        where = f" {err.filename}" if err.filename else ""
        print(f"asaf-bdi: cannot use{where}: {err.strerror or err}", file=sys.stderr)
        return 1
    except DatabaseError as err:
        _database_error(err)
        return 1
    except sqlite3.Error as err:  # met by a command after the database opened
        from .database import explain
        _database_error(explain(getattr(args, "db", None) or "the database", err))
        return 1
    except Exception as err:  # noqa: BLE001 - the last line of defence, not the fix
        print(f"asaf-bdi: internal error: {type(err).__name__}: {err}. This is a bug in "
              f"asaf-bdi {__version__}; please report it with the command that caused it "
              f"(run it with ASAF_BDI_TRACEBACK=1 to see where it happened)", file=sys.stderr)
        if os.environ.get("ASAF_BDI_TRACEBACK"):
            raise
        return INTERNAL_EXIT


if __name__ == "__main__":
    sys.exit(main())
