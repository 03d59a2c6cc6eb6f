"""The worst-case reach of a joint: the percept of the AND-OR reflex (Sec. 4.1.3).

The thesis's Robot Mind has a reflex for changes that come too fast for its slow path:
the AND-OR logic then acts on the current belief and the intentions already held,
without waiting for the prediction to confirm. This project asks when that is needed
the way speed-and-separation monitoring (ISO/TS 15066) does: not "where does the last
reading extrapolate to" but "where *can* the joint be before the mind can next act".

From the last trusted reading ``d`` and the joint's velocity ``v``, the joint may keep
speeding up at no more than ``acceleration`` until it reaches ``speed``; the time it
has is ``within_s = sampling period + actuation latency`` (the next reading, then the
motors taking hold). The reach on each side is ``d`` plus that worst-case travel plus
``margin``. docs/asaf.md ("The AND-OR reflex") states the rule; the bounds are params
of plans/reflex.plan, with the measurements they come from.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple, Optional

from .regions import FaultyRegion, pain_region


@dataclass(frozen=True)
class ReachBounds:
    """What the joint can do before the mind next acts (params of plans/reflex.plan)."""

    acceleration: float  # rad/s^2: the largest speed-up a push gives the joint
    speed: float  # rad/s: the fastest a push moves the joint
    latency_s: float  # s: from the stiffness command to the joint held
    margin: float  # rad: added to the reach (sensor quantum, noise)
    velocity_window_s: float  # s: the velocity is taken over at least this long
    # rad beyond the worst-case travel from the last trusted reading at which a reading is
    # impossible, and so special (a spike)
    impossible_margin: float = 0.05
    # rad: the least motion a reading that stays the same can hide (noise, a quantum)
    stuck_margin: float = 0.01


class Reach(NamedTuple):
    angle: float  # the worst-case reach on the more dangerous side
    within_s: float
    region: int  # the SPD pain region of ``angle`` (1 outside, 2 past low, 3 past medium)
    velocity: float  # rad/s, as estimated from the trusted readings


def worst_travel(speed_now: float, acceleration: float, top_speed: float, within: float) -> float:
    """How far a joint moving at ``speed_now`` (>= 0) can go in ``within`` seconds when it
    speeds up at ``acceleration`` until ``top_speed`` (a faster joint keeps its speed)."""
    v = max(0.0, speed_now)
    if v >= top_speed or acceleration <= 0:
        return v * within
    t_top = (top_speed - v) / acceleration
    if t_top >= within:
        return v * within + 0.5 * acceleration * within * within
    return v * t_top + 0.5 * acceleration * t_top * t_top + top_speed * (within - t_top)


def velocity(times: list, values: list, window_s: float, end: Optional[int] = None) -> float:
    """The joint's velocity over the last ``window_s`` of trusted readings (at least the
    last two); 0 with fewer than two. ``end``: as if the lists ended there (``end``
    readings), without copying them."""
    n = len(values) if end is None else end
    if n < 2:
        return 0.0
    t_end = times[n - 1]
    i = n - 2  # the reading the velocity is taken from: the latest a window before
    while i > 0 and t_end - times[i] < window_s:
        i -= 1
    dt = t_end - times[i]
    return (values[n - 1] - values[i]) / dt if dt > 0 else 0.0


def span(value: float, v: float, bounds: ReachBounds, within: float,
         slack: float) -> tuple[float, float]:
    """(lowest, highest) a joint at ``value`` moving at ``v`` can be after ``within``
    seconds at the bounds, widened by ``slack`` on each side."""
    return (value - worst_travel(-v, bounds.acceleration, bounds.speed, within) - slack,
            value + worst_travel(v, bounds.acceleration, bounds.speed, within) + slack)


def reach(value: float, v: float, bounds: ReachBounds, period_s: float,
          region: FaultyRegion) -> Reach:
    """The worst-case reach of a joint at ``value`` moving at ``v`` within one sampling
    period plus the actuation latency."""
    within = period_s + bounds.latency_s
    down, up = span(value, v, bounds, within, bounds.margin)
    r_up, r_down = pain_region(up, region), pain_region(down, region)
    if r_up > r_down or (r_up == r_down and v >= 0):
        return _reach(Reach, (up, within, r_up, v))
    return _reach(Reach, (down, within, r_down, v))


_reach = tuple.__new__  # a Reach made without its generated __new__'s Python call


def period_of(times: list, sampling_s: Optional[float]) -> float:
    """The time until the next reading: the configured sampling, else the last gap."""
    if sampling_s:
        return sampling_s
    if len(times) >= 2 and times[-1] > times[-2]:
        return times[-1] - times[-2]
    return 0.0
