"""``asaf-bdi report RUN``: a stored run's tables and plots."""

from __future__ import annotations

from pathlib import Path

from asaf_bdi.commands import SUMMARIES
from asaf_bdi.commands.common import UserError, database, db_options, results_dir


def add(sub) -> None:
    rep = sub.add_parser("report", help=SUMMARIES["report"])
    rep.add_argument("run", metavar="RUN", nargs="?", help="a run id, or last")
    rep.add_argument("--summary", action="store_true",
                     help="instead of a run: the mind's internal states at the end of each of "
                          "the thesis's 20 SPD trials, replayed (Tables 6.30-6.31)")
    rep.add_argument("--profile", default="thesis", choices=("thesis", "protective"),
                     help="with --summary: whose plans replay the trials (default thesis)")
    rep.add_argument("--out", metavar="DIR", help="where to write (default out/run-N, where "
                                                   "asaf-bdi run writes its own; "
                                                   "with --summary, nothing unless given)")
    db_options(rep)
    rep.set_defaults(func=run)


def run(args) -> int:
    from asaf_bdi.report import trial_summary, write_report
    if args.summary:
        if args.run is not None:
            raise UserError("give a RUN or --summary, not both")
        table = trial_summary(args.profile)
        text = table.markdown()
        print(text, end="")
        if args.out:
            out = Path(args.out)
            out.mkdir(parents=True, exist_ok=True)
            (out / "summary.md").write_text(text, encoding="utf-8")
            print(f"wrote {out / 'summary.md'}")
        return 0
    if args.run is None:
        raise UserError("give a RUN (a run id, or last), or --summary")
    db = database(args, store=False)
    run = db.run(args.run)
    if run is None:
        raise UserError(f"no run {args.run!r} in {db.path}; asaf-bdi runs lists those stored")
    if run["model"] == "none":
        raise UserError(f"run {run['id']} ran without the mind, so it has no mind to report: "
                        f"its readings are trial run-{run['id']}; asaf-bdi replay "
                        f"run-{run['id']} feeds them to the mind, and reports that run")
    out = Path(args.out) if args.out else results_dir(run["id"])
    files = write_report(db, run, out)
    for f in files:
        print(f"wrote {f}")
    return 0
