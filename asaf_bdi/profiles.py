"""Profiles: which shipped plans a run uses for its pain model, named so that a run can
say which it was (its header, its summary and the database's ``runs.profile``).

- ``thesis``: the thesis's responses exactly (plans/spd.plan, plans/pain_matrix.plan),
  at the thesis's 0.52 s sampling (Table 6.10). ``asaf-bdi replay`` uses it by default:
  its job is to reproduce the thesis's trials.
- ``protective``: the configuration that protected the simulated arm best when it was
  measured (``asaf-bdi bench safety``): the AND-OR reflex, paced alerts and, for the
  Pain Matrix, a Booster that lets it act before entry, at the robot's own sensor rate.
  ``asaf-bdi run`` uses it by default.

A plan file the user names replaces the profile's plan; the run then reports the
profile ``custom`` with the file's name.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Optional

from .resources import shipped


@dataclass(frozen=True)
class Profile:
    name: str
    plans: dict  # model -> shipped plan file
    sampling_s: Optional[float]  # None: the robot's own sensor period
    doc: str

    def plan(self, model: str) -> Path:
        return shipped("plans", self.plans[model])


PROFILES = {
    "thesis": Profile("thesis", {"spd": "spd.plan", "pain_matrix": "pain_matrix.plan"}, 0.52,
                      "the thesis's responses at its 0.52 s sampling"),
    "protective": Profile("protective", {"spd": "protective_spd.plan",
                                         "pain_matrix": "protective_pain_matrix.plan"}, None,
                          "the AND-OR reflex and paced alerts at the robot's sensor rate"),
}


class ProfileError(ValueError):
    """An unknown profile."""


def profile(name: str) -> Profile:
    try:
        return PROFILES[name]
    except KeyError:
        raise ProfileError(f"unknown profile {name!r}; choose {', '.join(PROFILES)}") from None

