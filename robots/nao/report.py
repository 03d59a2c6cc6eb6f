"""What `asaf-bdi run` writes into --out for an episode: the summary, a plot of the elbow
(its true angle, the sensor's readings, the faulty region and what the mind did), and,
when the run was stored, the thesis-style tables of asaf_bdi.report."""

from __future__ import annotations

import json
from pathlib import Path

from asaf_bdi.plot import figure, label, moments


def plot_episode(outcome, path: Path) -> Path:
    with figure(path) as (_, ax):
        _draw_episode(ax, outcome.summary, outcome)
    return path


def _draw_episode(ax, s: dict, outcome) -> None:
    ax.plot([a[0] for a in outcome.path], [a[1] for a in outcome.path], color="black", lw=1.5,
            label="elbow (true angle)")
    ax.plot([a[0] for a in outcome.angles], [a[2] for a in outcome.angles], ".", ms=4,
            color="tab:blue", alpha=0.7, label="sensor readings")
    warned = [(p["time"], p["value"]) for r in outcome.records if r["warning"] != "none"
              for p in r["predictions"]]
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
    label(ax, "time (s)", "RElbowRoll (rad)",
          f"{s['scenario']}, seed {s['seed']}, sampling {s['sampling_s']:g} s, {mind}",
          loc="lower right")


def write_episode_report(outcome, out: Path, db=None) -> list[Path]:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    files = [out / "summary.json"]
    files[0].write_text(json.dumps(outcome.summary, indent=2))
    files.append(plot_episode(outcome, out / "elbow.png"))
    run_id = outcome.summary.get("run_id")
    if db is not None and run_id is not None:
        from asaf_bdi.report import write_report
        files += write_report(db, db.run(str(run_id)), out)
    return files


def plot_empathy(outcome, path: Path) -> Path:
    """The Mediator's shoulder as its own sensor read it, the Observer's projection of it,
    the faulty region's thresholds, and when each robot warned, decided and resisted."""
    with figure(path) as (_, ax):
        _draw_empathy(ax, outcome.summary, outcome)
    return path


def _draw_empathy(ax, s: dict, outcome) -> None:
    ax.plot([t for t, _ in outcome.path], [a for _, a in outcome.path], color="black", lw=1.5,
            label="Mediator's shoulder (true angle)")
    seen = [(r["time"], r["value"]) for r in outcome.observer if r["belief"] == "current"]
    if seen:
        ax.plot(*zip(*seen), ".", ms=4, color="tab:blue", alpha=0.7,
                label="Observer's projection (camera)")
    special = [r["time"] for r in outcome.observer if r["belief"] == "special"]
    for i, t in enumerate(special):
        ax.axvline(t, color="grey", lw=0.5, alpha=0.5, label="special frame" if i == 0 else None)
    ax.axhline(s["faulty_region_rad"], color="red", lw=1,
               label=f"faulty region from {s['faulty_region_rad']:+.4f} rad")
    moments(ax, s, (("observer_first_warning_s", "Observer warned", "tab:orange"),
                    ("observer_stop_s", "Observer: Stop Now", "tab:purple"),
                    ("mediator_resisted_s", "Mediator resisted", "tab:green"),
                    ("mediator_faulty_entry_s", "Mediator entered the region", "red"),
                    ("unattended_entry_s", "entry if nobody responded", "tab:pink")))
    booster = f", Booster {s['booster']}" if s.get("booster") else ""
    label(ax, "time (s)", "RShoulderPitch (rad)",
          f"{s['setting']} setting, arm moved {s['direction']}, {s['model']}{booster}, "
          f"seed {s['seed']}")
