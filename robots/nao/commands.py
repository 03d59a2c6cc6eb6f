"""The NAO plugin's own commands, announced through entry points (docs/plugins.md) and
imported only when asked for:

- ``asaf-bdi sim serve`` (group ``asaf_bdi.commands``): a virtual NAO that speaks NAOqi;
- ``asaf-bdi run --scenario empathy`` (group ``asaf_bdi.run_scenarios``): the empathy
  scene, simulated or over NAOqi, with its options (``--direction``, ``--setting``,
  ``--observer-url``).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from asaf_bdi.commands.common import (NON_NEGATIVE, POSITIVE, SEED, FailureReport, UserError,
                                      database, reading_json, trace_file)
from asaf_bdi.resources import install_hint


class Sim:
    """``asaf-bdi sim serve``."""

    help = "sim serve: a virtual NAO that speaks NAOqi"

    def add(self, sub) -> None:
        sm = sub.add_parser(
            "sim", help=self.help,
            description="asaf-bdi sim serve: the simulated NAO arm, its encoders and the "
            "person pushing its hand, served as NAOqi services (ALMotion, ALMemory, "
            "ALTextToSpeech) over TCP with libqi, in real time. Any NAOqi client can connect; "
            "`asaf-bdi run --robot-url URL` runs the mind on it (docs/naoqi.md). A command "
            "of the NAO robot plugin.")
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
        sm.add_argument("--observer-port", type=int,
                        help="the Observer's port (default: --port + 1)")
        sm.add_argument("--direction", choices=["up", "down"], default="up",
                        help="--robots 2: which way the person moves the Mediator's arm")
        sm.add_argument("--start-now", action="store_true",
                        help="start the scenario at once, not at the first client call")
        sm.add_argument("--link-fault", choices=["freeze", "drop", "reboot"],
                        help="fail the clients from --link-fault-at for --link-fault-for "
                             "seconds: freeze (stop answering), drop (close every connection), "
                             "reboot (drop, and the motors restart limp) (docs/naoqi.md)")
        sm.add_argument("--link-fault-at", type=NON_NEGATIVE, default=1.3, metavar="S",
                        help="scenario time the link fault starts (default 1.3)")
        sm.add_argument("--link-fault-for", type=POSITIVE, default=1.0, metavar="S",
                        help="how long it lasts (default 1.0)")
        sm.set_defaults(func=self.run)

    @staticmethod
    def run(args) -> int:
        try:
            from . import naoqi_server
            import qi  # noqa: F401
        except ImportError as err:
            raise UserError(f"sim serve needs libqi's Python bindings: "
                            f"{install_hint('naoqi')} ({err})") from None
        from .faults import LinkFault

        def ready(url):
            print(f"virtual NAO: serving NAOqi at {url} (scenario {args.scenario}, seed "
                  f"{args.seed}, {args.rate:g}x real time); Ctrl-C stops it", flush=True)

        def ready_pair(mediator, observer):
            print(f"virtual NAOs, the empathy scene (arm moved {args.direction}, seed "
                  f"{args.seed}, {args.rate:g}x real time): the Mediator serving NAOqi at "
                  f"{mediator}, the Observer (with its camera) at {observer}; Ctrl-C stops "
                  f"them", flush=True)
        fault = None
        try:
            if args.link_fault is not None:
                if args.robots == 2:
                    raise UserError("--link-fault serves one robot: it cannot be used with "
                                    "--robots 2")
                fault = LinkFault(args.link_fault, args.link_fault_at, args.link_fault_for)
            if args.robots == 2:
                observer_port = args.observer_port if args.observer_port is not None else (
                    args.port + 1 if args.port else 0)
                status = naoqi_server.serve_pair(port=args.port, observer_port=observer_port,
                                                 host=args.host, direction=args.direction,
                                                 seed=args.seed, rate=args.rate,
                                                 start_now=args.start_now,
                                                 on_ready=ready_pair)
            else:
                status = naoqi_server.serve(port=args.port, host=args.host,
                                            scenario=args.scenario, seed=args.seed,
                                            rate=args.rate, start_now=args.start_now,
                                            on_ready=ready, link_fault=fault)
        except KeyboardInterrupt:
            return 0
        except (ValueError, RuntimeError) as err:
            raise UserError(str(err)) from None
        print(json.dumps(status))
        return 0


# options of `asaf-bdi run` the empathy scene cannot take: its minds run their shipped plans
NOT_FOR_EMPATHY = (("plan", "PLAN"), ("plan_file", "--plan"), ("period", "--period"),
                   ("noise", "--noise"), ("nao_model", "--nao-model"), ("no_mind", "--no-mind"),
                   ("sensor", "--sensor"), ("data", "--data"), ("trial", "--trial"),
                   ("joint", "--joint"), ("profile", "--profile"), ("fault", "--fault"),
                   ("fault_at", "--fault-at"), ("joints", "--joints"), ("settle", "--settle"),
                   ("link_fault", "--link-fault"), ("link_fault_at", "--link-fault-at"),
                   ("link_fault_for", "--link-fault-for"), ("duration", "--duration"))


class Empathy:
    """``asaf-bdi run --scenario empathy``: the NAO's empathy scene (robots/nao/empathy.py;
    over NAOqi with --robot-url and --observer-url, robots/nao/naoqi_empathy.py)."""

    robot = "nao"
    help = "an Observer NAO watches a Mediator NAO's arm through its camera (docs/empathy.md)"

    def add_options(self, group) -> None:
        group.add_argument("--direction", default="up", choices=["up", "down"],
                           help="the person moves the Mediator's arm up or down (default up)")
        group.add_argument("--setting", default="empathy",
                           choices=["empathy", "self-reflection"],
                           help="with the Observer's counter-responses, or without")
        group.add_argument("--observer-url", metavar="tcp://HOST:9560",
                           help="with --robot-url: the Observer, whose camera watches the "
                                "Mediator at --robot-url (asaf-bdi sim serve --robots 2)")

    def simulate(self, direction: str = "up", seed: int = 0, *, db=None, gui: bool = False,
                 on_cycle=None, **options):
        """One simulated run (asaf_bdi.empathy): empathy.run's outcome."""
        from . import empathy
        return empathy.run(empathy.EmpathyRun(direction=direction, seed=seed, **options),
                           gui=gui, db=db, on_cycle=on_cycle)

    def run(self, args) -> int:
        from asaf_bdi.asaf.config import ConfigError
        given = [flag for attr, flag in NOT_FOR_EMPATHY if getattr(args, attr, None)]
        if given:
            raise UserError(f"{', '.join(given)} cannot be used with --scenario empathy (the "
                            f"Observer and the Mediator run their shipped plans; see "
                            f"docs/empathy.md)")
        try:
            if args.robot_url:
                return self._over_naoqi(args)
            if args.observer_url:
                raise UserError("--observer-url goes with --robot-url (the Mediator)")
            return self._simulated(args)
        except (ValueError, ConfigError) as err:
            raise UserError(str(err)) from None

    @staticmethod
    def _options(args) -> dict:
        model = (args.model or "spd").replace("-", "_")
        options = {"direction": args.direction, "model": model, "seed": args.seed,
                   "setting": args.setting, "booster": args.booster, "cdv": args.cdv}
        if args.predictor is not None:
            options["predictor"] = args.predictor
        return options

    def _simulated(self, args) -> int:
        from . import empathy
        from .report import plot_empathy
        options = self._options(args)
        model = options["model"]
        out_dir = Path(args.out) if args.out else Path("out")
        run_dir = out_dir / f"empathy-{args.direction}-{model}-seed{args.seed}"
        with trace_file(args) as trace:
            outcome = self.simulate(gui=args.gui, db=database(args),
                                    frames_dir=run_dir / "frames", on_cycle=trace, **options)
        s = outcome.summary
        failures = FailureReport()
        failures.add_records(outcome.observer, "observer")
        failures.add_records(outcome.mediator, "mediator")
        s["unhandled_failures"] = failures.total
        run_dir.mkdir(parents=True, exist_ok=True)
        (run_dir / "summary.json").write_text(json.dumps(s, indent=2))
        plot = plot_empathy(outcome, run_dir / "shoulder.png")
        if args.json:
            for rec in outcome.observer:
                sys.stdout.write(json.dumps(reading_json(rec)) + "\n")
            sys.stdout.write(json.dumps(s | {"report": str(run_dir)}) + "\n")
            return failures.exit_status(args.strict)
        print(f"asaf-bdi run: empathy, {s['setting']} setting, the Mediator's arm moved "
              f"{s['direction']}, model {model}, seed {args.seed}; profile: the shipped "
              f"empathy plans ("
              f"{'observer_empathy.plan' if s['setting'] == 'empathy' else 'observer.plan'}, "
              f"mediator.plan)")
        print(f"  initiation: the Observer's CDV {s['observer_initial_cdv']} (awareness region "
              f"{s['observer_initial_region']}); camera calibrated to "
              f"{s['calibration_rms_rad']:.4f} rad RMS over the known poses")
        print(empathy.timeline(outcome))
        cycles = empathy.data_cycles(outcome)
        (run_dir / "data_cycles.txt").write_text(cycles + "\n")
        print(cycles)
        fmt = lambda v: "never" if v is None else f"{v:.2f} s"  # noqa: E731
        print(f"  the Observer warned at {fmt(s['observer_first_warning_s'])}, decided Stop Now "
              f"at {fmt(s['observer_stop_s'])}; the Mediator resisted at "
              f"{fmt(s['mediator_resisted_s'])}")
        print(f"  the Mediator's shoulder entered its faulty region "
              f"({s['faulty_region_rad']:+.4f} rad): {fmt(s['mediator_faulty_entry_s'])}; with "
              f"nobody responding it would have: {fmt(s['unattended_entry_s'])}")
        print(f"  projection against the Mediator's own sensor: RMS "
              f"{s['projection_rms_rad']:.4f} rad, max {s['projection_max_rad']:.4f} rad, "
              f"{s['wrong_region_frames']} wrong-region frames, {s['special_frames']} special; "
              f"{s['frame_cost_ms_median']:.2f} ms per frame")
        print(f"  frames with the detected marker: {run_dir / 'frames'}; plot: {plot}")
        if failures.total:
            print(f"  {failures.total} unhandled failure(s), listed on stderr")
        return failures.exit_status(args.strict)

    def _over_naoqi(self, args) -> int:
        from asaf_bdi.plugins.protocol import RobotError

        from . import naoqi_empathy
        from .empathy import EmpathyRun
        if not args.observer_url:
            raise UserError("the empathy scenario over NAOqi needs --observer-url too: the "
                            "Mediator is --robot-url (asaf-bdi sim serve --robots 2)")
        options = self._options(args)
        er = EmpathyRun(**options)
        say = (lambda text: print(text, file=sys.stderr)) if args.json else print
        if not args.json:
            print(f"asaf-bdi run: empathy over NAOqi, the Mediator at {args.robot_url}, the "
                  f"Observer at {args.observer_url}, model {er.model}, {args.setting} setting, "
                  f"seed {args.seed}")
        try:
            with trace_file(args) as trace:
                out = naoqi_empathy.run(args.robot_url, args.observer_url, er, say=say,
                                        on_cycle=trace)
        except RobotError as err:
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
        print(f"  the Mediator's shoulder entered its faulty region "
              f"({s['faulty_region_rad']:+.4f} rad): {fmt(s['mediator_faulty_entry_s'])}; with "
              f"nobody responding it would have: {fmt(s['unattended_entry_s'])}")
        return failures.exit_status(args.strict)


sim = Sim()
empathy = Empathy()
