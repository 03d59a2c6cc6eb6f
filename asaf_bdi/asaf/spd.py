"""Simplified Pain Detection (Sec. 3.4.1, Table 3.2; docs/rules.md, section 6).

For each reading from the prediction start on:
1. the current reading in pain region >= 2: Inflammatory Pain, warning In Pain;
2. else the first prediction in region >= 2: Proprioceptive Pain, danger interval 1,
   warning Next Pain;
3. else a later prediction j in region >= 2: Proprioceptive Pain, interval j (the first),
   warning Future Pain;
4. else no danger.
In Pain and Next Pain recommend Stop Now; Future Pain recommends Alert Future.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

from .regions import FaultyRegion, PainDictionary, intensity, pain_region

CURRENT_PAIN = "2.2"  # IP, real hardware damage (Table 3.1)
PREDICTED_PAIN = "1.0"  # PP, potential damage (Table 3.1)


@dataclass(frozen=True)
class SpdResult:
    warning: str  # none | future_pain | next_pain | in_pain
    interval: Optional[int]  # danger interval j of the prediction, when predicted
    pain: tuple  # pain dicts {"class", "code", "level"}


def assess(current: float, predictions, region: FaultyRegion, pains: PainDictionary) -> SpdResult:
    if pain_region(current, region) >= 2:
        return SpdResult("in_pain", None,
                         (pains.evoke(CURRENT_PAIN, intensity(current, region)),))
    for j, p in enumerate(predictions, start=1):
        if pain_region(p, region) >= 2:
            warning = "next_pain" if j == 1 else "future_pain"
            return SpdResult(warning, j, (pains.evoke(PREDICTED_PAIN, intensity(p, region)),))
    return SpdResult("none", None, ())
