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

from typing import NamedTuple, Optional

from .regions import FaultyRegion, PainDictionary, intensity, pain_region

CURRENT_PAIN = "2.2"  # IP, real hardware damage (Table 3.1)
PREDICTED_PAIN = "1.0"  # PP, potential damage (Table 3.1)


class SpdResult(NamedTuple):
    warning: str  # none | future_pain | next_pain | in_pain
    interval: Optional[int]  # danger interval j of the prediction, when predicted
    pain: tuple  # pain dicts {"class", "code", "level"}


NO_DANGER = SpdResult("none", None, ())


def assess(current: float, predictions, region: FaultyRegion, pains: PainDictionary) -> SpdResult:
    return decide(current, pain_region(current, region), predictions,
                  [pain_region(p, region) for p in predictions], region, pains)


def decide(current: float, current_region: int, predictions, regions, region: FaultyRegion,
           pains: PainDictionary) -> SpdResult:
    """The same decision from the pain regions already found: ``current_region`` of the
    current reading, ``regions[j - 1]`` of prediction j (the Robot Mind finds them once
    for its record and for this)."""
    if current_region >= 2:
        return _result(SpdResult, ("in_pain", None,
                                   (pains.evoke(CURRENT_PAIN, intensity(current, region)),)))
    for i in range(len(regions)):
        if regions[i] >= 2:
            return _result(SpdResult, ("next_pain" if i == 0 else "future_pain", i + 1,
                                       (pains.evoke(PREDICTED_PAIN,
                                                    intensity(predictions[i], region)),)))
    return NO_DANGER


_result = tuple.__new__  # an SpdResult made without its generated __new__'s Python call
