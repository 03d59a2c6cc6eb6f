"""``asaf-bdi calibrate``: the robot finds its own faulty regions (asaf_bdi/calibrate.py)."""

from __future__ import annotations

import json

from asaf_bdi.commands import SUMMARIES
from asaf_bdi.commands.common import POSITIVE, SEED, UserError, database, db_options, robot


def add(sub) -> None:
    c = sub.add_parser(
        "calibrate", help=SUMMARIES["calibrate"],
        description="The robot moves each joint slowly past both ends of its range (in its "
        "simulator) and reads its faulty regions from where the joint stops following its "
        "motor: low where it begins to resist, medium at the limit it reaches, high as far "
        "past it. The regions are stored in the database with their provenance; "
        "`asaf-bdi run --thresholds self` and `asaf-bdi bench safety --thresholds self` "
        "use them.",
        epilog="examples:\n  asaf-bdi calibrate\n  asaf-bdi calibrate --robot nao --joint "
               "RShoulderPitch --json")
    c.add_argument("--robot", default="nao", metavar="NAME",
                   help="the robot plugin (default nao)")
    c.add_argument("--joint", action="append", metavar="NAME",
                   help="a joint to calibrate (repeatable; default: the joints the robot "
                        "gives an expert faulty region)")
    c.add_argument("--speed", type=POSITIVE, default=None, metavar="RAD/S",
                   help="the sweep's speed (default 0.1 rad/s)")
    c.add_argument("--seed", type=SEED, default=0, help="the sweep's seed")
    c.add_argument("--json", action="store_true", help="the calibration as one JSON object")
    db_options(c)
    c.add_argument("--no-db", action="store_true", help="store nothing: print the regions")
    c.set_defaults(func=run)


def run(args) -> int:
    from asaf_bdi.calibrate import SWEEP_SPEED_RAD_S, CalibrationError, calibrate, stored_name
    from asaf_bdi.plugins.manifest import faulty_region
    from asaf_bdi.predefined import load_rows
    robot(args.robot)  # an unknown robot is said before anything moves
    db = database(args, store=False)
    try:
        result = calibrate(args.robot, args.joint, seed=args.seed,
                           speed_rad_s=args.speed or SWEEP_SPEED_RAD_S)
    except (CalibrationError, ValueError) as err:
        raise UserError(str(err)) from None
    if db is not None:
        result["id"] = db.store_calibration(stored_name(args.robot), result)
    if args.json:
        print(json.dumps(result))
        return 0
    from asaf_bdi.plugins import episode
    manifest = episode.robot(args.robot).manifest
    print(f"asaf-bdi calibrate: {args.robot}, sweeps at {result['provenance']['speed_rad_s']:g}"
          f" rad/s past each end of the range")
    print(f"{'joint':16} {'side':9} {'low':>9} {'medium':>9} {'high':>9}   expert (low, medium, "
          f"high)")
    shipped = {(j, side): (abs(lo), abs(me), abs(hi)) for _, j, side, lo, me, hi
               in load_rows()["faulty_regions"]}  # the shipped thesis plans' (Table 6.66)
    for joint, found in result["regions"].items():
        expert = faulty_region(manifest, joint)
        for r in found:
            th = getattr(expert, r["side"], None) if expert is not None else None
            th = (th.low, th.medium, th.high) if th is not None else \
                shipped.get((joint, r["side"]))
            theirs = ", ".join(f"{v:g}" for v in th) if th is not None else "none"
            print(f"{joint:16} {r['side']:9} {r['low']:+9.4f} {r['medium']:+9.4f} "
                  f"{r['high']:+9.4f}   {theirs}")
    for s in result["skipped"]:
        print(f"{s['joint']:16} {s['end']} end: no region: {s['why']}")
    if db is not None:
        print(f"stored as calibration {result['id']} in {db.path}; use it with "
              f"asaf-bdi run --thresholds self")
    return 0
