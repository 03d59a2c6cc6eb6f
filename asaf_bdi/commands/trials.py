"""``asaf-bdi trials``: the recorded trials in the database."""

from __future__ import annotations

from asaf_bdi.commands import SUMMARIES
from asaf_bdi.commands.common import database, db_options


def add(sub) -> None:
    t = sub.add_parser("trials", help=SUMMARIES["trials"])
    db_options(t)
    t.set_defaults(func=run)


def run(args) -> int:
    db = database(args, store=False)
    trials = db.trials()
    print(f"{'trial':18} {'scenario':8} {'interaction':11} {'model':11} {'joint':15} "
          f"{'readings':>8}  source")
    for t in trials:
        print(f"{t['id']:18} {t['scenario']:8} {t['interaction']:11} {t['model']:11} "
              f"{t['joint']:15} {t['readings']:>8}  {t['source']}")
    print(f"{len(trials)} trials in {db.path}")
    return 0
