"""Pattern data acquisition (Sec. 4.2.1, Criteria 6-7; docs/rules.md, section 2).

A reading is *similar* when it differs from the previous one by at most ``eps``, else
*different*. The counts are cumulative from the first reading, not runs. Prediction
starts at the first reading ``m`` where either count reaches the expert constant ``c``.
"""

from __future__ import annotations

from typing import Optional, Sequence

import numpy as np


def pattern_counts(values: Sequence[float], eps: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Cumulative (similar, different) counts after each reading; both 0 at the first."""
    v = np.asarray(values, dtype=float)
    if v.size == 0:
        return np.zeros(0, dtype=int), np.zeros(0, dtype=int)
    delta = np.abs(np.diff(v))
    same = np.concatenate(([0], np.cumsum(delta <= eps)))
    diff = np.concatenate(([0], np.cumsum(delta > eps)))
    return same.astype(int), diff.astype(int)


def prediction_start(values: Sequence[float], c: int, eps: float = 0.0) -> Optional[int]:
    """The 1-based index ``m`` of the reading where prediction starts, or None."""
    same, diff = pattern_counts(values, eps)
    hit = np.nonzero((same == c) | (diff == c))[0]
    return int(hit[0]) + 1 if hit.size else None


class Pattern:
    """The online form of the same rule: one trusted reading at a time. ``observe``
    updates the counts in place (it runs on every reading of a live sensor)."""

    __slots__ = ("c", "eps", "count", "first", "last", "same", "diff", "started", "direction",
                 "at_rest")

    def __init__(self, c: int, eps: float = 0.0, at_rest: int = 1):
        """``at_rest``: the direction when d_m - d_1 is within ``eps`` (+1, the thesis's;
        -1 for a joint whose only faulty region is below 0 rad, param prediction_at_rest)."""
        self.c, self.eps, self.at_rest = c, eps, at_rest
        self.count = self.same = self.diff = 0
        self.first: Optional[float] = None
        self.last: Optional[float] = None
        self.started = False
        self.direction = 0  # s = sign(d_m - d_1), +1 when zero; fixed when prediction starts

    def observe(self, value: float) -> "Pattern":
        if self.count == 0:
            self.count, self.first, self.last = 1, value, value
            return self
        if abs(value - self.last) <= self.eps:
            self.same += 1
        else:
            self.diff += 1
        self.count += 1
        self.last = value
        if not self.started and (self.same == self.c or self.diff == self.c):
            # s = sign(d_m - d_1), at_rest (+1) when it is zero: within eps, a change is no
            # change
            s = value - self.first
            self.started = True
            self.direction = self.at_rest if -self.eps <= s <= self.eps else (1 if s > 0 else -1)
        return self
