"""Special beliefs and Sensory Malfunction Pain (Sec. 3.2.3, Table 3.2 "Special Cases";
docs/rules.md, section 7).

A reading is *special* when the sensor could not have produced it: not a finite number
or missing, outside the joint's mechanical range by more than a tolerance, faster than
the joint's motor can move since the last trusted reading, or stuck while the joint is
commanded to move. A special reading is never fed to prediction as truth; the mind goes
on from the last trusted one. SMP 3.1 (abnormal function, temporary) is raised for an
isolated special reading, SMP 3.2 (damaged sensor) once they persist.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional


@dataclass(frozen=True)
class SensorLimits:
    """What a joint sensor can report (configured per joint; see data/joints.yaml)."""

    lower: Optional[float] = None
    upper: Optional[float] = None
    tolerance: float = 0.1  # rad beyond the mechanical range still taken as a reading
    max_speed: Optional[float] = None  # rad/s the motor can reach
    stuck_after: int = 5  # identical readings while commanded to move


def why_special(value, time: float, last_value: Optional[float], last_time: Optional[float],
                limits: SensorLimits, commanded_moving: bool = False,
                identical_run: int = 0, noise: float = 0.0) -> Optional[str]:
    """The reason a reading cannot be true, or None when it can. ``noise``: the change two
    true readings of a still joint may show (the Robot Mind gives twice the similarity
    epsilon: each reading lies within it of the truth): the motor's speed limit is judged
    beyond it, so a noisy sensor read fast is not taken as too fast."""
    if value is None:
        return "missing: the sensor gave no reading"
    if not isinstance(value, (int, float)) or not math.isfinite(value):
        return "not a finite number"
    if limits.lower is not None and value < limits.lower - limits.tolerance:
        return f"below the joint's range ({limits.lower:g} rad)"
    if limits.upper is not None and value > limits.upper + limits.tolerance:
        return f"above the joint's range ({limits.upper:g} rad)"
    if limits.max_speed is not None and last_value is not None and last_time is not None:
        dt = time - last_time
        if dt > 0 and abs(value - last_value) > limits.max_speed * dt + noise:
            return f"moved faster than {limits.max_speed:g} rad/s"
    if commanded_moving and identical_run >= limits.stuck_after:
        return "stuck while the joint is commanded to move"
    return None


@dataclass(frozen=True)
class Malfunction:
    code: str  # 3.1 | 3.2
    level: str
    diagnosis: str  # temporary | damaged


def diagnose(consecutive: int, persistent_after: int) -> Malfunction:
    """SMP from the number of consecutive special readings (this one included):
    isolated -> 3.1 slight, temporary; ``persistent_after`` or more -> 3.2 moderate,
    damaged; twice that -> 3.2 severe."""
    if consecutive >= 2 * persistent_after:
        return Malfunction("3.2", "severe", "damaged")
    if consecutive >= persistent_after:
        return Malfunction("3.2", "moderate", "damaged")
    return Malfunction("3.1", "slight", "temporary")
