"""Pattern data acquisition (Sec. 4.2.1, Criteria 6-7; Sec. 2 of the ASAF rules).

A reading is *similar* when it differs from the previous one by at most ``eps``, else
*different*. The counts are cumulative from the first reading, not runs. Prediction
starts at the first reading ``m`` where either count reaches the expert constant ``c``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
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


@dataclass(frozen=True)
class Pattern:
    """The online form of the same rule: one trusted reading at a time."""

    c: int
    eps: float = 0.0
    count: int = 0
    first: Optional[float] = None
    last: Optional[float] = None
    same: int = 0
    diff: int = 0
    started: bool = False
    direction: int = 0  # s = sign(d_m - d_1), +1 when zero; fixed when prediction starts

    def observe(self, value: float) -> "Pattern":
        if self.count == 0:
            return replace(self, count=1, first=value, last=value)
        similar = abs(value - self.last) <= self.eps
        same = self.same + (1 if similar else 0)
        diff = self.diff + (0 if similar else 1)
        nxt = replace(self, count=self.count + 1, last=value, same=same, diff=diff)
        if not self.started and (same == self.c or diff == self.c):
            s = np.sign(value - self.first)
            nxt = replace(nxt, started=True, direction=int(s) if s != 0 else 1)
        return nxt
