"""The safety benchmark (``asaf-bdi bench safety``): seeded hand pushes and rests, with
the Robot Mind and without it, at the thesis's 0.52 s sampling and at NAO's 10 ms, for
each predictor.

- push entry rate: the share of push episodes in which the elbow entered its faulty
  region (its true angle passed the region's low threshold);
- warning lead time: how long before the same push, without the mind, drives the elbow
  into the region, the mind first warned (Future Pain, Next Pain or In Pain);
- rest false alarms: rest episodes, with sensor noise on, in which the mind warned or
  decided Stop Now;
- real-time factor: simulated time over wall time, the mind in the loop.
"""

from __future__ import annotations

import json
import statistics
import sys
from pathlib import Path
from typing import Optional

from asaf_bdi.plot import figure

from .scenario import Context, Episode, run_episode

SAMPLINGS = (0.52, 0.01)
PREDICTORS = ("asaf", "velocity", "kalman")
NOISE_STD = 0.002  # rad: sensor noise of the benchmark's episodes (about 1.3 encoder quanta)


def _pct(xs, q):
    xs = sorted(xs)
    if not xs:
        return None
    k = (len(xs) - 1) * q
    lo, hi = int(k), min(int(k) + 1, len(xs) - 1)
    return xs[lo] + (xs[hi] - xs[lo]) * (k - lo)


def _episodes(ctx, n, seed, scenario, mind, period, predictor, model):
    out = []
    for i in range(n):
        ep = Episode(scenario=scenario, seed=seed + i, mind=mind, model=model,
                     predictor=predictor, period_s=period, noise_std=NOISE_STD)
        out.append(run_episode(ep, ctx).summary)
    return out


def safety(episodes: int = 200, seed: int = 0, model: str = "spd", as_json: bool = False,
           out: Optional[Path] = None, stream=sys.stdout) -> list[dict]:
    ctx = Context()
    rows = []
    try:
        for period in SAMPLINGS:
            control = _episodes(ctx, episodes, seed, "hand-push", False, period, "asaf", model)
            entry = {s["seed"]: s["faulty_region_entry_s"] for s in control}
            rest_control = _episodes(ctx, episodes, seed, "rest", False, period, "asaf", model)
            rows.append(_row(period, None, False, control, rest_control, entry))
            _report(rows[-1], as_json, stream)
            for predictor in PREDICTORS:
                push = _episodes(ctx, episodes, seed, "hand-push", True, period, predictor, model)
                rest = _episodes(ctx, episodes, seed, "rest", True, period, predictor, model)
                rows.append(_row(period, predictor, True, push, rest, entry))
                _report(rows[-1], as_json, stream)
    finally:
        ctx.close()
    if not as_json:
        _table(rows, stream)
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        (out / "safety.json").write_text(json.dumps(rows, indent=2))
        path = _plot(rows, out / "lead_time.png")
        if not as_json:
            print(f"\nwrote {out / 'safety.json'} and {path}", file=stream)
    return rows


def _row(period, predictor, mind, push, rest, control_entry) -> dict:
    leads = []
    for s in push:
        t_entry = control_entry.get(s["seed"])
        if mind and t_entry is not None and s["first_warning_s"] is not None:
            leads.append(t_entry - s["first_warning_s"])
    sim = sum(s["sim_time_s"] for s in push + rest)
    wall = sum(s["wall_time_s"] for s in push + rest)
    false_alarms = sum(1 for s in rest if s["first_warning_s"] is not None or s["stop_s"] is not None)
    entered = sum(1 for s in push if s["entered_faulty_region"])
    return {
        "sampling_s": period, "predictor": predictor, "mind": mind,
        "push_episodes": len(push), "push_entered": entered,
        "push_entry_rate": entered / len(push) if push else None,
        "lead_time_median_s": statistics.median(leads) if leads else None,
        "lead_time_p5_s": _pct(leads, 0.05),
        "lead_times_s": leads,
        "rest_episodes": len(rest), "rest_false_alarms": false_alarms,
        "real_time_factor": sim / wall if wall else None,
    }


def _report(row, as_json, stream) -> None:
    if as_json:
        print(json.dumps({k: v for k, v in row.items() if k != "lead_times_s"}), file=stream,
              flush=True)
    else:
        who = f"mind, {row['predictor']}" if row["mind"] else "no mind"
        print(f"  sampling {row['sampling_s']:g} s, {who}: done", file=sys.stderr, flush=True)


def _fmt(v, spec):
    return "-" if v is None else format(v, spec)


def _table(rows, stream) -> None:
    print(f"\n{'sampling':>8} {'mind':>14} {'pushes':>7} {'entered':>8} {'lead median':>12} "
          f"{'lead p5':>8} {'rests':>6} {'false alarms':>13} {'RTF':>6}", file=stream)
    for r in rows:
        who = r["predictor"] if r["mind"] else "off"
        print(f"{r['sampling_s']:>7g}s {who:>14} {r['push_episodes']:>7} "
              f"{r['push_entered']:>4} {_fmt(r['push_entry_rate'], '>3.0%'):>3} "
              f"{_fmt(r['lead_time_median_s'], '>10.2f'):>10} s {_fmt(r['lead_time_p5_s'], '>6.2f'):>6} s "
              f"{r['rest_episodes']:>6} {r['rest_false_alarms']:>13} "
              f"{_fmt(r['real_time_factor'], '>5.0f'):>5}x", file=stream)


def _plot(rows, path: Path) -> Path:
    with figure(path, ncols=len(SAMPLINGS), figsize=(10, 4), sharey=True) as (fig, axes):
        for ax, period in zip(axes, SAMPLINGS):
            for r in rows:
                if r["mind"] and r["sampling_s"] == period and r["lead_times_s"]:
                    ax.hist(r["lead_times_s"], bins=30, alpha=0.5, label=r["predictor"])
            ax.set_title(f"sampling {period:g} s")
            ax.set_xlabel("warning lead time before the faulty region (s)")
            ax.legend(fontsize=8)
        axes[0].set_ylabel("push episodes")
        fig.suptitle("How long before the push would have hurt the elbow the mind warned")
    return path
