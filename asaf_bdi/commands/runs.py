"""``asaf-bdi runs``: the stored runs, filtered, and deleted."""

from __future__ import annotations

import json
import time

from asaf_bdi.commands import SUMMARIES
from asaf_bdi.commands.common import COUNT, UserError, database, db_options, results_dir


def add(sub) -> None:
    r = sub.add_parser("runs", help=SUMMARIES["runs"],
                       description="The runs the database holds, newest first: what ran, "
                                   "on what, and where its files are. Each filter narrows "
                                   "the list; --delete removes runs with all they stored.")
    r.add_argument("--profile", help="only runs of this profile (thesis, protective)")
    r.add_argument("--model", choices=("spd", "pain-matrix", "pain_matrix", "none"),
                   help="only runs of this pain model (none: runs without the mind)")
    r.add_argument("--scenario", metavar="TEXT",
                   help="only runs whose source contains TEXT: a trial (online-push-1), a "
                        "scenario (hand-push), a CSV's name")
    r.add_argument("--status", choices=("running", "completed", "halted", "interrupted"),
                   help="only runs in this state (halted: stopped at Stop Now; interrupted: "
                        "the process ended mid-run)")
    r.add_argument("--limit", type=COUNT, metavar="N", help="at most N runs")
    r.add_argument("--delete", nargs="+", metavar="RUN",
                   help="delete these runs (ids) and what they stored; their files under "
                        "out/ are left")
    r.add_argument("--json", action="store_true", help="one JSON object a run")
    db_options(r)
    r.set_defaults(func=run)


def run(args) -> int:
    db = database(args, store=False)
    if args.delete:
        ids = []
        for ref in args.delete:
            try:
                ids.append(int(ref))
            except ValueError:
                raise UserError(f"--delete takes run ids (numbers), not {ref!r}") from None
        from asaf_bdi.database import DatabaseError
        try:
            gone = db.delete_runs(ids)
        except DatabaseError as err:
            raise UserError(str(err)) from None
        missing = sorted(set(ids) - set(gone))
        for rid in gone:
            print(f"deleted run {rid} from {db.path}")
        if missing:
            raise UserError(f"no run {', '.join(map(str, missing))} in {db.path}; "
                            f"asaf-bdi runs lists those stored")
        return 0
    runs = db.runs(profile=args.profile, model=args.model, source=args.scenario,
                   status=args.status, limit=args.limit)
    if args.json:
        for r in runs:
            print(json.dumps(_row(r)))
        return 0
    if not runs:
        print(f"no stored runs in {db.path}" + (" match" if _filtered(args) else "") +
              "; asaf-bdi run or asaf-bdi replay stores one")
        return 0
    print(f"{'run':>5}  {'started':16}  {'status':11} {'source':18} {'profile':10} "
          f"{'model':11} {'readings':>8} {'stop':>5}  files")
    for r in runs:
        row = _row(r)
        print(f"{row['id']:>5}  {row['started']:16}  {row['status']:11} "
              f"{row['source'][:18]:18} {row['profile'] or '-':10} {row['model']:11} "
              f"{row['readings']:>8} {'-' if row['stop_seq'] is None else row['stop_seq']:>5}"
              f"  {row['files'] or '-'}")
    print(f"{len(runs)} run(s) in {db.path}; asaf-bdi report RUN writes one's tables and "
          f"plots")
    return 0


def _filtered(args) -> bool:
    return any(v is not None for v in (args.profile, args.model, args.scenario, args.status))


def _row(r: dict) -> dict:
    from pathlib import Path
    files = results_dir(r["id"])
    return {"id": r["id"], "started": time.strftime("%Y-%m-%d %H:%M",
                                                    time.localtime(r["started"])),
            "status": r["status"], "source": r["source"], "trial": r["trial_id"],
            "profile": r.get("profile"), "model": r["model"], "plan": Path(r["plan"]).name
            if r["plan"] else None, "seed": r["seed"], "readings": r["readings"],
            "stop_seq": r["stop_seq"],
            "files": str(files) if files.is_dir() else None}
