"""Faulty joint regions, pain regions and intensity levels (Sec. 3.3-3.4, Criterion 3;
docs/rules.md, sections 4-5), and the dictionary of synthetic pain (Table 3.1)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

LEVELS = ("none", "slight", "moderate", "severe")  # Criterion 3, in rising order


@dataclass(frozen=True)
class Thresholds:
    """low < medium < high, as magnitudes, for one side of a joint."""

    low: float
    medium: float
    high: float


@dataclass(frozen=True)
class FaultyRegion:
    """A joint's faulty region: thresholds for positive and/or negative values."""

    joint: str
    positive: Optional[Thresholds] = None
    negative: Optional[Thresholds] = None

    def side(self, x: float) -> Optional[Thresholds]:
        return self.positive if x >= 0 else self.negative


def pain_region(x: float, region: FaultyRegion) -> int:
    """SPD pain region (docs/rules.md §5): 1 if |x| <= low, 2 above low, 3 above medium."""
    # FaultyRegion.side, written out: this runs for every prediction of every reading
    if x >= 0:
        th, m = region.positive, x
    else:
        th, m = region.negative, -x
    if th is None:
        return 1
    return 3 if m > th.medium else 2 if m > th.low else 1


def intensity(x: float, region: FaultyRegion) -> str:
    """Criterion 3: None up to low, Slight above low, Moderate above medium, Severe above high."""
    th = region.side(x)
    if th is None:
        return "none"
    m = abs(x)
    if m > th.high:
        return "severe"
    if m > th.medium:
        return "moderate"
    if m > th.low:
        return "slight"
    return "none"


def pm_danger(x: float, region: FaultyRegion) -> str:
    """Pain Matrix danger zone of a prediction (docs/rules.md §8): low in (medium, high], medium above."""
    th = region.side(x)
    if th is None:
        return "none"
    m = abs(x)
    return "medium" if m > th.high else "low" if m > th.medium else "none"


@dataclass(frozen=True)
class PainKind:
    code: str
    pain_class: str  # PP | IP | SMP (Criterion 2)
    levels: tuple[str, ...]
    meaning: str

    def clip(self, level: str) -> str:
        """The nearest level this kind of pain may take (Table 3.1): PP never exceeds Slight."""
        allowed = [LEVELS.index(lv) for lv in self.levels]
        want = LEVELS.index(level)
        best = min(allowed, key=lambda a: (abs(a - want), a))
        return LEVELS[best]


class PainDictionary:
    """Table 3.1 / Table 5.3, as declared with ``pain`` in the plans."""

    def __init__(self, kinds):
        self.kinds = {k.code: k for k in kinds}
        self._clipped: dict = {}  # (code, level) -> (class, clipped level)

    def evoke(self, code: str, level: str) -> dict:
        """A new pain entry ``{"class", "code", "level"}``: the level clipped to the kind's."""
        known = self._clipped.get((code, level))
        if known is None:
            kind = self.kinds[code]
            known = self._clipped[(code, level)] = (kind.pain_class, kind.clip(level))
        return {"class": known[0], "code": code, "level": known[1]}

    def __contains__(self, code: str) -> bool:
        return code in self.kinds
