"""What `asaf-bdi run` writes into --out for a simulated episode of any robot: the
summary, a plot of the scenario's joint (its true angle, the sensor's readings, the
faulty region and what the mind did) above the mind's attention over time (its CDV, the
awareness region and when it was constrained), and, when the run was stored, the
thesis-style tables of asaf_bdi.report."""

from __future__ import annotations

import json
from pathlib import Path

from .plot import figure, label, moments


def plot_episode(outcome, path: Path) -> Path:
    """The scenario's joint above the mind's attention, from the outcome's series (bounded
    however long the run: asaf_bdi.plugins.series)."""
    if not outcome.series.get("attention"):  # no mind: nothing attended
        with figure(path) as (_, ax):
            _draw_episode(ax, outcome.summary, outcome)
        return path
    with figure(path, nrows=2, figsize=(8, 6.5), sharex=True,
                gridspec_kw={"height_ratios": [2.2, 1]}) as (_, (ax, att)):
        _draw_episode(ax, outcome.summary, outcome)
        ax.set_xlabel("")
        _draw_attention(att, outcome)
    return path


def _draw_attention(ax, outcome) -> None:
    """The CDV after every reading of every monitored joint, its region on the right,
    the constrained stretches shaded, and the shifts the plans made marked."""
    points = sorted(outcome.series["attention"], key=lambda p: (p[0], p[1]))
    times = [p[0] for p in points]
    ax.step(times, [p[2] for p in points], where="post", color="tab:blue", lw=1.2,
            label="CDV")
    start = None
    for p in points + [None]:
        constrained = p is not None and p[3]
        if constrained and start is None:
            start = p[0]
        elif not constrained and start is not None:
            end = p[0] if p is not None else times[-1]
            ax.axvspan(start, end, color="tab:red", alpha=0.12,
                       label="constrained" if not any(
                           p.get_label() == "constrained" for p in ax.patches) else None)
            start = None
    marks = {"mind.explore": ("o", "tab:green", "explored"),
             "mind.shift_attention": ("s", "tab:orange", "focused on a body part"),
             "mind.constrain": ("v", "tab:red", "constrained"),
             "mind.release": ("^", "tab:purple", "released")}
    made = list(outcome.series["marks"])
    for name, (marker, color, text) in marks.items():
        at = [(t, cdv) for t, cdv, done in made if done == name]
        if at:
            ax.plot(*zip(*at), marker, color=color, ms=5, ls="none", label=text)
    top = 215  # room above the six regions for the legend
    ax.set_ylim(0, top)
    for edge in range(24, 145, 24):
        ax.axhline(edge + 0.5, color="grey", lw=0.4, alpha=0.5)
    right = ax.twinx()
    right.set_ylim(0, top)
    right.set_yticks([12 + 24 * k for k in range(6)], [f"region {k + 1}" for k in range(6)],
                     fontsize=7)
    joints = sorted({p[1] for p in points})
    label(ax, "time (s)", "CDV", f"attention (joints monitored: {', '.join(joints)})",
          legend=6, loc="upper left")
    ax.legend(fontsize=6, loc="upper left", ncol=3)
    ax.set_yticks([0, 48, 96, 144])


def _draw_episode(ax, s: dict, outcome) -> None:
    ax.plot([a[0] for a in outcome.path], [a[1] for a in outcome.path], color="black", lw=1.5,
            label=f"{s.get('joint', 'joint')} (true angle)")
    ax.plot([a[0] for a in outcome.angles], [a[2] for a in outcome.angles], ".", ms=4,
            color="tab:blue", alpha=0.7, label="sensor readings")
    warned = list(outcome.series.get("warned", {}).get(s.get("joint"), ()))
    if warned:
        ax.plot(*zip(*warned), "x", color="tab:orange", ms=4, alpha=0.6,
                label="predictions of the readings that warned")
    lo = min(a[1] for a in outcome.path) if outcome.path else 0.0
    hi = max(s["peak_elbow_rad"], s["faulty_region_low_rad"])
    ax.set_ylim(lo - 0.15, hi + 0.3)
    ax.axhline(s["faulty_region_low_rad"], color="red", lw=1,
               label=f"faulty region from {s['faulty_region_low_rad']:g} rad")
    moments(ax, s, (("push_start_s", "push starts", "tab:green"),
                    ("first_warning_s", "first warning", "tab:orange"),
                    ("stiffened_s", "arm stiffened", "tab:purple"),
                    ("faulty_region_entry_s", "entered the region", "red")))
    mind = f"mind on ({s['model']}, {s['predictor']})" if s["mind"] else "no mind"
    label(ax, "time (s)", f"{s.get('joint', 'joint')} (rad)",
          f"{s['scenario']}, seed {s['seed']}, sampling {s['sampling_s']:g} s, {mind}",
          loc="lower right")


def plot_other_joint(outcome, joint: str, path: Path) -> Path:
    """Another monitored joint: the mind's readings of it, the readings that warned with
    their predictions, and its faulty region where the readings come near it."""
    s = outcome.summary
    seen = s["other_joints"][joint]
    with figure(path) as (_, ax):
        true = [(t, v) for t, v, special in outcome.series["readings"].get(joint, ())
                if v is not None and not special]
        if true:
            ax.plot(*zip(*true), ".", ms=4, color="tab:blue", alpha=0.7,
                    label="sensor readings")
        warned = list(outcome.series["warned"].get(joint, ()))
        if warned:
            ax.plot(*zip(*warned), "x", color="tab:orange", ms=4, alpha=0.6,
                    label="predictions of the readings that warned")
        values = [v for _, v in true]
        far = []
        for low in seen.get("faulty_region_lows_rad", ()):
            if values and not min(values) - 0.5 <= low <= max(values) + 0.5:
                far.append(f"{low:.4g}")  # drawn, it would flatten the readings
                continue
            ax.axhline(low, color="red", lw=1, label=f"faulty region from {low:g} rad")
        if seen["first_warning_s"] is not None:
            ax.axvline(seen["first_warning_s"], color="tab:orange", ls="--", lw=1,
                       label="first warning")
        label(ax, "time (s)", f"{joint} (rad)",
              f"{joint}, also monitored: {seen['readings']} readings, "
              f"{seen['in_region_readings']} in its faulty region", loc="best")
        if far:
            ax.text(0.01, 0.95, f"its faulty region, from {' and '.join(far)} rad, is off "
                    f"this plot", transform=ax.transAxes, fontsize=7, color="red")
    return path


def write_episode_report(outcome, out: Path, db=None) -> list[Path]:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    files = [out / "summary.json"]
    files[0].write_text(json.dumps(outcome.summary, indent=2))
    # the plot is named after the scenario's joint, e.g. RElbowRoll.png
    files.append(plot_episode(outcome, out / f"{outcome.summary.get('joint', 'joint')}.png"))
    for joint in outcome.summary.get("other_joints", {}):  # each other monitored joint
        files.append(plot_other_joint(outcome, joint, out / f"{joint}.png"))
    run_id = outcome.summary.get("run_id")
    if db is not None and run_id is not None:
        from .report import write_report
        files += write_report(db, db.run(str(run_id)), out)
    return files
