"""The Pain Matrix (Sec. 3.4.2, 3.5.1, Table 3.3; Sec. 8 of the ASAF rules).

Modules: the Pain Originator (PO), the Booster (Bo), the Signal Distributor (SD), the
Consciousness Modifier (CM) and the Response Modifier (RM). Per reading (Eq. 3.1-3.3):

    painorg = |prio| + boost (+ extero in empathy)
    sigdist = painorg + boost (+ extero2 in empathy)

PO primes SD only when painorg > low (Criterion 4). CM is Standard when sigdist > medium
and Critical above high (Criterion 5). Current data in CM gives Inflammatory Pain,
Moderate under Standard and Severe under Critical, and RM proposes a Medium or High
response. Predictions only warn: a prediction in (medium, high] is danger "low", above
high "medium" (Future Pain); in this model they never drive an action (Sec. 7.1.4).

The Matrix acts (Constrained, Next Pain, attention to region 1, Arm Resist) when CM is
active on current data and the previous reading's predictions had already warned; a
first detection with no warning before it is treated as possibly noisy (Sec. 6.3.2).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

from .regions import FaultyRegion, PainDictionary, pm_danger

CURRENT_PAIN = "2.2"  # IP (Table 3.1)
PREDICTED_PAIN = "1.0"  # PP (Table 3.1)
_CM_LEVEL = {"standard": "moderate", "critical": "severe"}
_RESPONSE = {"moderate": "medium", "severe": "high"}


def booster(belief_state: str, boost: float) -> float:
    """Bo: adds to current data only; a prediction is not boosted (Sec. 8)."""
    return boost if belief_state == "current" else 0.0


def pain_originator(prio: float, boost: float, extero: float = 0.0) -> float:
    return abs(prio) + boost + extero


def signal_distributor(painorg: float, boost: float, extero2: float = 0.0) -> float:
    return painorg + boost + extero2


def consciousness_modifier(painorg: float, sigdist: float, region: FaultyRegion,
                           value: float) -> Optional[str]:
    th = region.side(value)
    if th is None or painorg <= th.low:  # PO does not prime SD (Criterion 4)
        return None
    if sigdist > th.high:
        return "critical"
    if sigdist > th.medium:
        return "standard"
    return None


def response_modifier(level: str) -> str:
    return _RESPONSE[level]


@dataclass(frozen=True)
class PainMatrixResult:
    painorg: float
    sigdist: float
    cm: Optional[str]
    danger: tuple  # per prediction: none | low | medium
    pain: tuple
    warning: str  # none | future_pain | next_pain
    acts: bool
    response: Optional[str]  # RM's proposal: medium | high

    @property
    def warned(self) -> bool:
        return any(d != "none" for d in self.danger)


def assess(current: float, predictions, region: FaultyRegion, pains: PainDictionary,
           boost: float, previously_warned: bool, extero: tuple = (0.0, 0.0)) -> PainMatrixResult:
    b = booster("current", boost)
    painorg = pain_originator(current, b, extero[0])
    sigdist = signal_distributor(painorg, b, extero[1])
    cm = consciousness_modifier(painorg, sigdist, region, current)
    danger = tuple(pm_danger(p, region) for p in predictions)
    pain = []
    response = None
    if cm is not None:
        level = _CM_LEVEL[cm]
        pain.append(pains.evoke(CURRENT_PAIN, level))
        response = response_modifier(level)
    if any(d != "none" for d in danger):
        pain.append(pains.evoke(PREDICTED_PAIN, "slight"))
    acts = cm is not None and previously_warned
    warning = "next_pain" if acts else ("future_pain" if any(d != "none" for d in danger)
                                        else "none")
    return PainMatrixResult(painorg, sigdist, cm, danger, tuple(pain), warning, acts, response)
