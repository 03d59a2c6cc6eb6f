"""The NAO's own report: the empathy scenario's plot (`asaf-bdi run --scenario
empathy`). A simulated episode's report is the framework's (asaf_bdi/episode_report.py)."""

from __future__ import annotations

from pathlib import Path

from asaf_bdi.plot import figure, label, moments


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
