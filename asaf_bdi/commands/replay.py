"""``asaf-bdi replay SOURCE``: recorded readings through the Robot Mind."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from asaf_bdi.asaf.actions import reassessment_text
from asaf_bdi.commands import SUMMARIES
from asaf_bdi.commands.common import (STRICT_EXIT, SEED, FailureReport, UserError, database,
                                      db_options, readable_database, reading_json)


def add(sub) -> None:
    rp = sub.add_parser(
        "replay", help=SUMMARIES["replay"],
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description="The offline scenario: each reading goes through pattern data acquisition, "
        "prediction and pain activation (SPD or Pain Matrix), and the model's plan responds. "
        "Stops after the reading that decides Stop Now, unless --no-halt. The run is stored in "
        "the database for `asaf-bdi report`.",
        epilog="examples:\n  asaf-bdi replay online-push-1\n"
               "  asaf-bdi replay pm-push-up --model pain-matrix --json\n"
               "  asaf-bdi replay empathy-spd-up --exteroceptive\n"
               "  asaf-bdi replay my_trial.csv --joint RElbowRoll --predictor kalman\n"
               "A CSV needs the columns seq,time_s,value_rad; an empty time_s means 0.52 s after "
               "the reading before.")
    rp.add_argument("source", metavar="TRIAL_ID|run:N|FILE.csv",
                    help="a trial (`asaf-bdi trials`: the thesis's and those recorded with "
                         "`run --no-mind`), the readings of stored run N, or a CSV")
    rp.add_argument("--model", choices=["spd", "pain-matrix"],
                    help="the pain model (default: the trial's, else spd)")
    rp.add_argument("--plan", metavar="FILE.plan",
                    help="the response plan (default: the shipped plan of the model)")
    rp.add_argument("--joint", metavar="NAME", help="the joint the readings come from")
    rp.add_argument("--plan-of", metavar="RUN",
                    help="rerun with the plans stored run RUN ran with (its plan library)")
    rp.add_argument("--exteroceptive", action="store_true",
                    help="the readings are what a camera projected of another robot (empathy)")
    rp.add_argument("--predictor", default="asaf", choices=["asaf", "velocity", "kalman"])
    rp.add_argument("--booster", metavar="VALUE",
                    help="Pain Matrix: the Booster instead of the plan's, a number, "
                         "predicted_advance or attended")
    rp.add_argument("--seed", type=SEED, default=0, help="seeds the initial CDV and the plans")
    rp.add_argument("--profile", default="thesis", choices=["thesis", "protective"],
                    help="thesis (default): the thesis's plans, to reproduce its trials; "
                         "protective: the AND-OR reflex and paced alerts")
    rp.add_argument("--strict", action="store_true",
                    help=f"exit {STRICT_EXIT} when an intention failed unhandled")
    rp.add_argument("--cdv", type=int, help="preset the initial consciousness direction value")
    rp.add_argument("--json", action="store_true",
                    help="one JSON object per reading, then a summary object")
    rp.add_argument("--no-halt", action="store_true", help="go on after Stop Now")
    db_options(rp)
    rp.add_argument("--no-db", action="store_true", help="store nothing")
    rp.set_defaults(func=run)


def _fmt_reading(rec: dict) -> str:
    preds = " ".join(f"{p['value']:+.5f}" for p in rec["predictions"]) or "-"
    pain = ", ".join(f"{p['class']} {p['code']} {p['level']}" for p in rec["pain"]) or "-"
    acts = ", ".join(a["name"] for a in rec["actions"]) or "-"
    value = "special" if rec["belief"] == "special" else f"{rec['value']:+.5f}"
    return (f"{rec['seq']:>4} {value:>9}  {preds:47} {rec['warning']:12} {pain:22} "
            f"{rec['mind_state']:13} {rec['cdv'] or '-':>4}/{rec['region'] or '-'}  {acts}")


def run(args) -> int:
    from asaf_bdi.asaf.config import ConfigError
    from asaf_bdi.api import replay
    from asaf_bdi.plugins.replay_episode import ReplayInputError
    db = database(args)
    # --no-db stores nothing; the trials and runs it may replay are still read from there
    reads = readable_database(args) if db is None else None
    model = args.model.replace("-", "_") if args.model else None
    out = sys.stdout
    if args.json:
        show = lambda rec: out.write(json.dumps(reading_json(rec)) + "\n")  # noqa: E731
    else:
        header = [f"{'seq':>4} {'value':>9}  {'predictions':47} {'warning':12} {'pain':22} "
                  f"{'mind state':13} {'cdv/region':>6}  actions"]

        def show(rec):  # the header comes with the first reading, not before an error
            while header:
                print(header.pop(0))
            if rec.get("gap"):
                print(f"{'':>4} ({rec['gap']['missing']} reading(s) missing: a dropout)")
            print(_fmt_reading(rec))
            for note in rec.get("reassessment", ()):
                print(f"{'':>4} ({reassessment_text(note)})")
    failures = FailureReport()

    def on_record(rec):
        failures.add_record(rec)
        show(rec)
    def on_start(res):
        if not args.json:
            header.insert(0, f"asaf-bdi replay: {res.source.name}, model {res.model}, profile "
                             f"{res.profile} ({res.plan}), seed {args.seed}")
    plan = args.plan
    if args.plan_of is not None:
        from asaf_bdi.plugins.replay_episode import plan_of
        if args.plan:
            raise UserError("--plan and --plan-of name two plans; give one")
        if db is None:
            raise UserError("--plan-of reads the stored run's plans from the database "
                            "(not --no-db)")
        import tempfile
        keep = tempfile.TemporaryDirectory(prefix="asaf-plan-of-")
        try:
            plan = plan_of(args.plan_of, db, Path(keep.name))
        except ReplayInputError as err:
            raise UserError(str(err)) from None
    try:
        result = replay(args.source, model=model, plan=plan, joint=args.joint,
                        exteroceptive=args.exteroceptive, predictor=args.predictor,
                        booster=args.booster, profile=args.profile,
                        seed=args.seed, cdv=args.cdv, halt=not args.no_halt, db=db,
                        source_db=reads,
                        on_record=on_record, on_start=on_start, keep_records=False)
    except (ReplayInputError, ConfigError, ValueError) as err:
        raise UserError(str(err)) from None
    s = result.summary
    if args.json:
        keys = ("source", "model", "profile", "plan", "seed", "readings", "stop_seq",
                "unhandled_failures", "run_id")
        out.write(json.dumps({"summary": {k: s[k] for k in keys}}) + "\n")
        return failures.exit_status(args.strict)
    if s["stop_seq"] is not None:
        stop = result.at(s["stop_seq"])
        print(f"Stop Now at seq {stop['seq']} ({stop['warning'].replace('_', ' ')}): "
              f"{', '.join(a['name'] for a in stop['actions'])}")
    else:
        print(f"no Stop Now in {s['readings']} reading(s)")
    if s["run_id"] is not None:
        print(f"run {s['run_id']} stored in {db.path}; tables and plots: "
              f"asaf-bdi report {s['run_id']}")
    if failures.total:
        print(f"{failures.total} unhandled failure(s), listed on stderr")
    return failures.exit_status(args.strict)
