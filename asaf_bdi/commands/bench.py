"""``asaf-bdi bench safety|empathy|faults|naoqi``: the benchmarks."""

from __future__ import annotations

import json
from pathlib import Path

from asaf_bdi.commands.common import (COUNT, POSITIVE, SEED, UserError, open_runner,
                                      parallel_options, robot)


def add(sub) -> None:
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
    parallel_options(b)
    b.add_argument("--json", action="store_true", help="one JSON object per configuration")
    b.add_argument("--out", metavar="DIR",
                   help="write safety.json and lead_time.png (empathy: empathy.json, "
                        "empathy.md) here")
    b.set_defaults(func=run)


def run(args) -> int:
    nao = robot("nao")
    model = args.model.replace("-", "_") if args.model else None
    out = Path(args.out) if args.out else None
    if args.which != "empathy" and args.booster is not None:
        raise UserError("--booster belongs to bench empathy")
    if args.which != "safety" and (args.profile or args.margins):
        raise UserError("--profile and --margins belong to bench safety")
    if args.which == "naoqi" and (args.workers > 1 or args.ray is not None):
        raise UserError("bench naoqi measures one link in real time: --workers and --ray "
                        "belong to bench safety, empathy and faults")
    with open_runner(args) as runner:
        return _bench(args, nao, model, out, runner)


def _bench(args, nao, model, out, runner) -> int:
    from asaf_bdi.asaf.config import ConfigError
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
                              model=model, booster=args.booster, out=out, runner=runner)
        elif args.which == "faults":
            nao.bench_faults(episodes=args.episodes or 20, seed=args.seed, as_json=args.json,
                             model=model, out=out, runner=runner)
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
                             margins=margins, runner=runner)
    except (ConfigError, ValueError) as err:
        raise UserError(str(err)) from None
    return 0
