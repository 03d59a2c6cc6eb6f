"""The safety benchmark of any robot with simulated episodes (``asaf-bdi bench safety
--robot NAME``): seeded dangerous pushes, benign pushes that stop well inside the safe
range and rests (the robot's scenarios of each kind, protocol.KINDS), with sensor noise,
without the mind and with it, for each profile (thesis, protective), model (SPD, Pain
Matrix) and sampling (the thesis's 0.52 s and the robot's own period, or those asked
for). Per row:

- entries: dangerous pushes in which the joint's true angle passed the region's low
  threshold;
- lead time: how long before the same push without the mind enters the region the mind
  first warned or decided Stop Now; margin: how far below the region the joint peaked
  (negative: inside);
- nuisance stops: benign pushes in which the mind decided Stop Now;
- false alarms: rests in which the mind warned or decided Stop Now;
- alerts per push: spoken alerts (``mind.alert``) per dangerous push, most and median;
- special readings: true readings (no fault is injected here) that the mind took for
  impossible ones;
- unhandled failures and the real-time factor.

The reflex margin's trade-off curve: the protective SPD mind at each sampling with the
reflex's ``reflex_margin`` replaced, entries against nuisance stops (a PNG).
"""

from __future__ import annotations

import json
import statistics
import sys
from pathlib import Path
from typing import Optional

from .plot import figure
from .plugins import episode
from .plugins.protocol import KINDS

THESIS_SAMPLING_S = 0.52  # Table 6.10
MODELS = ("spd", "pain_matrix")
PROFILES = ("thesis", "protective")
NOISE_STD = 0.002  # rad: sensor noise of the benchmark's episodes (about 1.3 NAO encoder quanta)
MARGINS = (-0.3, -0.2, -0.1, -0.05, 0.0, 0.01, 0.05)  # rad: the trade-off curve's margins


def _pct(xs, q):
    xs = sorted(xs)
    if not xs:
        return None
    k = (len(xs) - 1) * q
    lo, hi = int(k), min(int(k) + 1, len(xs) - 1)
    return xs[lo] + (xs[hi] - xs[lo]) * (k - lo)


def _episodes(run, robot, n, seed, kind, **options) -> list[dict]:
    scenario = robot.scenario_of(kind)
    return run.map(episode.summary_job, [dict(robot=robot.name, scenario=scenario,
                                              seed=seed + i, noise_std=NOISE_STD, **options)
                                         for i in range(n)])


def _runs(run, robot, n, seed, **options) -> dict:
    return {kind: _episodes(run, robot, n, seed, kind, **options) for kind in KINDS}


def samplings_of(robot: "episode.Robot") -> tuple:
    """The benchmark's samplings by default: the thesis's and the robot's own."""
    own = float(robot.manifest["period_s"])
    return (THESIS_SAMPLING_S, own) if own != THESIS_SAMPLING_S else (own,)


def safety(robot: str = "nao", episodes: int = 200, seed: int = 0,
           model: Optional[str] = None, profile: Optional[str] = None, as_json: bool = False,
           out: Optional[Path] = None, margins=None, samplings=None, stream=None,
           runner=None, thresholds=None, booster: Optional[str] = None) -> dict:
    """``runner`` (asaf_bdi.parallel) runs the episodes; serial in this process when None.
    The results are the same whatever runs them. ``margins`` () leaves the curve out.
    ``thresholds``: the faulty regions each mind row runs with, name -> regions
    (episode.Mind.regions; None: the expert's), e.g. {"expert": None, "self": ...}; the
    entries are measured against the robot's expert region whichever the mind used.
    ``booster``: the Pain Matrix rows' Booster in place of their plans' (a number,
    predicted_advance or attended)."""
    from .parallel import Progress, Serial
    stream = stream or sys.stdout
    bot = episode.robot(robot)
    for kind in KINDS:
        bot.scenario_of(kind)  # a ValueError before anything runs
    models = (model,) if model else MODELS
    profiles = (profile,) if profile else PROFILES
    samplings = tuple(samplings) if samplings else samplings_of(bot)
    run = runner or Serial()
    rows, curve = [], []
    mind_rows = len(profiles) * len(models) * len(thresholds or {"expert": None})
    curve_points = len(margins if margins is not None else MARGINS) \
        if profile in (None, "protective") and model in (None, "spd") else 0
    progress = Progress(len(samplings) * episodes * (len(KINDS) * (1 + mind_rows)
                                                     + 2 * curve_points))
    run.on_done = progress.add
    try:
        for period in samplings:
            control = _runs(run, bot, episodes, seed, mind=False, period_s=period)
            entry = {s["seed"]: s["faulty_region_entry_s"] for s in control["dangerous"]}
            rows.append(_row(period, None, None, control, entry))
            _report(rows[-1], as_json, stream, progress)
            for prof in profiles:
                for m in models:
                    for name, regions in (thresholds or {"expert": None}).items():
                        given = {"regions": regions} if regions else {}
                        if booster is not None and m == "pain_matrix":
                            given["booster"] = booster
                        runs = _runs(run, bot, episodes, seed, mind=True, model=m,
                                     profile=prof, period_s=period, **given)
                        rows.append(_row(period, prof, m, runs, entry) | {
                            "thresholds": name, "booster": given.get("booster")})
                        _report(rows[-1], as_json, stream, progress)
            if profile in (None, "protective") and model in (None, "spd"):
                for margin in margins if margins is not None else MARGINS:
                    curve.append(_curve_point(run, bot, episodes, seed, period, margin))
                    _report_point(curve[-1], as_json, stream, progress)
    finally:
        run.on_done = None
        episode.close_robots()
    result = {"robot": robot, "episodes": episodes, "seed": seed, "noise_std_rad": NOISE_STD,
              "thresholds": {k: v for k, v in (thresholds or {"expert": None}).items()},
              "booster": booster,
              "samplings_s": list(samplings), "rows": rows, "margin_curve": curve}
    if not as_json:
        print(table(rows), file=stream)
        if curve:
            print(curve_table(curve), file=stream)
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        (out / "safety.json").write_text(json.dumps(result, indent=2))
        (out / "safety.md").write_text(table(rows) + "\n" + (curve_table(curve) if curve else ""))
        files = [out / "safety.json", out / "safety.md",
                 _plot_lead(rows, samplings, out / "lead_time.png")]
        if curve:
            files.append(_plot_curve(curve, samplings, out / "reflex_margin.png"))
        if not as_json:
            print(f"\nwrote {', '.join(str(f) for f in files)}", file=stream)
    return result


def _row(period, profile, model, runs, control_entry) -> dict:
    push, benign, rest = runs["dangerous"], runs["benign"], runs["rest"]
    mind = profile is not None
    leads = [control_entry[s["seed"]] - _first_alarm(s) for s in push
             if mind and control_entry.get(s["seed"]) is not None
             and _first_alarm(s) is not None]
    margins = [margin_of(s) for s in push]
    alerts = [s["alerts"] for s in push]
    everything = push + benign + rest
    sim = sum(s["sim_time_s"] for s in everything)
    wall = sum(s["wall_time_s"] for s in everything)
    return {
        "sampling_s": period, "profile": profile, "model": model, "mind": mind,
        "pushes": len(push), "entered": sum(1 for s in push if s["entered_faulty_region"]),
        "lead_time_median_s": statistics.median(leads) if leads else None,
        "lead_time_p5_s": _pct(leads, 0.05),
        "lead_times_s": leads,
        "margin_median_rad": statistics.median(margins) if margins else None,
        "margin_min_rad": min(margins) if margins else None,
        "benign": len(benign),
        "benign_entered": sum(1 for s in benign if s["entered_faulty_region"]),
        "benign_peak_max_rad": max(s["peak_elbow_rad"] for s in benign) if benign else None,
        "nuisance_stops": sum(1 for s in benign if s["stop_s"] is not None),
        "rests": len(rest),
        "false_alarms": sum(1 for s in rest
                            if s["first_warning_s"] is not None or s["stop_s"] is not None),
        "alerts_per_push_max": max(alerts) if mind and alerts else None,
        "alerts_per_push_median": statistics.median(alerts) if mind and alerts else None,
        "benign_alerts_max": max(s["alerts"] for s in benign) if mind and benign else None,
        "unhandled_failures": sum(s["unhandled_failures"] for s in everything),
        # readings of a true sensor the mind took as impossible (there is no fault here)
        "special_readings": sum(s["special_readings"] for s in everything),
        # true readings the Pain Matrix's Booster took for false information and countered
        "countered_readings": sum(s.get("countered_readings", 0) for s in everything),
        "real_time_factor": sim / wall if wall else None,
    }


def margin_of(s: dict) -> float:
    """How far short of its faulty region's low threshold the joint peaked (negative:
    inside), on the side the region is (``faulty_region_side``, positive by default)."""
    gap = s["faulty_region_low_rad"] - s["peak_elbow_rad"]
    return -gap if s.get("faulty_region_side") == "negative" else gap


def _first_alarm(s: dict):
    """When the mind first warned or decided Stop Now (the reflex decides without a
    model's warning)."""
    times = [t for t in (s["first_warning_s"], s["stop_s"]) if t is not None]
    return min(times) if times else None


def _curve_point(run, robot, episodes, seed, period, margin) -> dict:
    """The protective SPD mind with its reflex's ``reflex_margin`` replaced."""
    push = _episodes(run, robot, episodes, seed, "dangerous", mind=True, model="spd",
                     profile="protective", reflex_margin=margin, period_s=period)
    benign = _episodes(run, robot, episodes, seed, "benign", mind=True, model="spd",
                       profile="protective", reflex_margin=margin, period_s=period)
    return {"sampling_s": period, "margin_rad": margin, "pushes": len(push),
            "entered": sum(1 for s in push if s["entered_faulty_region"]),
            "benign": len(benign),
            "nuisance_stops": sum(1 for s in benign if s["stop_s"] is not None)}


def _report(row, as_json, stream, progress) -> None:
    if as_json:
        print(json.dumps({k: v for k, v in row.items() if k != "lead_times_s"}), file=stream,
              flush=True)
    else:
        who = f"{row['profile']}, {row['model']}" if row["mind"] else "no mind"
        if row.get("booster"):
            who += f", Booster {row['booster']}"
        if row.get("thresholds", "expert") != "expert":
            who += f", {row['thresholds']} thresholds"
        progress.note(f"  sampling {row['sampling_s']:g} s, {who}: done")


def _report_point(point, as_json, stream, progress) -> None:
    if as_json:
        print(json.dumps({"margin_curve": point}), file=stream, flush=True)
    else:
        progress.note(f"  sampling {point['sampling_s']:g} s, reflex margin "
                      f"{point['margin_rad']:+g} rad: done")


def _fmt(v, spec):
    return "-" if v is None else format(v, spec)


def table(rows) -> str:
    """The safety table, Markdown."""
    named = any(r.get("thresholds", "expert") != "expert" for r in rows)
    head = ("| sampling | profile | model | " + ("thresholds | " if named else "") +
            "entered | lead median | lead p5 | margin min | "
            "nuisance stops | false alarms at rest | alerts per push (max, median) | "
            "unhandled failures | special readings | RTF |")
    lines = [head, "|" + "---|" * (14 if named else 13)]
    for r in rows:
        which = (f"{r.get('thresholds') or '-'} | " if r["mind"] else "- | ") if named else ""
        n, b, rests = r["pushes"], r["benign"], r["rests"]
        alerts = (f"{r['alerts_per_push_max']}, {_fmt(r['alerts_per_push_median'], 'g')}"
                  if r["mind"] else "-")
        lines.append(
            f"| {r['sampling_s']:g} s | {r['profile'] or 'no mind'} | {r['model'] or '-'}"
            f"{' (Booster ' + str(r['booster']) + ')' if r.get('booster') else ''} | "
            f"{which}{r['entered']}/{n} | {_fmt(r['lead_time_median_s'], '.2f')} s | "
            f"{_fmt(r['lead_time_p5_s'], '.2f')} s | {_fmt(r['margin_min_rad'], '+.3f')} rad | "
            f"{r['nuisance_stops'] if r['mind'] else '-'}/{b} | {r['false_alarms']}/{rests} | "
            f"{alerts} | {r['unhandled_failures']} | {r['special_readings']} | "
            f"{_fmt(r['real_time_factor'], '.0f')}x |")
    return "\n".join(lines)


def curve_table(curve) -> str:
    lines = ["| sampling | reflex margin | entered | nuisance stops |", "|---|---|---|---|"]
    for p in curve:
        lines.append(f"| {p['sampling_s']:g} s | {p['margin_rad']:+g} rad | "
                     f"{p['entered']}/{p['pushes']} | {p['nuisance_stops']}/{p['benign']} |")
    return "\n".join(lines)


def _plot_lead(rows, samplings, path: Path) -> Path:
    with figure(path, ncols=len(samplings), figsize=(10, 4), sharey=True,
                squeeze=False) as (fig, axes):
        axes = list(axes[0])
        for ax, period in zip(axes, samplings):
            for r in rows:
                if r["mind"] and r["sampling_s"] == period and r["lead_times_s"]:
                    ax.hist(r["lead_times_s"], bins=30, alpha=0.5,
                            label=f"{r['profile']}, {r['model']}")
            ax.set_title(f"sampling {period:g} s")
            ax.set_xlabel("warning lead time before the faulty region (s)")
            ax.legend(fontsize=8)
        axes[0].set_ylabel("push episodes")
        fig.suptitle("How long before the push would have hurt the elbow the mind warned")
    return path


def _plot_curve(curve, samplings, path: Path) -> Path:
    with figure(path, ncols=1, figsize=(6, 4.5)) as (fig, axes):
        ax = axes[0] if isinstance(axes, (list, tuple)) else axes
        for period in samplings:
            pts = [p for p in curve if p["sampling_s"] == period]
            if not pts:
                continue
            xs = [p["nuisance_stops"] / p["benign"] for p in pts]
            ys = [p["entered"] / p["pushes"] for p in pts]
            ax.plot(xs, ys, "o-", label=f"sampling {period:g} s")
            labels: dict = {}  # margins that landed on the same point share one label
            for p, x, y in zip(pts, xs, ys):
                labels.setdefault((x, y), []).append(f"{p['margin_rad']:+g}")
            for (x, y), names in labels.items():
                ax.annotate(", ".join(names), (x, y), fontsize=7,
                            textcoords="offset points", xytext=(4, 4))
        ax.set_xlabel("nuisance stops (share of benign pushes)")
        ax.set_ylabel("entries (share of dangerous pushes)")
        ax.legend(fontsize=8)
        fig.suptitle("The reflex margin (rad): entries against nuisance stops, protective SPD")
    return path
