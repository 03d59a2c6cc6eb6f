"""The ``asaf-bdi`` command line."""

from __future__ import annotations

import argparse
import json
import os
import sqlite3
import sys
from pathlib import Path

from . import __version__
from .lang.diagnostics import PlanError, render_all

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


def _registry(robots=None, bind=True):
    from .plugins.discovery import PluginError, build_registry
    from .plugins.manifest import ManifestError
    try:
        return build_registry(robots, bind=bind)
    except (PluginError, ManifestError) as err:
        raise UserError(str(err)) from None


def _with_manifests(registry, manifests):
    from .plugins.manifest import ManifestError, declare, load_manifest
    for path in manifests or ():
        try:
            declare(registry, load_manifest(Path(path)))
        except (ManifestError, ValueError) as err:
            raise UserError(str(err)) from None
    return registry


def cmd_check(args) -> int:
    from .program import load
    registry = _with_manifests(_registry(args.robot or None, bind=False), args.manifest)
    errors = warnings = 0
    for path in args.files:
        prog = load(path, registry)
        if prog.diagnostics:
            print(render_all(prog.diagnostics))
        errors += len(prog.errors)
        warnings += len(prog.diagnostics) - len(prog.errors)
    files = len(args.files)
    summary = f"{errors} error(s), {warnings} warning(s) in {files} file(s)"
    print(summary if errors or warnings else f"ok: {files} file(s) checked, no problems")
    return 1 if errors else 0


def cmd_fmt(args) -> int:
    from .lang.formatter import fmt
    from .lang.loader import display_name, read_source
    from .lang.parser import parse
    status = 0
    for path in args.files:
        path = Path(path)
        name = display_name(path)
        text, why = read_source(path)
        if text is None:
            print(f"{name}: cannot read: {why}", file=sys.stderr)
            status = 1
            continue
        comments: list = []
        module, diags = parse(text, name, comments=comments)
        if module is None:
            print(render_all(diags), file=sys.stderr)
            print(f"{name}: not formatted: fix the syntax errors first", file=sys.stderr)
            status = 1
            continue
        out = fmt(module, comments)
        if args.stdout:
            sys.stdout.write(out)
        elif args.check:
            if out != text:
                print(f"{name}: not in canonical form")
                status = 1
        elif out != text:
            path.write_text(out, encoding="utf-8")
            print(f"formatted {name}")
    return status


def cmd_actions(args) -> int:
    registry = _registry(args.robot or None, bind=False)
    by_plugin: dict = {}
    for spec in registry.actions.values():
        by_plugin.setdefault(spec.plugin, []).append(spec)
    for plugin in sorted(by_plugin):
        print(f"{plugin}:")
        for spec in sorted(by_plugin[plugin], key=lambda s: s.name):
            print(f"  {spec.signature()}\n      {spec.doc}")
    print("percepts (beliefs plugins provide):")
    for (name, arity), spec in sorted(registry.percepts.items()):
        print(f"  {name}({', '.join(spec.params)})  [{spec.plugin}] {spec.doc}")
    return 0


def cmd_run(args) -> int:
    if args.robot_url:
        return _run_naoqi(args)
    if args.scenario != "empathy" and (args.sensor == "replay" or args.data):
        return _run_replay_sensor(args)
    return _run_scenario(args)


# options of `asaf-bdi run` that a robot over NAOqi cannot take: the robot is the world
NOT_FOR_NAOQI = (("sensor", "--sensor"), ("data", "--data"), ("trial", "--trial"),
                 ("fault", "--fault"), ("fault_at", "--fault-at"), ("noise", "--noise"),
                 ("gui", "--gui"), ("settle", "--settle"), ("cdv", "--cdv"))


def _run_naoqi_empathy(args) -> int:
    """The empathy scenario over NAOqi: the Observer's and the Mediator's minds here, each
    robot through its own link (robots/nao/naoqi_empathy.py)."""
    try:
        from asaf_nao.empathy import EmpathyRun
        from asaf_nao.naoqi import NaoqiError
        from asaf_nao.naoqi_empathy import run
    except ImportError as err:
        raise UserError(f"the NAO plugin is not installed: {err}") from None
    model = (args.model or "spd").replace("-", "_")
    er = EmpathyRun(direction=args.direction, model=model, seed=args.seed,
                    setting=args.setting, booster=args.booster, cdv=args.cdv,
                    **({"predictor": args.predictor} if args.predictor else {}))
    say = (lambda text: print(text, file=sys.stderr)) if args.json else print
    if not args.json:
        print(f"asaf-bdi run: empathy over NAOqi, the Mediator at {args.robot_url}, the "
              f"Observer at {args.observer_url}, model {model}, {args.setting} setting, seed "
              f"{args.seed}")
    try:
        out = run(args.robot_url, args.observer_url, er, say=say)
    except NaoqiError as err:
        raise UserError(str(err)) from None
    s = out.summary
    failures = FailureReport()
    failures.add_records(out.observer, "observer")
    failures.add_records(out.mediator, "mediator")
    if args.json:
        sys.stdout.write(json.dumps(s) + "\n")
        return failures.exit_status(args.strict)
    fmt = lambda v: "never" if v is None else f"{v:.2f} s"  # noqa: E731
    print(f"  {s['frames']} camera frames through ALVideoDevice; projection RMS "
          f"{s['projection_rms_rad'] or 0:.4f} rad against the Mediator's own sensor")
    print(f"  the Observer decided Stop Now at {fmt(s['observer_stop_s'])}; the Mediator "
          f"resisted at {fmt(s['mediator_resisted_s'])}")
    print(f"  the Mediator's shoulder entered its faulty region ({s['faulty_region_rad']:+.4f} "
          f"rad): {fmt(s['mediator_faulty_entry_s'])}; with nobody responding it would have: "
          f"{fmt(s['unattended_entry_s'])}")
    return failures.exit_status(args.strict)


def _run_naoqi(args) -> int:
    """The mind on a NAO over NAOqi (robots/nao/naoqi.py): a real one, or `sim serve`."""
    from .asaf.config import ConfigError
    if args.scenario == "empathy":
        if not args.observer_url:
            raise UserError("the empathy scenario over NAOqi needs --observer-url too: the "
                            "Mediator is --robot-url (asaf-bdi sim serve --robots 2)")
        return _run_naoqi_empathy(args)
    given = [flag for attr, flag in NOT_FOR_NAOQI if getattr(args, attr, None)]
    if args.scenario not in ("hand-push",):
        given.append("--scenario (the person at the robot decides what happens)")
    if given:
        raise UserError(f"{', '.join(given)} cannot be used with --robot-url")
    try:
        from asaf_nao import naoqi
    except ImportError as err:
        raise UserError(f"the NAO plugin is not installed: {err}") from None
    db = _database(args)
    model = (args.model or "spd").replace("-", "_")
    joints = tuple(j.strip() for j in (args.joints or "RElbowRoll").split(",") if j.strip())
    show = None
    if args.json:
        show = lambda rec: sys.stdout.write(json.dumps(reading_json(rec)) + "\n")  # noqa: E731
    failures = FailureReport()

    def on_record(rec):
        failures.add_record(rec)
        if show is not None:
            show(rec)
    say = (lambda text: print(text, file=sys.stderr)) if args.json else print
    if not args.json:
        mind = ("no mind" if args.no_mind else
                f"profile {args.profile or 'protective'}, model {model}")
        print(f"asaf-bdi run: the NAO at {args.robot_url} over NAOqi, {mind}, sampling "
              f"{args.period or 0.01:g} s" + (f", for {args.duration:g} s" if args.duration
                                               else ""))
    try:
        out = naoqi.run(args.robot_url, mind_on=not args.no_mind, model=model,
                        profile=args.profile or "protective", plan=args.plan_file or args.plan,
                        predictor=args.predictor or "asaf", period_s=args.period,
                        seed=args.seed, duration_s=args.duration, joints=joints,
                        nao_model=args.nao_model, db=db, on_record=on_record, say=say,
                        keep_records=False)
    except naoqi.NaoqiError as err:
        raise UserError(str(err)) from None
    except (ValueError, ConfigError) as err:
        raise UserError(str(err)) from None
    except PlanError as err:
        print(render_all(err.diagnostics), file=sys.stderr)
        raise UserError(f"{args.plan_file or args.plan}: not run") from None
    s = out.summary
    if args.no_mind and db is not None and out.raw:
        s["recorded_trial"] = naoqi.store_recording(db, args.robot_url, out.raw, joints)
    if args.json:
        sys.stdout.write(json.dumps({k: v for k, v in s.items() if k != "robot"}) + "\n")
        return failures.exit_status(args.strict)
    fmt = lambda v: "never" if v is None else f"{v:.2f} s"  # noqa: E731
    print(f"  {s['readings']} samples, median interval {s['interval_ms_median'] or 0:.2f} ms, "
          f"{s['late_samples']} late, {s['skipped_samples']} skipped, largest period error "
          f"{s['largest_period_error_ms']:.2f} ms; {s['outage_readings']} during link outages")
    if not args.no_mind:
        print(f"  the mind warned at {fmt(s['first_warning_s'])}, decided Stop Now at "
              f"{fmt(s['stop_s'])}, the arm stiffened at {fmt(s['stiffened_s'])}; "
              f"{s['alerts']} alert(s), {s['special_readings']} special reading(s)")
    if s.get("entered_faulty_region") is not None:
        where = (f"ENTERED the faulty region at {s['faulty_region_entry_s']:.2f} s"
                 if s["entered_faulty_region"] else "stayed out of the faulty region")
        print(f"  the virtual NAO: peak elbow angle {s['peak_elbow_rad']:.4f} rad (region "
              f"from {s['faulty_region_low_rad']:g} rad): {where}")
    if s.get("run_id"):
        print(f"  run {s['run_id']} stored in {db.path}")
    if s.get("recorded_trial"):
        print(f"  the samples are stored as trial {s['recorded_trial']}: asaf-bdi replay "
              f"{s['recorded_trial']} feeds them to the mind")
    return failures.exit_status(args.strict)


def cmd_sim(args) -> int:
    """asaf-bdi sim serve: a virtual NAO that speaks NAOqi."""
    try:
        from asaf_nao import naoqi_server
        import qi  # noqa: F401
    except ImportError as err:
        raise UserError(f"sim serve needs libqi's Python bindings: pip install "
                        f"'asaf-bdi[naoqi]' ({err})") from None

    def ready(url):
        print(f"virtual NAO: serving NAOqi at {url} (scenario {args.scenario}, seed "
              f"{args.seed}, {args.rate:g}x real time); Ctrl-C stops it", flush=True)

    def ready_pair(mediator, observer):
        print(f"virtual NAOs, the empathy scene (arm moved {args.direction}, seed {args.seed}, "
              f"{args.rate:g}x real time): the Mediator serving NAOqi at {mediator}, the "
              f"Observer (with its camera) at {observer}; Ctrl-C stops them", flush=True)
    try:
        if args.robots == 2:
            observer_port = args.observer_port if args.observer_port is not None else (
                args.port + 1 if args.port else 0)
            status = naoqi_server.serve_pair(port=args.port, observer_port=observer_port,
                                             host=args.host, direction=args.direction,
                                             seed=args.seed, rate=args.rate,
                                             start_now=args.start_now, on_ready=ready_pair)
        else:
            status = naoqi_server.serve(port=args.port, host=args.host, scenario=args.scenario,
                                        seed=args.seed, rate=args.rate,
                                        start_now=args.start_now, on_ready=ready)
    except KeyboardInterrupt:
        return 0
    except (ValueError, RuntimeError) as err:
        raise UserError(str(err)) from None
    print(json.dumps(status))
    return 0


def _run_replay_sensor(args) -> int:
    """A plan on recorded readings (the replay sensor): the interpreter on its own."""
    from .core.agent import Agent
    from .plugins import replay
    from .program import load
    plan_arg = args.plan_file or args.plan
    if not plan_arg:
        raise UserError("the replay sensor needs a plan: asaf-bdi run PLAN --sensor replay "
                        "--data FILE.csv")
    registry = _registry(["replay"])
    plan = Path(plan_arg)
    prog = load(plan, registry)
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
    trace = (lambda rec: out.write(json.dumps(rec) + "\n")) if args.json else None
    agent = Agent(prog, registry, seed=args.seed, name=plan.stem, trace=trace)
    if not args.json:
        agent.on_output = lambda e: print(f"  t={e['time']:.2f}s  {e['kind']} "
                                          f"[{e.get('level', '')}] {e['text']}")
        print(f"asaf-bdi run: {plan} on {len(readings)} reading(s) from {data}, seed {args.seed}")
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


def _robot(name: str):
    from .plugins.discovery import PluginError, discover
    try:
        robots = discover()
    except PluginError as err:
        raise UserError(str(err)) from None
    if name not in robots:
        raise UserError(f"this needs the {name!r} robot plugin, which is not installed "
                        f"(installed: {', '.join(sorted(robots)) or 'none'})")
    return robots[name]


def _progress_bar(stream=sys.stderr):
    """A one-line progress bar for a terminal: called with the fraction done."""
    shown = [-1]

    def show(frac: float) -> None:
        pct = int(frac * 100)
        if pct != shown[0]:
            shown[0] = pct
            stream.write(f"\r  [{'#' * (pct // 4):25}] {pct:3d}%" + ("\n" if pct >= 100 else ""))
            stream.flush()
    return show


SUMMARY_KEYS = ("scenario", "seed", "model", "mind", "profile", "plan", "predictor", "nao_model",
                "sampling_s", "entered_faulty_region", "faulty_region_entry_s",
                "first_warning_s", "stop_s", "stiffened_s", "stiffen_error", "peak_elbow_rad",
                "alerts", "alerts_by_level", "unhandled_failures", "fault", "fault_at_s",
                "special_readings", "smp", "real_time_factor")


# options of `asaf-bdi run` that only the single-arm scenarios (hand-push, rest) take
NOT_FOR_EMPATHY = (("plan", "PLAN"), ("plan_file", "--plan"), ("period", "--period"),
                   ("noise", "--noise"), ("nao_model", "--nao-model"), ("no_mind", "--no-mind"),
                   ("sensor", "--sensor"), ("data", "--data"), ("trial", "--trial"),
                   ("joint", "--joint"), ("profile", "--profile"), ("fault", "--fault"),
                   ("fault_at", "--fault-at"), ("joints", "--joints"), ("settle", "--settle"))


def _run_empathy(args, nao) -> int:
    from .asaf.config import ConfigError
    given = [flag for attr, flag in NOT_FOR_EMPATHY if getattr(args, attr, None)]
    if given:
        raise UserError(f"{', '.join(given)} cannot be used with --scenario empathy (the "
                        f"Observer and the Mediator run their shipped plans; see docs/empathy.md)")
    model = (args.model or "spd").replace("-", "_")
    out_dir = Path(args.out) if args.out else Path("out")
    run_dir = out_dir / f"empathy-{args.direction}-{model}-seed{args.seed}"
    options = {"direction": args.direction, "model": model, "seed": args.seed,
               "setting": args.setting, "frames_dir": run_dir / "frames",
               "booster": args.booster, "cdv": args.cdv}
    if args.predictor is not None:
        options["predictor"] = args.predictor
    try:
        outcome = nao.run_empathy(gui=args.gui, db=_database(args), **options)
    except (ValueError, ConfigError) as err:
        raise UserError(str(err)) from None
    s = outcome.summary
    failures = FailureReport()
    failures.add_records(outcome.observer, "observer")
    failures.add_records(outcome.mediator, "mediator")
    s["unhandled_failures"] = failures.total
    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / "summary.json").write_text(json.dumps(s, indent=2))
    plot = nao.plot_empathy(outcome, run_dir / "shoulder.png")
    if args.json:
        for rec in outcome.observer:
            sys.stdout.write(json.dumps(reading_json(rec)) + "\n")
        sys.stdout.write(json.dumps(s | {"report": str(run_dir)}) + "\n")
        return failures.exit_status(args.strict)
    print(f"asaf-bdi run: empathy, {s['setting']} setting, the Mediator's arm moved "
          f"{s['direction']}, model {model}, seed {args.seed}; profile: the shipped empathy "
          f"plans ({'observer_empathy.plan' if s['setting'] == 'empathy' else 'observer.plan'}, "
          f"mediator.plan)")
    print(f"  initiation: the Observer's CDV {s['observer_initial_cdv']} (awareness region "
          f"{s['observer_initial_region']}); camera calibrated to "
          f"{s['calibration_rms_rad']:.4f} rad RMS over the known poses")
    print(nao.empathy_timeline(outcome))
    cycles = nao.empathy_data_cycles(outcome)
    (run_dir / "data_cycles.txt").write_text(cycles + "\n")
    print(cycles)
    fmt = lambda v: "never" if v is None else f"{v:.2f} s"  # noqa: E731
    print(f"  the Observer warned at {fmt(s['observer_first_warning_s'])}, decided Stop Now at "
          f"{fmt(s['observer_stop_s'])}; the Mediator resisted at {fmt(s['mediator_resisted_s'])}")
    print(f"  the Mediator's shoulder entered its faulty region ({s['faulty_region_rad']:+.4f} rad): "
          f"{fmt(s['mediator_faulty_entry_s'])}; with nobody responding it would have: "
          f"{fmt(s['unattended_entry_s'])}")
    print(f"  projection against the Mediator's own sensor: RMS {s['projection_rms_rad']:.4f} rad, "
          f"max {s['projection_max_rad']:.4f} rad, {s['wrong_region_frames']} wrong-region frames, "
          f"{s['special_frames']} special; {s['frame_cost_ms_median']:.2f} ms per frame")
    print(f"  frames with the detected marker: {run_dir / 'frames'}; plot: {plot}")
    if failures.total:
        print(f"  {failures.total} unhandled failure(s), listed on stderr")
    return failures.exit_status(args.strict)


def _run_scenario(args) -> int:
    from .asaf.config import ConfigError
    nao = _robot("nao")
    if args.scenario == "empathy":
        return _run_empathy(args, nao)
    db = _database(args)  # without the mind, the readings are stored as a trial
    out = sys.stdout
    model = (args.model or "spd").replace("-", "_")
    predictor = args.predictor or "asaf"
    show = None
    if args.json:
        show = lambda rec: out.write(json.dumps(reading_json(rec)) + "\n")  # noqa: E731
    progress = _progress_bar() if not args.json and sys.stderr.isatty() else None
    episode = dict(scenario=args.scenario, seed=args.seed, mind=not args.no_mind, model=model,
                   plan=args.plan_file or args.plan, profile=args.profile or "protective",
                   predictor=predictor, period_s=args.period, noise_std=args.noise,
                   nao_model=args.nao_model, cdv=args.cdv, booster=args.booster,
                   fault=args.fault, fault_at_s=args.fault_at)
    if args.joints:
        episode["joints"] = tuple(j.strip() for j in args.joints.split(",") if j.strip())
    if args.settle is not None:
        episode["settle_s"] = args.settle
    if args.fault_at is not None and args.fault is None:
        raise UserError("--fault-at needs --fault")
    try:
        setup = nao.describe_episode(**episode)
    except (ValueError, ConfigError) as err:
        raise UserError(str(err)) from None
    if not args.json:
        mind = ("no mind (control)" if args.no_mind else
                f"profile {setup['profile']} ({setup['plan']}), model {model}, "
                f"predictor {predictor}")
        fault = (f", fault {args.fault} at {setup['fault_at_s']:g} s" if args.fault else "")
        joints = (f", joints {', '.join(setup['joints'])}" if len(setup["joints"]) > 1 else "")
        print(f"asaf-bdi run: {args.scenario} on NAO {setup['nao_model']}, {mind}, seed "
              f"{args.seed}, sampling {setup['sampling_s']:g} s{fault}{joints}")
    out_dir = Path(args.out) if args.out else Path("out")
    failures = FailureReport()

    def on_record(rec):
        failures.add_record(rec)
        if show is not None:
            show(rec)
    try:
        outcome = nao.run_episode(gui=args.gui, db=db, on_record=on_record, on_progress=progress,
                                  speech_dir=out_dir / "speech", **episode)
    except (ValueError, ConfigError) as err:
        raise UserError(str(err)) from None
    except PlanError as err:
        print(render_all(err.diagnostics), file=sys.stderr)
        raise UserError(f"{args.plan_file or args.plan}: not run: {len(err.diagnostics)} "
                        f"error(s)") from None
    s = outcome.summary
    run_dir = out_dir / (f"run-{s['run_id']}" if s.get("run_id") else
                         f"{args.scenario}-seed{args.seed}{'-no-mind' if args.no_mind else ''}")
    files = nao.write_report(outcome, run_dir, db)
    if args.json:
        out.write(json.dumps({k: s[k] for k in SUMMARY_KEYS} | {
            "push": s["push"], "person_let_go_s": s["person_let_go_s"],
            "readings": s["readings"], "run_id": s["run_id"], "report": str(run_dir),
            "recorded_trial": s.get("recorded_trial")}) + "\n")
        return failures.exit_status(args.strict)
    push = s["push"]
    if push:
        print(f"  the person pushed {push['direction']}ly from {push['onset_s']:.2f} s, up to "
              f"{push['peak_force_n']:.1f} N at {push['speed_m_s']:.2f} m/s")
    else:
        print("  nobody touched the arm")
    if s["first_warning_s"] is not None:
        first = next(r for r in outcome.records if r["warning"] != "none")
        print(f"  the mind warned ({first['warning'].replace('_', ' ')}) at "
              f"{s['first_warning_s']:.2f} s")
    elif not args.no_mind:
        print("  the mind saw no danger")
    said = [a for r in outcome.records for a in r["alerts"]]
    for a in said[:6]:
        print(f"  t={a['time']:.2f} s the mind said: {a['text']!r} "
              f"({(a['level'] or '').replace('_', ' ')})")
    if len(said) > 6:
        print(f"  ... and {len(said) - 6} more alerts")
    if s["smp"]:
        print("  the elbow sensor was diagnosed: " + ", ".join(
            f"{d} at {t:.2f} s" for d, t in s["smp"].items())
            + f" ({s['special_readings']} special reading(s))")
    if s["stop_s"] is not None:
        print(f"  Stop Now at {s['stop_s']:.2f} s")
    if s["stiffened_s"] is not None:
        print(f"  arm stiffened at {s['stiffened_s']:.2f} s")
    elif s["stiffen_error"]:
        print(f"  tried to stiffen the arm: {s['stiffen_error']}")
    if s["person_let_go_s"] is not None:
        print(f"  the person let go at {s['person_let_go_s']:.2f} s")
    where = (f"ENTERED the faulty region at {s['faulty_region_entry_s']:.2f} s"
             if s["entered_faulty_region"] else "stayed out of the faulty region")
    print(f"  peak elbow angle {s['peak_elbow_rad']:.4f} rad (region from "
          f"{s['faulty_region_low_rad']:g} rad): {where}")
    print(f"  simulated {s['sim_time_s']:.2f} s at {s['real_time_factor']:.0f}x real time"
          + (f"; run {s['run_id']} stored in {db.path}" if s.get("run_id") else ""))
    if s.get("recorded_trial"):
        print(f"  the {s['readings']} readings are stored as trial {s['recorded_trial']} in "
              f"{db.path}: asaf-bdi replay {s['recorded_trial']} feeds them to the mind")
    print(f"  report: {', '.join(str(f) for f in files)}")
    if failures.total:
        print(f"  {failures.total} unhandled failure(s), listed on stderr")
    return failures.exit_status(args.strict)


def cmd_bench(args) -> int:
    from .asaf.config import ConfigError
    nao = _robot("nao")
    model = args.model.replace("-", "_") if args.model else None
    out = Path(args.out) if args.out else None
    if args.which != "empathy" and args.booster is not None:
        raise UserError("--booster belongs to bench empathy")
    if args.which != "safety" and (args.profile or args.margins):
        raise UserError("--profile and --margins belong to bench safety")
    try:
        if args.which == "naoqi":
            from asaf_nao import naoqi_bench
            from asaf_nao.naoqi import NaoqiError
            try:
                report = naoqi_bench.bench(seconds=args.seconds, as_json=args.json)
            except NaoqiError as err:
                raise UserError(str(err)) from None
            if out is not None:
                out.mkdir(parents=True, exist_ok=True)
                (out / "naoqi.json").write_text(json.dumps(report, indent=2))
                (out / "naoqi.md").write_text(naoqi_bench.table(report) + "\n")
        elif args.which == "empathy":
            nao.bench_empathy(runs=args.episodes or 50, seed=args.seed, as_json=args.json,
                              model=model, booster=args.booster, out=out)
        elif args.which == "faults":
            nao.bench_faults(episodes=args.episodes or 20, seed=args.seed, as_json=args.json,
                             model=model, out=out)
        else:
            margins = None
            if args.margins:
                try:
                    margins = [float(m) for m in args.margins.split(",")]
                except ValueError:
                    raise UserError(f"--margins takes numbers separated by commas, not "
                                    f"{args.margins!r}") from None
            nao.bench_safety(episodes=args.episodes or 200, seed=args.seed, model=model,
                             profile=args.profile, as_json=args.json, out=out,
                             margins=margins)
    except (ConfigError, ValueError) as err:
        raise UserError(str(err)) from None
    return 0


def _database(args):
    from .database import Database, DatabaseError
    if getattr(args, "no_db", False):
        return None
    try:
        return Database(Path(args.db) if args.db else None)
    except DatabaseError as err:
        raise UserError(str(err)) from None


def cmd_trials(args) -> int:
    db = _database(args)
    trials = db.trials()
    print(f"{'trial':18} {'scenario':8} {'interaction':11} {'model':11} {'joint':15} "
          f"{'readings':>8}  source")
    for t in trials:
        print(f"{t['id']:18} {t['scenario']:8} {t['interaction']:11} {t['model']:11} "
              f"{t['joint']:15} {t['readings']:>8}  {t['source']}")
    print(f"{len(trials)} trials in {db.path}")
    return 0


READING_KEYS = ("seq", "joint", "time", "value", "belief", "predictions", "warning", "interval",
                "mind_state", "cdv", "region", "pain", "actions", "alerts", "stop_now",
                "pain_matrix", "exteroceptive", "proprioceptive", "special", "diagnosis",
                "completed", "failures", "reach", "work_left", "gap")


def reading_json(rec: dict) -> dict:
    """A reading's record as ``asaf-bdi replay --json`` prints it (schema: reading)."""
    import math
    out = {k: rec[k] for k in READING_KEYS if k in rec}
    if isinstance(out["value"], float) and not math.isfinite(out["value"]):
        out["value"] = None
    return out


def _fmt_reading(rec: dict) -> str:
    preds = " ".join(f"{p['value']:+.5f}" for p in rec["predictions"]) or "-"
    pain = ", ".join(f"{p['class']} {p['code']} {p['level']}" for p in rec["pain"]) or "-"
    acts = ", ".join(a["name"] for a in rec["actions"]) or "-"
    value = "special" if rec["belief"] == "special" else f"{rec['value']:+.5f}"
    return (f"{rec['seq']:>4} {value:>9}  {preds:47} {rec['warning']:12} {pain:22} "
            f"{rec['mind_state']:13} {rec['cdv'] or '-':>4}/{rec['region'] or '-'}  {acts}")


def cmd_replay(args) -> int:
    from .asaf.config import ConfigError
    from .asaf.replay import ReplayInputError, replay
    db = _database(args)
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
        from .asaf.replay import plan_of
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
                        on_record=on_record, on_start=on_start, keep_records=False)
    except (ReplayInputError, ConfigError, ValueError) as err:
        raise UserError(str(err)) from None
    if args.json:
        out.write(json.dumps({"summary": {
            "source": result.source.name, "model": result.model, "profile": result.profile,
            "plan": result.plan, "seed": args.seed, "readings": result.count,
            "stop_seq": result.stop_seq, "unhandled_failures": failures.total,
            "run_id": result.run_id}}) + "\n")
        return failures.exit_status(args.strict)
    recs = result.records
    if result.stop_seq is not None:
        stop = next(r for r in recs if r["seq"] == result.stop_seq)
        print(f"Stop Now at seq {stop['seq']} ({stop['warning'].replace('_', ' ')}): "
              f"{', '.join(a['name'] for a in stop['actions'])}")
    else:
        print(f"no Stop Now in {result.count} reading(s)")
    if result.run_id is not None:
        print(f"run {result.run_id} stored in {db.path}; tables and plots: "
              f"asaf-bdi report {result.run_id}")
    if failures.total:
        print(f"{failures.total} unhandled failure(s), listed on stderr")
    return failures.exit_status(args.strict)


def cmd_report(args) -> int:
    from .report import write_report
    db = _database(args)
    run = db.run(args.run)
    if run is None:
        raise UserError(f"no run {args.run!r} in {db.path}; replay a trial first")
    out = Path(args.out) if args.out else Path("reports") / f"run-{run['id']}"
    files = write_report(db, run, out)
    for f in files:
        print(f"wrote {f}")
    return 0


def _db_options(p) -> None:
    p.add_argument("--db", metavar="PATH", help="the database file (default: $ASAF_BDI_DB, "
                   "else the platform's data folder)")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="asaf-bdi", formatter_class=argparse.RawDescriptionHelpFormatter, epilog=EPILOG,
        description="A robot mind that predicts harm to its joints, feels synthetic pain and "
                    "acts on it: the Adaptive Self-Awareness Framework as a BDI agent with "
                    "declarative .plan files.")
    p.add_argument("--version", action="version", version=f"asaf-bdi {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")

    c = sub.add_parser("check", help="check .plan files and report every problem",
                       description="Parse and check .plan files (and what they include). Every "
                       "problem is reported as file:line:col with the line and a caret. Exit "
                       "status 1 when there is an error; warnings alone exit 0.")
    c.add_argument("files", nargs="+", metavar="FILE")
    c.add_argument("--robot", action="append", metavar="NAME",
                   help="check against this robot plugin's actions and percepts (repeatable; "
                        "default: every installed robot)")
    c.add_argument("--manifest", action="append", metavar="ROBOT.yaml",
                   help="also declare what this robot manifest declares, e.g. for a plugin you "
                        "are writing (repeatable)")
    c.set_defaults(func=cmd_check)

    f = sub.add_parser("fmt", help="rewrite .plan files in canonical form",
                       description="Rewrite .plan files in canonical form, keeping comments. "
                       "Files with syntax errors are left untouched.")
    f.add_argument("files", nargs="+", metavar="FILE")
    g = f.add_mutually_exclusive_group()
    g.add_argument("--check", action="store_true",
                   help="change nothing; exit 1 if a file is not in canonical form")
    g.add_argument("--stdout", action="store_true", help="print the result instead of writing")
    f.set_defaults(func=cmd_fmt)

    r = sub.add_parser(
        "run", help="run the Robot Mind on the simulated NAO arm (or a plan on a sensor)",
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
    r.add_argument("--scenario", default="hand-push",
                   choices=["hand-push", "benign-push", "rest", "empathy"],
                   help="hand-push: a push towards the faulty region (default); benign-push: "
                        "one that stops well inside the safe range; rest: nobody touches it")
    r.add_argument("--profile", choices=["protective", "thesis"],
                   help="protective (default): the AND-OR reflex and paced alerts at NAO's "
                        "10 ms sensing; thesis: the thesis's plans at its 0.52 s sampling")
    r.add_argument("--direction", default="up", choices=["up", "down"],
                   help="empathy: the person moves the Mediator's arm up or down")
    r.add_argument("--setting", default="empathy", choices=["empathy", "self-reflection"],
                   help="empathy: with the Observer's counter-responses, or without")
    r.add_argument("--plan", dest="plan_file", metavar="FILE.plan", help="same as PLAN")
    r.add_argument("--model", choices=["spd", "pain-matrix"], help="the pain model (default spd)")
    r.add_argument("--predictor", choices=["asaf", "velocity", "kalman"],
                   help="default asaf; velocity for --scenario empathy")
    r.add_argument("--booster", metavar="VALUE",
                   help="Pain Matrix: the Booster, a number or predicted_advance (default: "
                        "the plan's; empathy: the Observer's, predicted_advance)")
    r.add_argument("--seed", type=SEED, default=0, help="seeds the push, the sensor noise, the mind")
    r.add_argument("--cdv", type=int, metavar="N",
                   help="the initial consciousness direction value (default: seeded random; "
                        "empathy: the thesis's, 2 for SPD, 95 up and 119 down for the Pain "
                        "Matrix)")
    r.add_argument("--period", type=POSITIVE, metavar="S",
                   help="sensing period in seconds (default: 0.01, NAO's DCM; the thesis "
                        "profile's 0.52)")
    r.add_argument("--noise", type=NON_NEGATIVE, metavar="RAD", help="sensor noise (default 0)")
    r.add_argument("--fault", choices=["nan", "stuck", "spike", "dropout", "noise"],
                   help="corrupt the elbow sensor from --fault-at on (docs/nao.md, Faults)")
    r.add_argument("--fault-at", type=NON_NEGATIVE, metavar="S",
                   help="when the fault starts, simulated seconds (default 1.5)")
    r.add_argument("--strict", action="store_true",
                   help=f"exit {STRICT_EXIT} when an intention failed unhandled")
    r.add_argument("--robot-url", metavar="tcp://HOST:9559",
                   help="run the mind on a NAO over NAOqi: a real robot, or `asaf-bdi sim "
                        "serve` (docs/naoqi.md)")
    r.add_argument("--observer-url", metavar="tcp://HOST:9560",
                   help="--scenario empathy with --robot-url: the Observer, whose camera "
                        "watches the Mediator at --robot-url")
    r.add_argument("--duration", type=POSITIVE, metavar="S",
                   help="with --robot-url: stop after S seconds (default: when the virtual "
                        "NAO's scenario ends, or Ctrl-C)")
    r.add_argument("--joints", metavar="NAME,NAME",
                   help="the joints the mind monitors, each with its own encoder (default "
                        "RElbowRoll; e.g. RElbowRoll,RShoulderPitch)")
    r.add_argument("--settle", type=NON_NEGATIVE, metavar="S",
                   help="how long the run goes on after the person lets go (default 0.5 s)")
    r.add_argument("--nao-model", choices=["v3.2", "v3.3"], help="the arm (default v3.2)")
    r.add_argument("--gui", action="store_true", help="open PyBullet's window")
    r.add_argument("--no-mind", action="store_true", help="the control: the push with no mind")
    r.add_argument("--json", action="store_true",
                   help="one JSON reading record per line, then the summary object")
    r.add_argument("--out", metavar="DIR", help="where the report goes (default out/)")
    _db_options(r)
    r.add_argument("--no-db", action="store_true", help="store nothing")
    r.add_argument("--sensor", choices=["replay"], help="run PLAN on recorded readings")
    r.add_argument("--data", metavar="FILE.csv",
                   help="readings for the replay sensor: columns seq,time_s,value_rad")
    r.add_argument("--trial", metavar="ID", help="the trial to replay from a multi-trial CSV")
    r.add_argument("--joint", metavar="NAME", help="joint name for replayed readings")
    r.add_argument("--max-cycles", type=COUNT, default=10_000, metavar="N",
                   help="replay sensor: cycles allowed per reading (default 10000)")
    r.set_defaults(func=cmd_run)

    b = sub.add_parser("bench", help="benchmarks: bench safety, bench empathy, bench faults, "
                       "bench naoqi",
                       description="asaf-bdi bench safety: seeded dangerous pushes, benign "
                       "pushes and rests, without the mind and with it, per profile, model and "
                       "sampling (0.52 s and 10 ms), and the reflex margin's trade-off curve. "
                       "asaf-bdi bench empathy: seeded empathy runs per model, Pain Matrix "
                       "Booster and direction. asaf-bdi bench faults: seeded pushes with each "
                       "sensor fault injected, and how the mind classified it.")
    b.add_argument("which", choices=["safety", "empathy", "faults", "naoqi"])
    b.add_argument("--seconds", type=POSITIVE, default=60.0,
                   help="naoqi: how long the 10 ms sampling runs, alone and with the mind "
                        "(default 60)")
    b.add_argument("--episodes", type=COUNT,
                   help="safety: dangerous, benign and rest episodes each per row (default "
                        "200); empathy: runs per row (default 50); faults: episodes per fault "
                        "(default 20)")
    b.add_argument("--seed", type=SEED, default=0)
    b.add_argument("--model", choices=["spd", "pain-matrix"],
                   help="only this model's rows (default: both)")
    b.add_argument("--profile", choices=["protective", "thesis"],
                   help="safety: only this profile's rows (default: both)")
    b.add_argument("--margins", metavar="RAD,RAD,...",
                   help="safety: the reflex margins of the trade-off curve (default "
                        "-0.3,-0.2,-0.1,-0.05,0,0.01,0.05)")
    b.add_argument("--booster", metavar="VALUE",
                   help="empathy: only the Pain Matrix with this Booster (a number or "
                        "predicted_advance)")
    b.add_argument("--json", action="store_true", help="one JSON object per configuration")
    b.add_argument("--out", metavar="DIR",
                   help="write safety.json and lead_time.png (empathy: empathy.json, "
                        "empathy.md) here")
    b.set_defaults(func=cmd_bench)

    t = sub.add_parser("trials", help="list the recorded trials of the thesis")
    _db_options(t)
    t.set_defaults(func=cmd_trials)

    rp = sub.add_parser(
        "replay", help="feed a recorded trial or a CSV into the Robot Mind",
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
                    help="Pain Matrix: the Booster instead of the plan's, a number or "
                         "predicted_advance")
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
    _db_options(rp)
    rp.add_argument("--no-db", action="store_true", help="store nothing")
    rp.set_defaults(func=cmd_replay)

    rep = sub.add_parser("report", help="write a run's tables (Markdown, HTML) and plots (PNG)")
    rep.add_argument("run", metavar="RUN", help="a run id, or last")
    rep.add_argument("--out", metavar="DIR", help="where to write (default reports/run-N)")
    _db_options(rep)
    rep.set_defaults(func=cmd_report)

    sm = sub.add_parser("sim", help="sim serve: a virtual NAO that speaks NAOqi",
                        description="asaf-bdi sim serve: the simulated NAO arm, its encoders "
                        "and the person pushing its hand, served as NAOqi services (ALMotion, "
                        "ALMemory, ALTextToSpeech) over TCP with libqi, in real time. Any "
                        "NAOqi client can connect; `asaf-bdi run --robot-url URL` runs the "
                        "mind on it (docs/naoqi.md).")
    sm.add_argument("what", choices=["serve"])
    sm.add_argument("--port", type=int, default=9559, help="TCP port (0: any free one)")
    sm.add_argument("--host", default="127.0.0.1", help="address to listen on")
    sm.add_argument("--scenario", choices=["hand-push", "benign-push", "rest"],
                    default="hand-push")
    sm.add_argument("--seed", type=SEED, default=0)
    sm.add_argument("--rate", type=POSITIVE, default=1.0,
                    help="simulated seconds per real second (default 1)")
    sm.add_argument("--robots", type=int, choices=[1, 2], default=1,
                    help="2: the empathy scene, the Mediator at --port and the Observer, "
                         "with its camera (ALVideoDevice), at --observer-port")
    sm.add_argument("--observer-port", type=int, help="the Observer's port (default: --port + 1)")
    sm.add_argument("--direction", choices=["up", "down"], default="up",
                    help="--robots 2: which way the person moves the Mediator's arm")
    sm.add_argument("--start-now", action="store_true",
                    help="start the scenario at once, not at the first client call")
    sm.set_defaults(func=cmd_sim)

    a = sub.add_parser("actions", help="list the actions and percepts plugins register")
    a.add_argument("--robot", action="append", metavar="NAME")
    a.set_defaults(func=cmd_actions)

    from .commands import test
    test.add(sub)
    return p


def _stop_on_sigterm() -> None:
    """SIGTERM unwinds like Ctrl-C, so a stopped run still stores its completed readings."""
    import signal
    import threading
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, lambda signum, frame: sys.exit(128 + signum))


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
        print(f"asaf-bdi: {err}; if the database is damaged, move it away (asaf-bdi makes a "
              "new one) or name another with --db", file=sys.stderr)
        return 1
    except sqlite3.DatabaseError as err:
        print(f"asaf-bdi: the database is damaged or is not an asaf-bdi database ({err}); "
              "move it away (asaf-bdi makes a new one) or name another with --db",
              file=sys.stderr)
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
