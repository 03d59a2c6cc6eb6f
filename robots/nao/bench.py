"""The safety benchmark (``asaf-bdi bench safety``) and the faults benchmark
(``asaf-bdi bench faults``).

Safety: seeded dangerous pushes (``hand-push``), benign pushes that stop well inside the
safe range (``benign-push``) and rests, with sensor noise, without the mind and with it,
for each profile (thesis, protective), model (SPD, Pain Matrix) and sampling (the
thesis's 0.52 s, NAO's 10 ms). Per row:

- entries: dangerous pushes in which the elbow's true angle passed the region's low
  threshold;
- lead time: how long before the same push without the mind enters the region the mind
  first warned or decided Stop Now; margin: how far below the region the elbow peaked
  (negative: inside);
- nuisance stops: benign pushes in which the mind decided Stop Now;
- false alarms: rests in which the mind warned or decided Stop Now;
- alerts per push: spoken alerts (``mind.alert``) per dangerous push, most and median;
- special readings: true readings (no fault is injected here) that the mind took for
  impossible ones;
- unhandled failures and the real-time factor.

The reflex margin's trade-off curve: the protective SPD mind at both samplings with the
reflex's ``reflex_margin`` swept, entries against nuisance stops (a PNG).

Faults: seeded dangerous pushes with each fault of robots/nao/faults.py injected, and
how the mind classified it (SMP 3.1 temporary, 3.2 damaged), how soon, and how the run
went on. Link faults: seeded dangerous pushes with the link to the robot frozen, dropped
or rebooted at several moments of the push, for seeded durations, and whether the arm
entered its faulty region where the link was back in time to protect it (at least
PROTECT_LEAD_S before the same push without the mind enters), and what the mind said
where it was not.
"""

from __future__ import annotations

import json
import statistics
import sys
import tempfile
from pathlib import Path
from typing import Optional

from asaf_bdi.plot import figure
from asaf_bdi.resources import shipped

from .faults import FAULTS, LINK_FAULTS
from .scenario import Context, Episode, draw_push, run_episode

SAMPLINGS = (0.52, 0.01)
MODELS = ("spd", "pain_matrix")
PROFILES = ("thesis", "protective")
NOISE_STD = 0.002  # rad: sensor noise of the benchmark's episodes (about 1.3 encoder quanta)
MARGINS = (-0.3, -0.2, -0.1, -0.05, 0.0, 0.01, 0.05)  # rad: the trade-off curve's margins
KINDS = ("hand-push", "benign-push", "rest")
# Link faults: when the link fails, as a fraction of the way from the push's start to the
# moment the push without the mind enters the region; how long the robot does not answer
# (s, drawn per episode); and how long before that entry the link must be back for
# protection to count as possible.
LINK_MOMENTS = (0.0, 0.25, 0.5, 0.75)
LINK_DURATIONS_S = (0.2, 1.5)
PROTECT_LEAD_S = 0.3


def _pct(xs, q):
    xs = sorted(xs)
    if not xs:
        return None
    k = (len(xs) - 1) * q
    lo, hi = int(k), min(int(k) + 1, len(xs) - 1)
    return xs[lo] + (xs[hi] - xs[lo]) * (k - lo)


# ---- the jobs: one episode each, run where the runner puts them (asaf_bdi.parallel)

_CONTEXT: Optional[Context] = None  # this process's simulators and parsed plans
_MARGIN_PLANS: dict = {}  # reflex margin -> this process's copy of the plans with it


def _context() -> Context:
    global _CONTEXT
    if _CONTEXT is None:
        _CONTEXT = Context()
    return _CONTEXT


def _close_context() -> None:
    global _CONTEXT
    if _CONTEXT is not None:
        _CONTEXT.close()
        _CONTEXT = None


def episode_summary(spec: dict) -> dict:
    """One episode's summary. ``spec``: the fields of scenario.Episode, and optionally
    ``reflex_margin`` (the protective plans with that margin), ``fault_after_onset`` (the
    fault starts 0.3 s after the push does, at the earliest at robot.yaml's time) and
    ``catch`` (a crash is returned as ``{"crash": message}``, not raised)."""
    spec = dict(spec)
    margin = spec.pop("reflex_margin", None)
    after_onset = spec.pop("fault_after_onset", False)
    catch = spec.pop("catch", False)
    ctx = _context()
    if margin is not None:
        spec["plan"] = str(_margin_plan(margin))
    ep = Episode(**spec)
    if after_onset:
        onset = draw_push(ep, ctx.cfg)[0].onset_s
        ep.fault_at_s = max(float(ctx.cfg["faults"]["at_s"]), onset + 0.3)
    if not catch:
        return run_episode(ep, ctx).summary
    try:
        return run_episode(ep, ctx).summary
    except Exception as err:  # a crash is what the faults benchmark counts
        return {"crash": f"seed {ep.seed}: {type(err).__name__}: {err}"}


def _margin_plan(margin: float) -> Path:
    plan = _MARGIN_PLANS.get(margin)
    if plan is None:
        folder = Path(tempfile.mkdtemp(prefix="asaf-margin-"))
        plan = _MARGIN_PLANS[margin] = _plan_with_margin(folder, margin)
    return plan


def _episodes(run, n, seed, scenario, **episode) -> list[dict]:
    return run.map(episode_summary, [dict(scenario=scenario, seed=seed + i, noise_std=NOISE_STD,
                                          **episode) for i in range(n)])


def _runs(run, n, seed, **episode) -> dict:
    return {kind: _episodes(run, n, seed, kind, **episode) for kind in KINDS}


def safety(episodes: int = 200, seed: int = 0, model: Optional[str] = None,
           profile: Optional[str] = None, as_json: bool = False, out: Optional[Path] = None,
           margins=None, stream=None, runner=None) -> dict:
    """``runner`` (asaf_bdi.parallel) runs the episodes; serial in this process when None.
    The results are the same whatever runs them."""
    from asaf_bdi.parallel import Serial
    stream = stream or sys.stdout
    models = (model,) if model else MODELS
    profiles = (profile,) if profile else PROFILES
    run = runner or Serial()
    rows, curve = [], []
    try:
        for period in SAMPLINGS:
            control = _runs(run, episodes, seed, mind=False, period_s=period)
            entry = {s["seed"]: s["faulty_region_entry_s"] for s in control["hand-push"]}
            rows.append(_row(period, None, None, control, entry))
            _report(rows[-1], as_json, stream)
            for prof in profiles:
                for m in models:
                    runs = _runs(run, episodes, seed, mind=True, model=m, profile=prof,
                                 period_s=period)
                    rows.append(_row(period, prof, m, runs, entry))
                    _report(rows[-1], as_json, stream)
            if profile in (None, "protective") and model in (None, "spd"):
                for margin in margins if margins is not None else MARGINS:
                    curve.append(_curve_point(run, episodes, seed, period, margin))
                    _report_point(curve[-1], as_json, stream)
    finally:
        _close_context()
    result = {"episodes": episodes, "seed": seed, "noise_std_rad": NOISE_STD, "rows": rows,
              "margin_curve": curve}
    if not as_json:
        print(table(rows), file=stream)
        if curve:
            print(curve_table(curve), file=stream)
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        (out / "safety.json").write_text(json.dumps(result, indent=2))
        (out / "safety.md").write_text(table(rows) + "\n" + (curve_table(curve) if curve else ""))
        files = [out / "safety.json", out / "safety.md", _plot_lead(rows, out / "lead_time.png")]
        if curve:
            files.append(_plot_curve(curve, out / "reflex_margin.png"))
        if not as_json:
            print(f"\nwrote {', '.join(str(f) for f in files)}", file=stream)
    return result


def _row(period, profile, model, runs, control_entry) -> dict:
    push, benign, rest = runs["hand-push"], runs["benign-push"], runs["rest"]
    mind = profile is not None
    leads = [control_entry[s["seed"]] - _first_alarm(s) for s in push
             if mind and control_entry.get(s["seed"]) is not None
             and _first_alarm(s) is not None]
    margins = [s["faulty_region_low_rad"] - s["peak_elbow_rad"] for s in push]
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
        "real_time_factor": sim / wall if wall else None,
    }


def _first_alarm(s: dict):
    """When the mind first warned or decided Stop Now (the reflex decides without a
    model's warning)."""
    times = [t for t in (s["first_warning_s"], s["stop_s"]) if t is not None]
    return min(times) if times else None


def _curve_point(run, episodes, seed, period, margin) -> dict:
    """The protective SPD mind with ``reflex_margin`` replaced: the shipped plans copied
    with that margin (each worker makes its own copy)."""
    push = _episodes(run, episodes, seed, "hand-push", mind=True, model="spd",
                     reflex_margin=margin, period_s=period)
    benign = _episodes(run, episodes, seed, "benign-push", mind=True, model="spd",
                       reflex_margin=margin, period_s=period)
    return {"sampling_s": period, "margin_rad": margin, "pushes": len(push),
            "entered": sum(1 for s in push if s["entered_faulty_region"]),
            "benign": len(benign),
            "nuisance_stops": sum(1 for s in benign if s["stop_s"] is not None)}


def _plan_with_margin(folder: Path, margin: float) -> Path:
    """The protective SPD profile's plans copied into ``folder`` with ``reflex_margin``
    set to ``margin``."""
    for source in shipped("plans").glob("*.plan"):
        name, text = source.name, source.read_text()
        if name == "reflex.plan":
            lines = [f"param reflex_margin = {margin!r};" if line.startswith("param reflex_margin")
                     else line for line in text.splitlines()]
            text = "\n".join(lines) + "\n"
        (folder / name).write_text(text)
    return folder / "protective_spd.plan"


def _report(row, as_json, stream) -> None:
    if as_json:
        print(json.dumps({k: v for k, v in row.items() if k != "lead_times_s"}), file=stream,
              flush=True)
    else:
        who = f"{row['profile']}, {row['model']}" if row["mind"] else "no mind"
        print(f"  sampling {row['sampling_s']:g} s, {who}: done", file=sys.stderr, flush=True)


def _report_point(point, as_json, stream) -> None:
    if as_json:
        print(json.dumps({"margin_curve": point}), file=stream, flush=True)
    else:
        print(f"  sampling {point['sampling_s']:g} s, reflex margin {point['margin_rad']:+g} rad: "
              f"done", file=sys.stderr, flush=True)


def _fmt(v, spec):
    return "-" if v is None else format(v, spec)


def table(rows) -> str:
    """The safety table, Markdown."""
    head = ("| sampling | profile | model | entered | lead median | lead p5 | margin min | "
            "nuisance stops | false alarms at rest | alerts per push (max, median) | "
            "unhandled failures | special readings | RTF |")
    lines = [head, "|" + "---|" * 13]
    for r in rows:
        n, b, rests = r["pushes"], r["benign"], r["rests"]
        alerts = (f"{r['alerts_per_push_max']}, {_fmt(r['alerts_per_push_median'], 'g')}"
                  if r["mind"] else "-")
        lines.append(
            f"| {r['sampling_s']:g} s | {r['profile'] or 'no mind'} | {r['model'] or '-'} | "
            f"{r['entered']}/{n} | {_fmt(r['lead_time_median_s'], '.2f')} s | "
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


def _plot_lead(rows, path: Path) -> Path:
    with figure(path, ncols=len(SAMPLINGS), figsize=(10, 4), sharey=True) as (fig, axes):
        for ax, period in zip(axes, SAMPLINGS):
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


def _plot_curve(curve, path: Path) -> Path:
    with figure(path, ncols=1, figsize=(6, 4.5)) as (fig, axes):
        ax = axes[0] if isinstance(axes, (list, tuple)) else axes
        for period in SAMPLINGS:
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


# ---- faults


def faults(episodes: int = 20, seed: int = 0, model: Optional[str] = None,
           as_json: bool = False, out: Optional[Path] = None, stream=None,
           runner=None) -> list[dict]:
    """Seeded dangerous pushes with each fault injected while the arm is moving, under the
    protective profile at NAO's 10 ms."""
    from asaf_bdi.parallel import Serial
    stream = stream or sys.stdout
    run = runner or Serial()
    rows = []
    try:
        for m in (model,) if model else MODELS:
            for fault in FAULTS:
                # the fault starts just after the push does, while the arm moves
                outs = run.map(episode_summary, [
                    dict(scenario="hand-push", seed=seed + i, model=m, fault=fault,
                         noise_std=NOISE_STD, fault_after_onset=True, catch=True)
                    for i in range(episodes)])
                eps = [o for o in outs if "crash" not in o]
                crashes = [o["crash"] for o in outs if "crash" in o]
                rows.append(_fault_row(m, fault, eps, crashes))
                if as_json:
                    print(json.dumps(rows[-1]), file=stream, flush=True)
                else:
                    print(f"  {m}, {fault}: done", file=sys.stderr, flush=True)
        links = link_faults(episodes, seed, model, run, as_json, stream)
    finally:
        _close_context()
    if not as_json:
        print(fault_table(rows), file=stream)
        print("\nLink faults (the arm's protection where the link was back in time):",
              file=stream)
        print(link_table(links), file=stream)
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        (out / "faults.json").write_text(json.dumps({"sensor": rows, "link": links}, indent=2))
        (out / "faults.md").write_text(fault_table(rows) + "\n\n" + link_table(links) + "\n")
        if not as_json:
            print(f"\nwrote {out / 'faults.json'} and {out / 'faults.md'}", file=stream)
    return rows + links


def link_fault_specs(episodes: int, seed: int, model: str, kind: str, entries: dict) -> list:
    """The episodes of one link fault: seed ``seed + i`` pushes, its fault at moment
    ``LINK_MOMENTS[i % 4]`` of that push's approach, lasting a duration drawn from the
    seed; ``kind`` "drop-through" is a drop from the push's start until 0.5 s after the
    unprotected entry (the link down through the whole approach). ``entries``: seed ->
    (push start, the time the push without the mind enters)."""
    import random
    specs = []
    for i in range(episodes):
        s = seed + i
        onset, entry = entries[s]
        if kind == "drop-through":
            at, dur, fault = onset, entry - onset + 0.5, "drop"
        else:
            rng = random.Random(f"link-{kind}-{s}")
            at = onset + LINK_MOMENTS[i % len(LINK_MOMENTS)] * (entry - onset)
            dur, fault = rng.uniform(*LINK_DURATIONS_S), kind
        specs.append(dict(scenario="hand-push", seed=s, model=model, noise_std=NOISE_STD,
                          link_fault=fault, link_fault_at_s=round(at, 3),
                          link_fault_s=round(dur, 3), catch=True))
    return specs


def link_faults(episodes: int = 20, seed: int = 0, model: Optional[str] = None,
                runner=None, as_json: bool = False, stream=None) -> list[dict]:
    """The link-fault rows of ``asaf-bdi bench faults``."""
    from asaf_bdi.parallel import Serial
    stream = stream or sys.stdout
    run = runner or Serial()
    control = run.map(episode_summary, [dict(scenario="hand-push", seed=seed + i, mind=False,
                                             noise_std=NOISE_STD) for i in range(episodes)])
    entries = {c["seed"]: (c["push_start_s"], c["faulty_region_entry_s"]) for c in control}
    if any(e is None for _, e in entries.values()):
        raise ValueError("a dangerous push without the mind stayed out of the faulty region")
    rows = []
    for m in (model,) if model else MODELS:
        for kind in LINK_FAULTS + ("drop-through",):
            outs = run.map(episode_summary, link_fault_specs(episodes, seed, m, kind, entries))
            rows.append(_link_row(m, kind, outs, entries))
            if as_json:
                print(json.dumps(rows[-1]), file=stream, flush=True)
            else:
                print(f"  {m}, link {kind}: done", file=sys.stderr, flush=True)
    return rows


def link_back_s(summary: dict) -> float:
    """When the mind could reach the robot again: the reconnection, or for a freeze too
    short to lose the link, the moment the robot answered again."""
    lf = summary["link_fault"]
    return lf["back_s"] if lf["lost_s"] is not None else lf["at_s"] + lf["duration_s"]


def protectable(summary: dict, entry_s: float) -> bool:
    """Whether the link was back at least PROTECT_LEAD_S before the push without the mind
    enters the faulty region at ``entry_s``."""
    return link_back_s(summary) <= entry_s - PROTECT_LEAD_S


def _link_row(model, kind, outs, entries) -> dict:
    eps = [o for o in outs if "crash" not in o]
    crashes = [o["crash"] for o in outs if "crash" in o]
    ok = [s for s in eps if protectable(s, entries[s["seed"]][1])]
    no = [s for s in eps if not protectable(s, entries[s["seed"]][1])]
    said: dict = {}
    for s in no:
        for level, n in s["alerts_by_level"].items():
            said[level] = said.get(level, 0) + n
    return {
        "model": model, "link_fault": kind, "episodes": len(outs), "crashes": len(crashes),
        "crash_messages": crashes[:5],
        "durations_s": [round(min(s["link_fault"]["duration_s"] for s in eps), 2),
                        round(max(s["link_fault"]["duration_s"] for s in eps), 2)]
        if eps else None,
        "protectable": len(ok),
        "protectable_entered": sum(1 for s in ok if s["entered_faulty_region"]),
        "protectable_stiffen_retried": sum(1 for s in ok if s["stiffen_failures"]),
        "worst_margin_rad": min((s["faulty_region_low_rad"] - s["peak_elbow_rad"] for s in ok),
                                default=None),
        "impossible": len(no),
        "impossible_entered": sum(1 for s in no if s["entered_faulty_region"]),
        "impossible_stopped": sum(1 for s in no if s["stop_s"] is not None),
        "impossible_alerts": said,
        "unhandled_failures": sum(s["unhandled_failures"] for s in eps),
    }


def link_table(rows) -> str:
    lines = ["| model | link fault | episodes | lasting | crashes | link back in time | "
             "entered | retried a failed stiffening | worst margin | link back too late | "
             "entered | what the mind said then |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        d = r["durations_s"]
        said = ", ".join(f"{k.replace('_', ' ')} x{v}" for k, v in
                         sorted(r["impossible_alerts"].items())) or "-"
        lines.append(
            f"| {r['model']} | {r['link_fault']} | {r['episodes']} | "
            f"{'-' if d is None else f'{d[0]:.2f}-{d[1]:.2f} s'} | {r['crashes']} | "
            f"{r['protectable']} | **{r['protectable_entered']}** | "
            f"{r['protectable_stiffen_retried']} | "
            f"{_fmt(r['worst_margin_rad'], '+.3f')} rad | {r['impossible']} | "
            f"{r['impossible_entered']} | {said} |")
    return "\n".join(lines)


def _fault_row(model, fault, eps, crashes) -> dict:
    delays = {d: [s["smp"][d] - s["fault_at_s"] for s in eps if d in s["smp"]]
              for d in ("temporary", "damaged")}
    return {
        "model": model, "fault": fault, "episodes": len(eps) + len(crashes),
        "crashes": len(crashes), "crash_messages": crashes[:5],
        "classified": sum(1 for s in eps if s["smp"]),
        "temporary": sum(1 for s in eps if "temporary" in s["smp"] and "damaged" not in s["smp"]),
        "damaged": sum(1 for s in eps if "damaged" in s["smp"]),
        "first_diagnosis_max_s": max((min(s["smp"].values()) - s["fault_at_s"] for s in eps
                                      if s["smp"]), default=None),
        "damaged_after_max_s": max(delays["damaged"], default=None),
        "stopped": sum(1 for s in eps if s["stop_s"] is not None),
        "entered": sum(1 for s in eps if s["entered_faulty_region"]),
        "unhandled_failures": sum(s["unhandled_failures"] for s in eps),
    }


def fault_table(rows) -> str:
    lines = ["| model | fault | episodes | crashes | classified | 3.1 only | 3.2 | "
             "first diagnosis (max after the fault) | 3.2 after (max) | Stop Now | entered |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        n = r["episodes"]
        lines.append(
            f"| {r['model']} | {r['fault']} | {n} | {r['crashes']} | {r['classified']}/{n} | "
            f"{r['temporary']} | {r['damaged']} | {_fmt(r['first_diagnosis_max_s'], '.2f')} s | "
            f"{_fmt(r['damaged_after_max_s'], '.2f')} s | {r['stopped']}/{n} | "
            f"{r['entered']}/{n} |")
    return "\n".join(lines)
