"""What the commands share: the user's mistakes (UserError) and the exit statuses, the
report of unhandled failures, argument types, and the registry, robot and database the
commands open."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


class UserError(Exception):
    """A mistake the user can fix: printed without a traceback, exit status 1."""


STRICT_EXIT = 3  # --strict: the run had unhandled failures


INTERNAL_EXIT = 70  # an unexpected error: a bug in asaf-bdi (EX_SOFTWARE)


class FailureReport:
    """Unhandled failures on stderr: each distinct one once, with its file:line:col, the
    failed action and its error; repeats are counted and summarised at the end."""

    def __init__(self, stream=None):
        self._stream = stream  # None: sys.stderr as it is when printing (tests capture it)
        self.seen: dict = {}
        self.total = 0
        self.busy = 0  # readings whose cycles ran out with work left

    @property
    def stream(self):
        return self._stream or sys.stderr

    def add(self, failure: dict, who: str = "") -> None:
        self.total += 1
        key = (who, failure["error"], failure["message"], failure["action"], failure["at"])
        if key in self.seen:
            self.seen[key] += 1
            return
        self.seen[key] = 1
        where = failure["at"] or "<no location>"
        action = f"{failure['action']} failed: " if failure["action"] else ""
        agent = f" ({who})" if who else ""
        print(f"{where}: unhandled failure of {failure['goal']}{agent}: {action}"
              f"{failure['message']} [{failure['error']}]", file=self.stream)

    def add_records(self, records, who: str = "") -> None:
        for rec in records:
            self.add_record(rec, who)

    def add_record(self, rec: dict, who: str = "") -> None:
        """A reading record's failures, and whether its cycles ran out with work left."""
        for f in rec.get("failures", ()):
            self.add(f, who)
        left = rec.get("work_left")
        if left is not None:
            self.busy += 1
            if self.busy == 1:
                print(f"asaf-bdi: seq {rec['seq']}{f' ({who})' if who else ''}: the mind stopped "
                      f"after {left['cycles']} cycles with work left ({left['queued']} goals "
                      f"queued, {left['runnable']} intentions runnable, {left['events']} "
                      f"events): a plan keeps it busy", file=self.stream)

    def close(self) -> None:
        if self.busy > 1:
            print(f"asaf-bdi: ... and {self.busy - 1} more readings left work undone",
                  file=self.stream)
        for (who, kind, _, _, at), n in self.seen.items():
            if n > 1:
                print(f"{at or '<no location>'}: ... and {n - 1} more like it [{kind}]",
                      file=self.stream)

    def exit_status(self, strict: bool) -> int:
        self.close()
        return STRICT_EXIT if strict and self.total else 0


def _number_above(low: float, inclusive: bool, kind=float):
    """An argparse type: a number above ``low`` (or at least, with ``inclusive``)."""
    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a {'whole ' if kind is int else ''}"
                                             f"number") from None
        ok = value >= low if inclusive else value > low
        if kind is float and value != value or not ok:
            raise argparse.ArgumentTypeError(
                f"must be {'at least' if inclusive else 'above'} {low:g}, not {text}")
        return value
    return parse


POSITIVE = _number_above(0, False)


NON_NEGATIVE = _number_above(0, True)


COUNT = _number_above(1, True, int)


MAX_SEED = 2 ** 63 - 1  # a seed is stored with its run (SQLite INTEGER)


def SEED(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if not 0 <= value <= MAX_SEED:
        raise argparse.ArgumentTypeError(f"must be a whole number from 0 to {MAX_SEED}, "
                                         f"not {text}")
    return value


def registry(robots=None, bind=True):
    from asaf_bdi.plugins.discovery import PluginError, build_registry
    from asaf_bdi.plugins.manifest import ManifestError
    try:
        return build_registry(robots, bind=bind)
    except (PluginError, ManifestError) as err:
        raise UserError(str(err)) from None


def with_manifests(registry, manifests):
    from asaf_bdi.plugins.manifest import ManifestError, declare, load_manifest
    for path in manifests or ():
        try:
            declare(registry, load_manifest(Path(path)))
        except (ManifestError, ValueError) as err:
            raise UserError(str(err)) from None
    return registry


def registry_for_checking(robots=None, manifests=None):
    """What ``check``, ``lsp`` and ``actions`` check plans against: the robots' declared
    actions, percepts and pains (not bound: nothing runs), plus the manifests'."""
    return with_manifests(registry(robots or None, bind=False), manifests)


def robot(name: str):
    """The robot plugin named ``name`` (imported now, by itself), or a UserError."""
    from asaf_bdi.plugins.discovery import PluginError, load
    try:
        return load(name)
    except PluginError as err:
        raise UserError(str(err)) from None


def progress_bar(stream=sys.stderr):
    """A one-line progress bar for a terminal: called with the fraction done."""
    shown = [-1]

    def show(frac: float) -> None:
        pct = int(frac * 100)
        if pct != shown[0]:
            shown[0] = pct
            stream.write(f"\r  [{'#' * (pct // 4):25}] {pct:3d}%" + ("\n" if pct >= 100 else ""))
            stream.flush()
    return show


# Every command writes its files under one folder, relative to where it is run: a stored
# run's in out/run-N (asaf-bdi run, and asaf-bdi report N), a run with --no-db in
# out/SCENARIO-seedS, test's smallest examples in out/test, a benchmark's in out/NAME.
RESULTS = Path("out")


def results_dir(run_id: int) -> Path:
    """Where a stored run's files go: out/run-N."""
    return RESULTS / f"run-{run_id}"


def trace_file(args):
    """``--trace FILE``: a context manager giving the sink that writes every reasoning
    cycle's trace record to FILE as JSON lines (the schema asaf-bdi.trace/1), or None
    without the option. A FILE that cannot be written is a UserError."""
    from contextlib import contextmanager, nullcontext

    from asaf_bdi.trace_writer import json_lines
    path = getattr(args, "trace", None)
    if path is None:
        return nullcontext()

    @contextmanager
    def sink():
        try:
            stream = open(path, "w", encoding="utf-8")
        except OSError as err:
            raise UserError(f"--trace {path}: cannot write: {err.strerror or err}") from None
        with stream, json_lines(stream) as write:
            yield write
    return sink()


def database(args, store: bool = True):
    """The command's database, or None with --no-db. ``store``: the command will store
    runs, so the writer process starts now, while the command sets up."""
    from asaf_bdi.database import Database
    if getattr(args, "no_db", False):
        return None
    return Database(Path(args.db) if args.db else None, writer=store)  # cli says what failed


def readable_database(args):
    """The command's database to read from when it stores nothing (--no-db): the file if
    there is one, opened without a writer; None when there is none (nothing is made)."""
    from asaf_bdi.database import Database, default_path
    path = Path(args.db) if args.db else default_path()
    if not path.is_file():
        return None
    return Database(path, writer=False)


def self_thresholds(args, robot_name: str, db=None) -> dict:
    """``--thresholds self``: the robot's own faulty regions, as ``asaf-bdi calibrate``
    stored them (episode.Mind.regions), read from the command's database (also with
    --no-db, which only stores nothing)."""
    from asaf_bdi.calibrate import load, regions_of
    from asaf_bdi.database import Database
    if db is None:
        if args.db and not Path(args.db).is_file():
            raise UserError(f"--thresholds self: there is no database {args.db}; run "
                            f"`asaf-bdi calibrate --robot {robot_name} --db {args.db}` first")
        db = Database(Path(args.db) if args.db else None, writer=False)
    found = load(db, robot_name)
    if found is None:
        raise UserError(f"--thresholds self: {db.path} holds no faulty regions the "
                        f"{robot_name} robot found itself; run `asaf-bdi calibrate --robot "
                        f"{robot_name}` first")
    return regions_of(found)


def thresholds_option(p) -> None:
    p.add_argument("--thresholds", choices=["expert", "self"], default="expert",
                   help="the faulty regions: the expert's (default: the robot's manifest "
                        "and the plan), or self: those `asaf-bdi calibrate` found")


def db_options(p) -> None:
    p.add_argument("--db", metavar="PATH", help="the database file (default: $ASAF_BDI_DB, "
                   "else the platform's data folder)")


READING_KEYS = ("seq", "joint", "time", "value", "belief", "predictions", "warning", "interval",
                "mind_state", "cdv", "region", "pain", "actions", "alerts", "stop_now",
                "pain_matrix", "exteroceptive", "proprioceptive", "special", "diagnosis",
                "completed", "failures", "reach", "work_left", "gap", "reassessment",
                "change")


def reading_json(rec: dict) -> dict:
    """A reading's record as ``asaf-bdi replay --json`` prints it (schema: reading)."""
    import math
    out = {k: rec[k] for k in READING_KEYS if k in rec}
    if isinstance(out["value"], float) and not math.isfinite(out["value"]):
        out["value"] = None
    return out


def parallel_options(p) -> None:
    """--workers and --ray: where a benchmark's or a sweep's episodes run."""
    p.add_argument("--workers", type=COUNT, default=1, metavar="N",
                   help="run the episodes in N local processes (default 1: in this one); "
                        "the results are the same")
    p.add_argument("--ray", nargs="?", const="", metavar="ADDRESS",
                   help="run the episodes as Ray tasks on the cluster at ADDRESS, or on a "
                        "local Ray when no address is given (pip install -e '.[cluster]'; "
                        "docs/scaling.md)")


def open_runner(args):
    """The runner --workers and --ray ask for (asaf_bdi.parallel), as a context manager."""
    from asaf_bdi.parallel import RunnerError, runner
    try:
        return runner(args.workers, args.ray)
    except RunnerError as err:
        raise UserError(str(err)) from None
