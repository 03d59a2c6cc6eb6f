"""``asaf-bdi report RUN``: a stored run's tables and plots."""

from __future__ import annotations

from pathlib import Path

from asaf_bdi.commands.common import UserError, database, db_options


def add(sub) -> None:
    rep = sub.add_parser("report", help="write a run's tables (Markdown, HTML) and plots (PNG)")
    rep.add_argument("run", metavar="RUN", help="a run id, or last")
    rep.add_argument("--out", metavar="DIR", help="where to write (default reports/run-N)")
    db_options(rep)
    rep.set_defaults(func=run)


def run(args) -> int:
    from asaf_bdi.report import write_report
    db = database(args, store=False)
    run = db.run(args.run)
    if run is None:
        raise UserError(f"no run {args.run!r} in {db.path}; replay a trial first")
    out = Path(args.out) if args.out else Path("reports") / f"run-{run['id']}"
    files = write_report(db, run, out)
    for f in files:
        print(f"wrote {f}")
    return 0
