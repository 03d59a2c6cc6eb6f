"""Simplified Pain Detection (Sec. 3.4.1, Table 3.2; docs/rules.md, section 6).

For each reading from the prediction start on:
1. the current reading in pain region >= 2: Inflammatory Pain, warning In Pain;
2. else the first prediction in region >= 2: Proprioceptive Pain, danger interval 1,
   warning Next Pain;
3. else a later prediction j in region >= 2: Proprioceptive Pain, interval j (the first),
   warning Future Pain;
4. else no danger.
In Pain and Next Pain recommend Stop Now; Future Pain recommends Alert Future.

The Inflammatory Pain of a current reading is code 2.2 (real hardware damage, Moderate
or Severe) unless the program names another (``param spd_current_pain``): the thesis's
SPD experiments model only 2.1 at Slight (Table 5.3; Sec. 7.1.4: "the pain category is
Category 2.1"), and its SPD plans say so.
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


def assess(current: float, predictions, region: FaultyRegion, pains: PainDictionary,
           current_pain: str = CURRENT_PAIN) -> SpdResult:
    return decide(current, pain_region(current, region), predictions,
                  [pain_region(p, region) for p in predictions], region, pains, current_pain)


def decide(current: float, current_region: int, predictions, regions, region: FaultyRegion,
           pains: PainDictionary, current_pain: str = CURRENT_PAIN) -> SpdResult:
    """The same decision from the pain regions already found: ``current_region`` of the
    current reading, ``regions[j - 1]`` of prediction j (the Robot Mind finds them once
    for its record and for this). ``current_pain``: the code of a current reading's
    Inflammatory Pain, its level clipped to the code's."""
    if current_region >= 2:
        return _result(SpdResult, ("in_pain", None,
                                   (pains.evoke(current_pain, intensity(current, region)),)))
    for i in range(len(regions)):
        if regions[i] >= 2:
            return _result(SpdResult, ("next_pain" if i == 0 else "future_pain", i + 1,
                                       (pains.evoke(PREDICTED_PAIN,
                                                    intensity(predictions[i], region)),)))
    return NO_DANGER


_result = tuple.__new__  # an SpdResult made without its generated __new__'s Python call
