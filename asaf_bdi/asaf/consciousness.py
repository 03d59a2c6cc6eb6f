"""Consciousness direction (Sec. 4.1.1, Fig. 4.2; docs/rules.md, section 9).

The CDV is an integer; awareness regions are CDV ranges (six of width 24 by default:
1-3 subjective, body parts; 4-6 objective, the robot and the world). Initially the CDV
is random (seeded) or preset; unconstrained, attention may be anywhere; constrained, it
is locked on region 1, the highest subjective level.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class AwarenessRegion:
    number: int
    name: str
    cdv_from: int
    cdv_to: int


DEFAULT_REGIONS = (  # Fig. 4.2, equal widths of 24
    AwarenessRegion(1, "Upper Limit Subjective", 1, 24),
    AwarenessRegion(2, "Lower Limit Subjective", 25, 48),
    AwarenessRegion(3, "Left Border Subjective-Objective", 49, 72),
    AwarenessRegion(4, "Right Border Subjective-Objective", 73, 96),
    AwarenessRegion(5, "Lower Limit Objective", 97, 120),
    AwarenessRegion(6, "Upper Limit Objective", 121, 144),
)


class ConsciousnessDirection:
    def __init__(self, regions=DEFAULT_REGIONS):
        self.regions = tuple(sorted(regions, key=lambda r: r.cdv_from)) or DEFAULT_REGIONS
        self.by_number = {r.number: r for r in self.regions}

    @property
    def cdv_range(self) -> tuple[int, int]:
        return self.regions[0].cdv_from, self.regions[-1].cdv_to

    def region_of(self, cdv: int) -> int:
        for r in self.regions:
            if r.cdv_from <= cdv <= r.cdv_to:
                return r.number
        spans = ", ".join(f"{r.cdv_from}-{r.cdv_to}" for r in self.regions)
        raise ValueError(f"CDV {cdv} is in no awareness region (the regions cover {spans})")

    def random_cdv(self, rng) -> int:
        """A CDV drawn uniformly from the values the regions cover (one draw, however
        far apart declared regions lie)."""
        lo, hi = self.cdv_range
        sizes = [r.cdv_to - r.cdv_from + 1 for r in self.regions]
        if sum(sizes) == hi - lo + 1:  # no gaps: one draw over the whole range
            return rng.randint(lo, hi)
        k = rng.randrange(sum(sizes))
        for r, size in zip(self.regions, sizes):
            if k < size:
                return r.cdv_from + k
            k -= size
        raise AssertionError("unreachable: k < sum(sizes)")

    def cdv_for(self, region: int) -> int:
        """The CDV that focuses a region: its upper end (Table 6.82 sets 24 for region 1)."""
        return self.by_number[region].cdv_to
