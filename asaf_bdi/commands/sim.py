"""``asaf-bdi sim serve``: a virtual NAO that speaks NAOqi."""

from __future__ import annotations

import json

from asaf_bdi.commands.common import NON_NEGATIVE, POSITIVE, SEED, UserError, robot


def add(sub) -> None:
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
    sm.add_argument("--link-fault", choices=["freeze", "drop", "reboot"],
                    help="fail the clients from --link-fault-at for --link-fault-for seconds: "
                         "freeze (stop answering), drop (close every connection), reboot "
                         "(drop, and the motors restart limp) (docs/naoqi.md)")
    sm.add_argument("--link-fault-at", type=NON_NEGATIVE, default=1.3, metavar="S",
                    help="scenario time the link fault starts (default 1.3)")
    sm.add_argument("--link-fault-for", type=POSITIVE, default=1.0, metavar="S",
                    help="how long it lasts (default 1.0)")
    sm.set_defaults(func=run)


def run(args) -> int:
    """asaf-bdi sim serve: a virtual NAO that speaks NAOqi."""
    nao = robot("nao")
    try:
        naoqi_server = nao.naoqi_server()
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
    fault = None
    if args.link_fault is not None:
        if args.robots == 2:
            raise UserError("--link-fault serves one robot: it cannot be used with --robots 2")
        fault = nao.link_fault(args.link_fault, args.link_fault_at, args.link_fault_for)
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
                                        start_now=args.start_now, on_ready=ready,
                                        link_fault=fault)
    except KeyboardInterrupt:
        return 0
    except (ValueError, RuntimeError) as err:
        raise UserError(str(err)) from None
    print(json.dumps(status))
    return 0
