"""The ``asaf-bdi`` command line: the top-level parser and the error handling every command
shares. Each command is a module of :mod:`asaf_bdi.commands` (``add`` its parser, ``run``
it), built on the Python API (:mod:`asaf_bdi.api`)."""

from __future__ import annotations

import argparse
import importlib
import os
import sys

from . import __version__
from .commands import SUMMARIES
from .commands.common import INTERNAL_EXIT, UserError

__all__ = ["INTERNAL_EXIT", "UserError", "build_parser", "main"]

EPILOG = """\
examples:
  asaf-bdi check plans/examples/elbow_guard.plan     report every error with file:line:col
  asaf-bdi fmt --check plans/*.plan                  are the files in canonical form?
  asaf-bdi run plans/examples/elbow_guard.plan --sensor replay \\
      --data plans/examples/online-push-1.csv        feed recorded readings to a plan
  asaf-bdi run --json | head                         a record per reading, then the summary
  asaf-bdi run --trace cycles.jsonl                  every reasoning cycle's trace record
  asaf-bdi actions                                   what plans may call, by plugin
  asaf-bdi trials                                    the recorded trials of the thesis
  asaf-bdi replay online-push-1 --json               a trial through the Robot Mind
  asaf-bdi runs --model spd --limit 5                the stored runs, newest first
  asaf-bdi report last                               tables and plots of the last run

A .plan file declares beliefs and goals, maps events to goals (event-goal pairs) and
gives plans with AND/OR logic; docs/plan-language.md is the reference.
"""

COMMANDS = tuple(SUMMARIES)  # in the order --help lists them; each is asaf_bdi/commands/NAME.py


def _command_of(argv) -> str:
    """The subcommand an argument list names (its first word that is not an option)."""
    args = list(sys.argv[1:] if argv is None else argv)
    for i, a in enumerate(args):
        if a == "--plans":  # its value is no command
            args[i + 1:i + 2] = ["-"] if i + 1 < len(args) else []
    return next((a for a in args if not a.startswith("-")), "")


def _plugin_commands(sub, wanted: str) -> None:
    """The robot plugins' own subcommands (entry points, docs/plugins.md): the one asked
    for is imported and adds its parser; the others are listed by name only."""
    from .plugins.entry_points import COMMANDS_GROUP, entry_points
    for name, ep in sorted({ep.name: ep for ep in entry_points(COMMANDS_GROUP)}.items()):
        if name in COMMANDS:
            if name == wanted:
                print(f"asaf-bdi: the robot plugin command {name!r} ({ep.value}) is "
                      f"skipped: asaf-bdi has a command of that name", file=sys.stderr)
            continue
        package = ep.value.split(":")[0].split(".")[0]
        if name != wanted:
            sub.add_parser(name, help=f"a command of the robot plugin {package}: asaf-bdi "
                                      f"{name} --help", add_help=False)
            continue
        from .plugins.discovery import PluginError, load_hook
        try:
            load_hook(COMMANDS_GROUP, name, ("help", "add")).add(sub)
        except PluginError as err:
            failed = sub.add_parser(name, add_help=False)
            failed.add_argument("rest", nargs=argparse.REMAINDER)
            failed.set_defaults(func=_fails(str(err)))


def _fails(message: str):
    def run(args) -> int:
        raise UserError(message)
    return run


class _Parser(argparse.ArgumentParser):
    """An option is named in full: ``--rob`` is not ``--robot``, and ``run --robot panda``
    is never taken for ``--robot-url`` (argparse matches prefixes by default)."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("allow_abbrev", False)
        super().__init__(*args, **kwargs)


def build_parser(argv=None, every: bool = False) -> argparse.ArgumentParser:
    """The parser for ``argv``: its command's in full, every other command by its
    one-line summary only (its module is not imported, and argparse still lists it and
    refuses a misspelt one), or every command in full with ``every``. The command also
    decides which robot plugin hooks are imported (a plugin's command, or run's plugin
    scenarios), so that one broken plugin stops only what needs it."""
    wanted = _command_of(argv)
    p = _Parser(
        prog="asaf-bdi", formatter_class=argparse.RawDescriptionHelpFormatter, epilog=EPILOG,
        description="A robot mind that predicts harm to its joints, feels synthetic pain and "
                    "acts on it: the Adaptive Self-Awareness Framework as a BDI agent with "
                    "declarative .plan files.")
    p.add_argument("--version", action="version", version=f"asaf-bdi {__version__}")
    p.add_argument("--plans", action="append", metavar="NAME=DIR", default=[],
                   help="a folder of plans to include from as include \"NAME:file.plan\" "
                        "(never out of it); also $ASAF_BDI_PLANS, NAME=DIR entries "
                        "separated by " + repr(os.pathsep))
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name, summary in SUMMARIES.items():
        if every or name == wanted:
            importlib.import_module(f"asaf_bdi.commands.{name}").add(sub)
        else:
            sub.add_parser(name, help=summary, add_help=False)
    _plugin_commands(sub, wanted)
    if wanted == "run":
        from .commands.run import add_plugin_scenarios
        add_plugin_scenarios(sub.choices["run"])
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


def _plan_roots(given: list) -> None:
    """The roots plans include from, named by --plans and $ASAF_BDI_PLANS: a bad one is a
    UserError, not a silent skip."""
    from .lang.loader import PLANS_ENV, RootError, add_root, parse_roots
    try:
        for name, folder in parse_roots(os.environ.get(PLANS_ENV, "")):
            add_root(name, folder)
        for entry in given:  # one root an option: a folder may hold os.pathsep
            name, eq, folder = entry.partition("=")
            if not eq or not folder:
                raise RootError(f"a plan root is NAME=DIR, not {entry!r}")
            add_root(name.strip(), folder)
    except RootError as err:
        raise UserError(f"{err} (--plans or ${PLANS_ENV})") from None


def main(argv=None) -> int:
    parser = build_parser(argv)
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    _stop_on_sigterm()
    try:
        _plan_roots(args.plans)
        return args.func(args)
    except KeyboardInterrupt:
        print("asaf-bdi: interrupted", file=sys.stderr)
        return 130
    except UserError as err:
        print(f"asaf-bdi: {err}", file=sys.stderr)
        return 1
    except BrokenPipeError:
        return 0
    except Exception as err:  # noqa: BLE001 - each kind below, the last line of defence
        return _failed(err, args)


def _raised(err, module: str, name: str) -> bool:
    """Whether ``err`` is a ``module.name``. A module that was never imported raised
    nothing, so the check imports none (a command's start pays only for what it used)."""
    loaded = sys.modules.get(module)
    return loaded is not None and isinstance(err, getattr(loaded, name))


def _failed(err: Exception, args) -> int:
    """What the user reads when a command fails, and its exit status."""
    if _raised(err, "asaf_bdi.lang.diagnostics", "PlanError"):
        from .lang.diagnostics import render_all
        print(render_all(err.diagnostics), file=sys.stderr)
        return 1
    if isinstance(err, OSError):  # a file or folder the command was pointed at
        where = f" {err.filename}" if err.filename else ""
        print(f"asaf-bdi: cannot use{where}: {err.strerror or err}", file=sys.stderr)
        return 1
    if _raised(err, "asaf_bdi.database", "DatabaseError"):
        _database_error(err)
        return 1
    if _raised(err, "sqlite3", "Error"):  # met by a command after the database opened
        from .database import explain
        _database_error(explain(getattr(args, "db", None) or "the database", err))
        return 1
    print(f"asaf-bdi: internal error: {type(err).__name__}: {err}. This is a bug in "
          f"asaf-bdi {__version__}; please report it with the command that caused it "
          f"(run it with ASAF_BDI_TRACEBACK=1 to see where it happened)", file=sys.stderr)
    if os.environ.get("ASAF_BDI_TRACEBACK"):
        raise err
    return INTERNAL_EXIT

if __name__ == "__main__":
    sys.exit(main())
