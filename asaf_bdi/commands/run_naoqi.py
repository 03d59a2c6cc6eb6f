"""``asaf-bdi run --robot-url URL``: the mind on the robot itself, reached over its own
middleware through its plugin's ``connect`` (the NAO's: NAOqi, a real one or ``asaf-bdi
sim serve``)."""

from __future__ import annotations

import json
import sys

from asaf_bdi.commands.common import (FailureReport, UserError, database, reading_json,
                                      robot, trace_file)
from asaf_bdi.lang.diagnostics import PlanError, render_all


# options of `asaf-bdi run` that a robot over NAOqi cannot take: the robot is the world
NOT_FOR_NAOQI = (("sensor", "--sensor"), ("data", "--data"), ("trial", "--trial"),
                 ("fault", "--fault"), ("fault_at", "--fault-at"), ("noise", "--noise"),
                 ("gui", "--gui"), ("settle", "--settle"), ("cdv", "--cdv"))


def run_naoqi(args) -> int:
    """The mind on a robot over its middleware (the plugin's ``connect``; the NAO's is
    NAOqi, robots/nao/naoqi.py: a real one, or `sim serve`), through the episode loop."""
    from asaf_bdi.asaf.config import ConfigError
    from asaf_bdi.plugins import episode
    from asaf_bdi.plugins.protocol import RobotError
    given = [flag for attr, flag in NOT_FOR_NAOQI if getattr(args, attr, None)]
    if args.scenario not in ("hand-push",):
        given.append("--scenario (the person at the robot decides what happens)")
    if given:
        raise UserError(f"{', '.join(given)} cannot be used with --robot-url")
    robot(args.robot)  # a clear error for a robot that is not installed or fails to load
    model = (args.model or "spd").replace("-", "_")
    joints = tuple(j.strip() for j in (args.joints or "").split(",") if j.strip())
    mind = episode.Mind(on=not args.no_mind, model=model, plan=args.plan_file or args.plan,
                        profile=args.profile or "protective",
                        predictor=args.predictor or "asaf")
    header: list = []  # said with the run's first words: a run refused on connect has none

    def say(text: str) -> None:
        if args.json:
            print(text, file=sys.stderr)
            return
        while header:
            print(header.pop())
        print(text)
    try:
        r = episode.robot(args.robot)
        given = {"duration_s": args.duration, "nao_model": args.nao_model,
                 "joints": joints or None,
                 # a run of a given length lasts it, past the end of sim serve's scenario
                 "until_done": False if args.duration is not None else None}
        env = r.connect(args.robot_url, args.seed, mind, args.period, say=say,
                        **{k: v for k, v in given.items() if v is not None})
        setup = r.describe(env, mind)
    except (ValueError, ConfigError) as err:
        raise UserError(str(err)) from None
    db = database(args)
    show = None
    if args.json:
        show = lambda rec: sys.stdout.write(json.dumps(reading_json(rec)) + "\n")  # noqa: E731
    failures = FailureReport()

    def on_record(rec):
        failures.add_record(rec)
        if show is not None:
            show(rec)
        while header:
            print(header.pop())
    def started(fraction: float) -> None:  # the robot answered: the run is under way
        while header:
            print(header.pop())
    if not args.json:
        what = ("no mind" if args.no_mind else
                f"profile {setup['profile']} ({setup['plan']}), model {model}")
        header.append(f"asaf-bdi run: {setup['robot']} at {args.robot_url}, {what}, sampling "
                      f"{env.period_s:g} s" + (f", for {args.duration:g} s" if args.duration
                                               else ""))
    try:
        with trace_file(args) as trace:
            out = episode.run(r, env, mind, db=db, on_record=on_record, keep=False,
                              on_cycle=trace, on_progress=started)
    except RobotError as err:
        raise UserError(str(err)) from None
    except (ValueError, ConfigError) as err:
        raise UserError(str(err)) from None
    except PlanError as err:
        print(render_all(err.diagnostics), file=sys.stderr)
        raise UserError(f"{args.plan_file or args.plan}: not run") from None
    finally:
        env.close()
    s = out.summary
    while header:
        print(header.pop())
    if args.json:
        sys.stdout.write(json.dumps({k: v for k, v in s.items() if k != "robot_status"})
                         + "\n")
        return failures.exit_status(args.strict)
    fmt = lambda v: "never" if v is None else f"{v:.2f} s"  # noqa: E731
    print(f"  {s['readings']} samples, median interval {s['interval_ms_median'] or 0:.2f} ms, "
          f"{s['late_samples']} late, {s['skipped_samples']} skipped, largest period error "
          f"{s['largest_period_error_ms']:.2f} ms; {s['outage_readings']} during link outages")
    if not args.no_mind:
        print(f"  the mind predicted danger at {fmt(s['first_warning_s'])}, decided Stop Now at "
              f"{fmt(s['stop_s'])}, the arm stiffened at {fmt(s['stiffened_s'])}; "
              f"{s['alerts']} alert(s), {s['special_readings']} special reading(s)")
    if s.get("entered_faulty_region") is not None:
        where = (f"ENTERED the faulty region at {s['faulty_region_entry_s']:.2f} s"
                 if s["entered_faulty_region"] else "stayed out of the faulty region")
        stale = (f" (as it said at t={s['robot_status_at_s']:.2f} s, before it stopped "
                 "answering)" if s.get("robot_gone_s") is not None else "")
        print(f"  the virtual NAO{stale}: peak elbow angle {s['peak_elbow_rad']:.4f} rad "
              f"(region from {s['faulty_region_low_rad']:g} rad): {where}")
    from asaf_bdi.commands.run import other_joint_line
    for joint, o in s.get("other_joints", {}).items():
        print("  " + other_joint_line(joint, o))
    if s.get("run_id"):
        print(f"  run {s['run_id']} stored in {db.path}")
    if s.get("recorded_trial"):
        print(f"  the samples are stored as trial {s['recorded_trial']}: asaf-bdi replay "
              f"{s['recorded_trial']} feeds them to the mind")
    return failures.exit_status(args.strict)
