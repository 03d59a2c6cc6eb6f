"""``asaf-bdi bench safety|empathy|faults|naoqi``: the benchmarks. ``safety`` is the
framework's, for any robot with simulated episodes (asaf_bdi/safety.py); the others are
the robot plugin's own (its ``bench_names`` and ``bench``)."""

from __future__ import annotations

from pathlib import Path

from asaf_bdi.commands import SUMMARIES
from asaf_bdi.commands.common import (COUNT, POSITIVE, SEED, UserError, db_options,
                                      open_runner, parallel_options, robot, self_thresholds)


def add(sub) -> None:
    b = sub.add_parser("bench", help=SUMMARIES["bench"],
                       description="asaf-bdi bench safety: seeded dangerous pushes, benign "
                       "pushes and rests, without the mind and with it, per profile, model and "
                       "sampling (0.52 s and 10 ms), and the reflex margin's trade-off curve. "
                       "asaf-bdi bench empathy: seeded empathy runs per model, Pain Matrix "
                       "Booster and direction. asaf-bdi bench faults: seeded pushes with each "
                       "sensor fault injected, and how the mind classified it.")
    b.add_argument("which", metavar="WHICH",
                   help="safety (any robot with simulated episodes), or one of the robot's "
                        "own: the NAO's empathy, faults and naoqi")
    b.add_argument("--robot", default="nao", metavar="NAME",
                   help="the robot plugin benchmarked (default nao; panda: the Franka Panda)")
    b.add_argument("--period", type=POSITIVE, action="append", metavar="S",
                   help="safety: a sampling to run (repeatable; default the thesis's 0.52 s "
                        "and the robot's own)")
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
                        "-0.3,-0.2,-0.1,-0.05,0,0.01,0.05; none: no curve)")
    b.add_argument("--booster", metavar="VALUE",
                   help="empathy: only the Pain Matrix with this Booster; safety: the "
                        "Pain Matrix rows with it (a number, predicted_advance or attended)")
    b.add_argument("--thresholds", choices=["expert", "self", "both"],
                   help="safety: the faulty regions the minds use: the expert's (default), "
                        "those `asaf-bdi calibrate` found (self), or a row of each (both)")
    db_options(b)
    parallel_options(b)
    b.add_argument("--json", action="store_true", help="one JSON object per configuration")
    b.add_argument("--out", metavar="DIR",
                   help="write safety.json and lead_time.png (empathy: empathy.json, "
                        "empathy.md) here")
    b.set_defaults(func=run)


def run(args) -> int:
    plugin = robot(args.robot)
    own = tuple(getattr(plugin, "bench_names", ()))
    if args.which != "safety" and args.which not in own:
        raise UserError(f"the {args.robot} robot has no benchmark {args.which!r}; it has "
                        f"{', '.join(('safety',) + own)}")
    model = args.model.replace("-", "_") if args.model else None
    out = Path(args.out) if args.out else None
    if args.which not in ("empathy", "safety") and args.booster is not None:
        raise UserError("--booster belongs to bench empathy and bench safety")
    if args.which != "safety" and (args.profile or args.margins or args.period
                                   or args.thresholds):
        raise UserError("--profile, --margins, --period and --thresholds belong to bench "
                        "safety")
    if args.which == "naoqi" and (args.workers > 1 or args.ray is not None):
        raise UserError("bench naoqi measures one link in real time: --workers and --ray "
                        "belong to bench safety, empathy and faults")
    with open_runner(args) as runner:
        return _bench(args, plugin, model, out, runner)


def _margins(text):
    if text is None:
        return None
    if text.strip() == "none":
        return ()
    try:
        return [float(m) for m in text.split(",")]
    except ValueError:
        raise UserError(f"--margins takes numbers separated by commas, or none, not "
                        f"{text!r}") from None


def _bench(args, plugin, model, out, runner) -> int:
    from asaf_bdi.asaf.config import ConfigError
    try:
        if args.which == "safety":
            from asaf_bdi import safety
            thresholds = None
            if args.thresholds in ("self", "both"):
                own = self_thresholds(args, args.robot)
                thresholds = {"self": own} if args.thresholds == "self" else \
                    {"expert": None, "self": own}
            safety.safety(robot=args.robot, episodes=args.episodes or 200, seed=args.seed,
                          model=model, profile=args.profile, as_json=args.json, out=out,
                          margins=_margins(args.margins), samplings=args.period,
                          runner=runner, thresholds=thresholds, booster=args.booster)
        else:
            options = dict(seconds=args.seconds, episodes=args.episodes, seed=args.seed,
                           model=model, booster=args.booster, as_json=args.json, out=out,
                           runner=runner)
            plugin.bench(args.which, **options)
    except (ConfigError, ValueError) as err:
        raise UserError(str(err)) from None
    return 0
