"""``asaf-bdi run``: the Robot Mind on the simulated NAO (or a NAO over NAOqi), or a
plan on recorded readings (the replay sensor)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from asaf_bdi.commands import SUMMARIES
from asaf_bdi.commands.common import (COUNT, NON_NEGATIVE, POSITIVE, SEED, STRICT_EXIT,
                                      FailureReport, UserError, database, db_options,
                                      progress_bar, reading_json, registry, robot,
                                      self_thresholds, thresholds_option, trace_file,
                                      RESULTS)
from asaf_bdi.lang.diagnostics import PlanError, render_all


def add(sub) -> None:
    r = sub.add_parser(
        "run", help=SUMMARIES["run"],
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description="The online scenario: a person pushes the NAO's hand in PyBullet "
        "(headless) while the Robot Mind watches the elbow's sensor and responds through its "
        "plan: it warns, constrains itself and stiffens the arm before the elbow enters its "
        "faulty region. Prints a summary, stores the run and writes a report with plots into "
        "--out. With --sensor replay, runs PLAN on recorded readings instead.",
        epilog="examples:\n  asaf-bdi run                              the hand push, defaults\n"
               "  asaf-bdi run --no-mind                    the same push with no mind\n"
               "  asaf-bdi run --period 0.01 --seed 7 --json\n"
               "  asaf-bdi run --scenario rest --noise 0.002\n"
               "  asaf-bdi run plans/examples/elbow_guard.plan --sensor replay "
               "--data plans/examples/online-push-1.csv")
    r.add_argument("plan", metavar="PLAN", nargs="?",
                   help="the response plan (default: the shipped plan of --model)")
    r.add_argument("--robot", default="nao", metavar="NAME",
                   help="the robot plugin whose simulated scenario runs (default nao; panda: "
                        "the Franka Panda)")
    r.add_argument("--scenario", default="hand-push",
                   help="hand-push: a push towards the faulty region (default); benign-push: "
                        "one that stops well inside the safe range; rest: nobody touches it "
                        "(the robot's manifest lists its scenarios); a robot plugin's own "
                        "scenario, with its options below (the NAO's: empathy)")
    r.add_argument("--profile", choices=["protective", "thesis"],
                   help="protective (default): the AND-OR reflex and paced alerts at NAO's "
                        "10 ms sensing; thesis: the thesis's plans at its 0.52 s sampling")
    r.add_argument("--plan", dest="plan_file", metavar="FILE.plan", help="same as PLAN")
    r.add_argument("--model", choices=["spd", "pain-matrix"], help="the pain model (default spd)")
    r.add_argument("--predictor", choices=["asaf", "velocity", "kalman"],
                   help="default asaf (a robot's own scenario may choose another)")
    r.add_argument("--booster", metavar="VALUE",
                   help="Pain Matrix: the Booster, a number, predicted_advance or attended "
                        "(default: the plan's)")
    r.add_argument("--seed", type=SEED, default=0, help="seeds the push, the sensor noise, the mind")
    r.add_argument("--cdv", type=int, metavar="N",
                   help="the initial consciousness direction value (default: seeded "
                        "random; a robot's own scenario may start from the thesis's)")
    r.add_argument("--period", type=POSITIVE, metavar="S",
                   help="sensing period in seconds (default: 0.01, NAO's DCM; the thesis "
                        "profile's 0.52)")
    r.add_argument("--noise", type=NON_NEGATIVE, metavar="RAD", help="sensor noise (default 0)")
    r.add_argument("--fault", choices=["nan", "stuck", "spike", "blip", "dropout", "noise"],
                   help="corrupt the elbow sensor from --fault-at on (docs/nao.md, Faults)")
    r.add_argument("--fault-at", type=NON_NEGATIVE, metavar="S",
                   help="when the fault starts, simulated seconds (default 1.5)")
    r.add_argument("--link-fault", choices=["freeze", "drop", "reboot"],
                   help="break the link between the mind and the robot from --link-fault-at "
                        "for --link-fault-for seconds, as over NAOqi (docs/nao.md, Link faults)")
    r.add_argument("--link-fault-at", type=NON_NEGATIVE, metavar="S",
                   help="when the link fails, simulated seconds (default 1.3)")
    r.add_argument("--link-fault-for", type=POSITIVE, metavar="S",
                   help="how long the robot does not answer, seconds (default 1.0)")
    r.add_argument("--strict", action="store_true",
                   help=f"exit {STRICT_EXIT} when an intention failed unhandled")
    r.add_argument("--robot-url", metavar="tcp://HOST:9559",
                   help="run the mind on a NAO over NAOqi: a real robot, or `asaf-bdi sim "
                        "serve` (docs/naoqi.md)")
    r.add_argument("--duration", type=POSITIVE, metavar="S",
                   help="with --robot-url: stop after S seconds, however long the virtual "
                        "NAO's scenario lasts (default: when that scenario ends, when the "
                        "robot has not answered for 10 s, or Ctrl-C)")
    r.add_argument("--joints", metavar="NAME,NAME",
                   help="the joints the mind monitors, each with its own encoder (default "
                        "RElbowRoll; e.g. RElbowRoll,RShoulderPitch)")
    r.add_argument("--settle", type=NON_NEGATIVE, metavar="S",
                   help="how long the run goes on after the person lets go (default 0.5 s)")
    thresholds_option(r)
    r.add_argument("--nao-model", choices=["v3.2", "v3.3"], help="the arm (default v3.2)")
    r.add_argument("--gui", action="store_true", help="open PyBullet's window")
    r.add_argument("--no-mind", action="store_true", help="the control: the push with no mind")
    r.add_argument("--json", action="store_true",
                   help="JSON lines on stdout: on a robot (simulated or over NAOqi), one "
                        "record per reading the mind perceived, then the summary object; "
                        "with --sensor replay, one trace record per reasoning cycle, then "
                        '{"summary": ...}')
    r.add_argument("--trace", metavar="FILE",
                   help="write every reasoning cycle's trace record (every mind's) to FILE "
                        "as JSON lines, in any run; the schema is asaf-bdi.trace/1")
    r.add_argument("--out", metavar="DIR", help="where the report goes (default out/)")
    db_options(r)
    r.add_argument("--no-db", action="store_true", help="store nothing")
    r.add_argument("--sensor", choices=["replay"], help="run PLAN on recorded readings")
    r.add_argument("--data", metavar="FILE.csv",
                   help="readings for the replay sensor: columns seq,time_s,value_rad")
    r.add_argument("--trial", metavar="ID", help="the trial to replay from a multi-trial CSV")
    r.add_argument("--joint", metavar="NAME", help="joint name for replayed readings")
    r.add_argument("--max-cycles", type=COUNT, default=10_000, metavar="N",
                   help="replay sensor: cycles allowed per reading (default 10000)")
    r.set_defaults(func=run)


PLUGIN_SCENARIOS: dict = {}  # name -> a robot plugin's own scenario of `run` (its hook)


def add_plugin_scenarios(parser) -> None:
    """The robot plugins' own scenarios of ``run`` (entry points, docs/plugins.md), each
    with its options in a group of its own; one that fails to load is said and skipped."""
    from asaf_bdi.plugins.discovery import SCENARIOS_GROUP, PluginError, hooks, load_hook, warn
    for name in sorted(hooks(SCENARIOS_GROUP)):
        try:
            hook = load_hook(SCENARIOS_GROUP, name, ("robot", "help", "add_options", "run"))
        except PluginError as err:
            warn(err)
            continue
        hook.add_options(parser.add_argument_group(f"--scenario {name} (the {hook.robot} "
                                                   f"robot's): {hook.help}"))
        PLUGIN_SCENARIOS[name] = hook


def run(args) -> int:
    if args.trace and not Path(args.trace).resolve().parent.is_dir():  # said before the run
        raise UserError(f"--trace {args.trace}: cannot write: no folder "
                        f"{Path(args.trace).resolve().parent}")
    hook = PLUGIN_SCENARIOS.get(args.scenario)
    if hook is not None:
        if args.robot != hook.robot:
            raise UserError(f"the {args.scenario} scenario is the {hook.robot} robot's: it "
                            f"needs --robot {hook.robot}")
        return hook.run(args)
    if args.robot_url:
        from asaf_bdi.commands.run_naoqi import run_naoqi
        return run_naoqi(args)
    if args.sensor == "replay" or args.data:
        return _run_replay_sensor(args)
    return _run_scenario(args)


def other_joint_line(joint: str, o: dict) -> str:
    """A summary's line for another monitored joint, from the mind's readings of it."""
    span = ("no readings" if o["least_rad"] is None else
            f"from {o['least_rad']:.4f} to {o['greatest_rad']:.4f} rad")
    warned = ("the mind saw no danger" if o["first_warning_s"] is None else
              f"the mind first warned at {o['first_warning_s']:.2f} s")
    region = ("stayed out of its faulty region" if not o["in_region_readings"] else
              f"{o['in_region_readings']} reading(s) in its faulty region, from "
              f"{o['in_region_from_s']:.2f} s")
    return f"{joint} (also monitored): {o['readings']} readings, {span}; {warned}; {region}"


def _run_replay_sensor(args) -> int:
    """A plan on recorded readings (the replay sensor): the interpreter on its own."""
    from asaf_bdi import api
    from asaf_bdi.plugins import replay
    plan_arg = args.plan_file or args.plan
    if not plan_arg:
        raise UserError("the replay sensor needs a plan: asaf-bdi run PLAN --sensor replay "
                        "--data FILE.csv")
    reg = registry(["replay"])
    plan = Path(plan_arg)
    prog = api.check(plan, registry=reg)
    if prog.diagnostics:
        print(render_all(prog.diagnostics), file=sys.stderr)
    if not prog.ok:
        raise UserError(f"{plan}: not run: {len(prog.errors)} error(s)")
    data = Path(args.data) if args.data else replay.default_data()
    try:
        readings = replay.CsvReadings(data, trial=args.trial, joint=args.joint)  # streamed
    except replay.ReplayError as err:
        raise UserError(str(err)) from None

    out = sys.stdout
    from contextlib import nullcontext

    from asaf_bdi.trace_writer import json_lines
    # --json: each cycle's record a JSON line, formatted and written by a helper process
    # where the platform allows it (asaf_bdi/trace_writer.py); every line is written
    # before the summary, and before an error or Ctrl-C is reported
    with trace_file(args) if args.trace else json_lines(out) if args.json else \
            nullcontext() as trace:
        agent = api.agent(prog, seed=args.seed, name=plan.stem, registry=reg, trace=trace)
        if not args.json:
            agent.on_output = lambda e: print(f"  t={e['time']:.2f}s  {e['kind']} "
                                              f"[{e.get('level', '')}] {e['text']}")
            print(f"asaf-bdi run: {plan} on {len(readings)} reading(s) from {data}, "
                  f"seed {args.seed}")
        failures = FailureReport()
        agent.on_unhandled = failures.add
        cycles = replay.feed(agent, readings, max_cycles=args.max_cycles)
    summary = {"plan": str(plan), "data": str(data), "seed": args.seed, "readings": len(readings),
               "cycles": cycles, "intentions": agent._next_intention,
               "outputs": agent.outputs, "unhandled_failures": agent.unhandled_failures,
               "outputs_total": agent.outputs.total,
               "unhandled_failures_total": agent.unhandled_failures.total, "idle": agent.idle}
    if args.json:
        out.write(json.dumps({"summary": summary}) + "\n")
    else:
        print(f"done: {cycles} cycle(s), {agent._next_intention} intention(s), "
              f"{agent.outputs.total} output(s), {agent.unhandled_failures.total} unhandled "
              f"failure(s)")
        for name, kept in (("outputs", agent.outputs),
                           ("unhandled failures", agent.unhandled_failures)):
            if kept.dropped:
                print(f"  the summary keeps the last {len(kept)} {name} of {kept.total}",
                      file=sys.stderr)
        if not agent.idle:
            print(f"  stopped with work left: a reading took more than {args.max_cycles} cycles",
                  file=sys.stderr)
    return failures.exit_status(args.strict)


SUMMARY_KEYS = ("robot", "joint", "scenario", "seed", "model", "mind", "profile", "plan", "predictor", "nao_model",
                "sampling_s", "entered_faulty_region", "faulty_region_entry_s",
                "first_warning_s", "stop_s", "stiffened_s", "stiffen_error", "peak_elbow_rad",
                "alerts", "alerts_by_level", "unhandled_failures", "fault", "fault_at_s",
                "link_fault", "stiffen_failures",
                "special_readings", "smp", "real_time_factor", "other_joints")


def _world_options(args) -> dict:
    """The robot's own options (protocol: environment(**options)), only those given, so
    that a robot refuses by name one it does not take."""
    given = {"noise_std": args.noise, "nao_model": args.nao_model, "fault": args.fault,
             "fault_at_s": args.fault_at, "link_fault": args.link_fault,
             "link_fault_at_s": args.link_fault_at, "link_fault_s": args.link_fault_for,
             "settle_s": args.settle}
    out = {k: v for k, v in given.items() if v is not None}
    if args.joints:
        out["joints"] = tuple(j.strip() for j in args.joints.split(",") if j.strip())
    if args.gui:
        out["gui"] = True
    return out


def _run_scenario(args) -> int:
    from asaf_bdi.asaf.config import ConfigError
    from asaf_bdi.plugins import episode
    plugin = robot(args.robot)
    db = database(args)  # without the mind, the readings are stored as a trial
    out = sys.stdout
    model = (args.model or "spd").replace("-", "_")
    predictor = args.predictor or "asaf"
    show = None
    if args.json:
        show = lambda rec: out.write(json.dumps(reading_json(rec)) + "\n")  # noqa: E731
    progress = progress_bar() if not args.json and sys.stderr.isatty() else None
    if args.fault_at is not None and args.fault is None:
        raise UserError("--fault-at needs --fault")
    if (args.link_fault_at is not None or args.link_fault_for is not None) and \
            args.link_fault is None:
        raise UserError("--link-fault-at and --link-fault-for need --link-fault")
    out_dir = Path(args.out) if args.out else RESULTS
    options = dict(mind=not args.no_mind, model=model, plan=args.plan_file or args.plan,
                   profile=args.profile or "protective", predictor=predictor,
                   period_s=args.period, cdv=args.cdv, booster=args.booster,
                   speech_dir=out_dir / "speech", **_world_options(args))
    if args.thresholds == "self" and not args.no_mind:
        options["regions"] = self_thresholds(args, args.robot, db)
    try:
        bot, env, mind, setup = episode.prepare(args.robot, args.scenario, args.seed, **options)
    except (ValueError, ConfigError) as err:
        raise UserError(str(err)) from None
    if mind.on and mind.plan:  # a plan that cannot run is refused before the run starts
        try:
            episode.preflight(bot, env, mind)
        except PlanError as err:
            env.close()
            print(render_all(err.diagnostics), file=sys.stderr)
            raise UserError(f"{args.plan_file or args.plan}: not run: "
                            f"{len(err.diagnostics)} error(s)") from None
        except ConfigError as err:
            env.close()
            raise UserError(f"{args.plan_file or args.plan}: not run: {err}") from None
    if not args.json:
        said = ("no mind (control)" if args.no_mind else
                f"profile {setup['profile']} ({setup['plan']}), model {model}, "
                f"predictor {predictor}")
        fault = (f", fault {args.fault} at {setup['fault_at_s']:g} s" if args.fault else "")
        if setup.get("link_fault"):
            lf = setup["link_fault"]
            fault += (f", link fault {lf['kind']} at {lf['at_s']:g} s for "
                      f"{lf['duration_s']:g} s")
        joints = (f", joints {', '.join(setup['joints'])}" if len(setup["joints"]) > 1 else "")
        own = ", its own faulty regions (asaf-bdi calibrate)" if options.get("regions") else ""
        print(f"asaf-bdi run: {args.scenario} on {setup['robot']}, {said}, seed "
              f"{args.seed}, sampling {setup['sampling_s']:g} s{fault}{joints}{own}")
    out_dir = Path(args.out) if args.out else RESULTS
    failures = FailureReport()

    def on_record(rec):
        failures.add_record(rec)
        if show is not None:
            show(rec)
    try:
        try:
            with trace_file(args) as trace:
                # keep=False: no record is held (the summary counts as it goes, the plots
                # draw bounded series), so a run of any length runs in flat memory
                outcome = episode.run(bot, env, mind, db=db, on_record=on_record,
                                      on_progress=progress, on_cycle=trace, keep=False)
        finally:
            env.close()
    except (ValueError, ConfigError) as err:
        raise UserError(str(err)) from None
    except PlanError as err:
        print(render_all(err.diagnostics), file=sys.stderr)
        raise UserError(f"{args.plan_file or args.plan}: not run: {len(err.diagnostics)} "
                        f"error(s)") from None
    s = outcome.summary
    run_dir = out_dir / (f"run-{s['run_id']}" if s.get("run_id") else s["recorded_trial"]
                         if s.get("recorded_trial") else
                         f"{args.scenario}-seed{args.seed}{'-no-mind' if args.no_mind else ''}")
    write = getattr(plugin, "write_report", None)
    if write is None:
        from asaf_bdi.episode_report import write_episode_report as write
    files = write(outcome, run_dir, db)
    if args.json:
        out.write(json.dumps({k: s[k] for k in SUMMARY_KEYS if k in s} | {
            "push": s["push"], "person_let_go_s": s["person_let_go_s"],
            "readings": s["readings"], "run_id": s["run_id"], "report": str(run_dir),
            "recorded_trial": s.get("recorded_trial")}) + "\n")
        return failures.exit_status(args.strict)
    push = s["push"]
    if push:
        how = f" {push['direction']}ly" if push.get("direction") else ""
        print(f"  the person pushed{how} from {push['onset_s']:.2f} s, up to "
              f"{push['peak_force_n']:.1f} N at {push['speed_m_s']:.2f} m/s")
    else:
        print("  nobody touched the arm")
    said = outcome.said  # the first alerts; s["alerts"] counts them all
    if s["first_warning_s"] is not None:
        # the pain model's warning: what the plan's alerts, below, made of it is apart
        print(f"  the mind predicted {s['first_warning_kind'].replace('_', ' ')} at "
              f"{s['first_warning_s']:.2f} s" + ("" if said else "; the robot said nothing"))
    elif not args.no_mind:
        print("  the mind saw no danger")
    for a in said[:6]:
        print(f"  t={a['time']:.2f} s the robot said: {a['text']!r} "
              f"({(a['level'] or '').replace('_', ' ')})")
    if s["alerts"] > min(len(said), 6):
        print(f"  ... and {s['alerts'] - min(len(said), 6)} more alerts")
    if s["smp"]:
        print("  the elbow sensor was diagnosed: " + ", ".join(
            f"{d} at {t:.2f} s" for d, t in s["smp"].items())
            + f" ({s['special_readings']} special reading(s))")
    lf = s.get("link_fault")
    if lf and lf["lost_s"] is not None:
        print(f"  the robot stopped answering at {lf['at_s']:.2f} s ({lf['kind']}); the link "
              f"was lost at {lf['lost_s']:.2f} s and back at {lf['back_s']:.2f} s")
    elif lf:
        print(f"  the robot stopped answering at {lf['at_s']:.2f} s ({lf['kind']}) for "
              f"{lf['duration_s']:g} s; the link was never lost")
    if s["stop_s"] is not None:
        print(f"  Stop Now at {s['stop_s']:.2f} s")
    if s.get("stiffen_failures"):
        print(f"  {s['stiffen_failures']} stiffening(s) failed, the first: "
              f"{s['first_stiffen_error']}")
    if s["stiffened_s"] is not None:
        print(f"  arm stiffened at {s['stiffened_s']:.2f} s"
              + (f", last at {s['last_stiffened_s']:.2f} s"
                 if s.get("last_stiffened_s") not in (None, s["stiffened_s"]) else ""))
    elif s["stiffen_error"]:
        print(f"  the arm was never stiffened: {s['stiffen_error']}")
    if s["person_let_go_s"] is not None:
        print(f"  the person let go at {s['person_let_go_s']:.2f} s")
    where = (f"ENTERED the faulty region at {s['faulty_region_entry_s']:.2f} s"
             if s["entered_faulty_region"] else "stayed out of the faulty region")
    print(f"  peak {s['joint']} angle {s['peak_elbow_rad']:.4f} rad (region from "
          f"{s['faulty_region_low_rad']:g} rad): {where}")
    for joint, o in s.get("other_joints", {}).items():
        print("  " + other_joint_line(joint, o))
    print(f"  simulated {s['sim_time_s']:.2f} s at {s['real_time_factor']:.0f}x real time"
          + (f"; run {s['run_id']} stored in {db.path}" if s.get("run_id") else ""))
    if s.get("recorded_trial"):
        print(f"  the {s['readings']} readings are stored as trial {s['recorded_trial']} in "
              f"{db.path}: asaf-bdi replay {s['recorded_trial']} feeds them to the mind")
    print(f"  report: {', '.join(str(f) for f in files)}")
    if failures.total:
        print(f"  {failures.total} unhandled failure(s), listed on stderr")
    return failures.exit_status(args.strict)
