"""``asaf-bdi sweep CONFIG.yaml``: a grid of episode parameters times seeds, on local
processes or Ray, stored one row per episode and resumable (asaf_bdi/sweep.py)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from asaf_bdi.commands import SUMMARIES
from asaf_bdi.commands.common import (UserError, database, db_options, open_runner,
                                      parallel_options, progress_bar, RESULTS)

DESCRIPTION = """\
Run every combination of the grid's parameters (model, profile, predictor, mind,
period_s, noise_std, push_speed_m_s, reflex_margin, nao_model, booster, fault, settle_s)
for every scenario and seed of CONFIG.yaml, on the simulated robot it names (robot:,
default nao; nao_model and fault are the NAO's). Each episode's summary
is stored in the database as it comes back; run the same file again and only the missing
episodes run. Ends with a table per grid point (summary.md, summary.json) and a plot
(sweep.png) in --out. docs/scaling.md has an example configuration."""


def add(sub) -> None:
    p = sub.add_parser("sweep", help=SUMMARIES["sweep"],
                       description=DESCRIPTION,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("config", metavar="CONFIG.yaml")
    parallel_options(p)
    p.add_argument("--out", metavar="DIR", help="where the table and plot go (default "
                   "out/sweep-NAME)")
    p.add_argument("--json", action="store_true", help="print the summary rows as JSON lines")
    db_options(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from asaf_bdi import sweep as sw
    from asaf_bdi.asaf.config import ConfigError
    try:
        plan = sw.load(Path(args.config))
    except sw.SweepError as err:
        raise UserError(str(err)) from None
    from asaf_bdi.plugins.episode import summary_job as job
    db = database(args, store=False)  # one row per episode, from this process
    jobs = plan.episode_count
    with open_runner(args) as runner:
        if not args.json:
            print(f"asaf-bdi sweep: {plan.name}, {plan.size} grid point(s) x "
                  f"{len(plan.scenarios)} scenario(s) x {plan.episodes} seed(s) = {jobs} "
                  f"episodes, on {runner.describe()}")
        show = progress_bar() if not args.json and sys.stderr.isatty() else None
        try:
            done = sw.run(plan, db, job, runner,
                          progress=(lambda n, of: show(n / of)) if show else None)
        except (ValueError, ConfigError) as err:  # an episode the simulator refused
            raise UserError(f"{args.config}: {err}") from None
    rows = sw.summarise(plan, db, done["sweep_id"])
    out = Path(args.out) if args.out else RESULTS / f"sweep-{plan.name}"
    out.mkdir(parents=True, exist_ok=True)
    (out / "summary.json").write_text(json.dumps(rows, indent=2))
    (out / "summary.md").write_text(sw.table(plan, rows) + "\n")
    png = sw.plot(plan, rows, out / "sweep.png")
    if args.json:
        for row in rows:
            sys.stdout.write(json.dumps(row) + "\n")
        return 0
    rate = f", {done['ran'] / done['seconds']:.1f} episodes/s" if done["ran"] else ""
    print(f"  ran {done['ran']} episode(s) in {done['seconds']:.1f} s{rate}; "
          f"{done['already']} were stored already (sweep {done['sweep_id']} in {db.path})")
    print(sw.table(plan, rows))
    print(f"  wrote {out / 'summary.md'}, {out / 'summary.json'}, {png}")
    return 0
