"""Self-generated faulty regions (Sec. 3.3: regions "generated and configured autonomously
by the robot framework itself"; Sec. 3.4.2: an "internal threshold value, which is set by
the Robot Mind"). ``asaf-bdi calibrate`` asks a robot to move a joint slowly towards
each end of its range and past it (the plugin's ``sweep``), and finds where the joint's
limit shows in its own readings:

- while the joint moves freely (from 20% to 60% of the way to the end) it trails its
  command by a steady lag;
- **low**: the first reading at which the lag grows beyond the free lag by more than the
  tolerance (twice the sensor's quantum, or three times the free lag's own spread when
  that is larger): the joint has begun to resist its motor;
- **medium**: the furthest reading the joint reached, its command going on past it: the
  limit itself (as the NAO elbow's expert region puts *medium* at the joint's limit);
- **high**: as far past the limit as *low* lies before it.

An end yields a region only on its own side of zero (an upper limit above 0, a lower
limit below it): a region's thresholds are magnitudes on one side (docs/rules.md,
section 5). The result is stored in the database with its provenance (``calibrations``,
name ``thresholds:ROBOT``), and ``asaf-bdi run --thresholds self`` and ``bench safety
--thresholds self`` use it in place of the expert's regions; the run's entries into the
faulty region are still measured against the robot's expert region.
"""

from __future__ import annotations

import statistics
import time
from typing import Optional

from .plugins.protocol import Sweep

SWEEP_SPEED_RAD_S = 0.1  # slow enough that the free lag is steady on both shipped robots
# the part of an end's travel where the joint moves freely, its start-up over: from 20%
# to 60% of the way
FREE_PART = (0.2, 0.6)


class CalibrationError(Exception):
    """A sweep the calibration cannot read a region from; the message says why."""


def region_of(sweep: Sweep) -> dict:
    """The faulty region one sweep shows (module docstring), with what it was read from."""
    d = 1.0 if sweep.end == "upper" else -1.0
    if len(sweep.angles) < 20:
        raise CalibrationError(f"{sweep.joint} {sweep.end}: {len(sweep.angles)} samples; "
                               f"a sweep needs at least 20")
    c = [d * v for v in sweep.commands]
    x = [d * v for v in sweep.angles]
    start, end = c[0], d * (sweep.declared[1] if d > 0 else sweep.declared[0])
    lo, hi = (start + f * (end - start) for f in FREE_PART)
    free = [ci - xi for ci, xi in zip(c, x) if lo <= ci <= hi]
    if len(free) < 10:
        raise CalibrationError(f"{sweep.joint} {sweep.end}: the sweep starts too close to "
                               f"the end of the range to see the joint move freely")
    lag = statistics.median(free)
    tol = max(2 * sweep.quantum, 3 * (max(free) - min(free)))
    reached = max(x)
    onset = next((xi for ci, xi in zip(c, x) if ci - xi - lag > tol and xi > start), None)
    if onset is None or reached < start + 2 * sweep.quantum:
        raise CalibrationError(f"{sweep.joint} {sweep.end}: the joint followed its command "
                               f"to the sweep's end; no limit showed")
    low = min(onset, reached - 2 * sweep.quantum)
    high = reached + (reached - low)
    return {"joint": sweep.joint, "end": sweep.end,
            "side": "positive" if d > 0 else "negative",
            "low": round(d * low, 6), "medium": round(d * reached, 6),
            "high": round(d * high, 6),
            "evidence": {"samples": len(sweep.angles), "free_lag_rad": round(lag, 6),
                         "tolerance_rad": round(tol, 6), "quantum_rad": sweep.quantum,
                         "declared_range": list(sweep.declared)}}


def calibrate(robot_name: str, joints=None, seed: int = 0,
              speed_rad_s: float = SWEEP_SPEED_RAD_S) -> dict:
    """Sweep each joint (default: those the robot's manifest gives a faulty region) to
    both ends and read its regions. Returns the calibration as it is stored: regions by
    joint, the ends that gave none and why, and its provenance."""
    from .plugins import episode
    bot = episode.robot(robot_name)
    sweep = getattr(bot.plugin, "sweep", None)
    if sweep is None:
        raise CalibrationError(f"the {robot_name} robot cannot sweep its joints (its plugin "
                               f"has no sweep); its regions are the expert's only")
    declared = bot.manifest.get("joints") or {}
    if not joints:
        joints = [j for j, spec in declared.items() if (spec or {}).get("faulty_region")]
    for j in joints:
        if j not in declared:
            raise CalibrationError(f"the {robot_name} robot has no joint {j!r}; its joints: "
                                   f"{', '.join(declared)}")
    regions: dict = {}
    skipped: list = []
    for j in joints:
        for end in ("upper", "lower"):
            s = sweep(j, end, speed_rad_s=speed_rad_s, seed=seed)
            limit = s.declared[1] if end == "upper" else s.declared[0]
            if (limit > 0) != (end == "upper"):
                skipped.append({"joint": j, "end": end,
                                "why": f"its limit {limit:+g} rad lies on the other side of "
                                       f"0: no region of one side can hold it"})
                continue
            regions.setdefault(j, []).append(region_of(s))
    return {"robot": robot_name, "regions": regions, "skipped": skipped,
            "provenance": {"method": "sweep", "speed_rad_s": speed_rad_s, "seed": seed,
                           "made": time.time(), "by": f"asaf-bdi {_version()}"}}


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version
    try:
        return version("asaf-bdi")
    except PackageNotFoundError:
        return "(source)"


def stored_name(robot_name: str) -> str:
    return f"thresholds:{robot_name}"


def regions_of(calibration: dict) -> dict:
    """The stored calibration's regions as ``episode.Mind.regions``: joint -> a list of
    (side, low, medium, high)."""
    return {j: [(r["side"], r["low"], r["medium"], r["high"]) for r in rs]
            for j, rs in calibration["regions"].items()}


def load(db, robot_name: str) -> Optional[dict]:
    return db.calibration(stored_name(robot_name)) if db is not None else None
