"""The Pain Matrix (Sec. 3.4.2, 3.5.1, Table 3.3; docs/rules.md, section 8).

Modules: the Pain Originator (PO), the Booster (Bo), the Signal Distributor (SD), the
Consciousness Modifier (CM) and the Response Modifier (RM). Per reading (Eq. 3.1-3.3):

    painorg = |prio| + boost (+ extero in empathy)
    sigdist = painorg + boost (+ extero2 in empathy)

PO primes SD only when painorg > low (Criterion 4). CM is Standard when sigdist > medium
and Critical above high (Criterion 5). Current data in CM gives Inflammatory Pain,
Moderate under Standard and Severe under Critical, and RM proposes a Medium or High
response. Predictions only warn: a prediction in (medium, high] is danger "low", above
high "medium". Only a danger "medium" prediction warns Future Pain; a danger "low" one
gives no recommendation (Table 6.64, cycle 12), unless ``warn_low`` (a profile's
choice, ``param pm_warn_from = low``). In this model predictions never drive an action
(Sec. 7.1.4).

The Matrix acts (Constrained, Next Pain, attention to region 1, Arm Resist) when CM is
active on current data and the previous reading's predictions had already warned; a
first detection with no warning before it is treated as possibly noisy (Sec. 6.3.2).

The Booster is a configured function (docs/rules.md §8: the thesis prints a number per trial):
``constant`` is the thesis's fixed value; ``predicted_advance`` is what Sec. 3.4.2
describes ("when joint motions approach the faulty joint regions, the awareness framework
detects and predicts the incoming information; the Booster is set to activate and modify
the accumulated information"): it injects the growth in magnitude the mind's own first
prediction expects over the next prediction period, and nothing when the joint rests or
moves away. Predictions still only warn; the Booster changes how early current data count.
``attended`` is item 3 of Sec. 3.4.2, the Booster "taking recommendations from the Robot
Mind, whether the changes in Consciousness Direction directed by the Consciousness
Modifier module or by the reasoning process run internally": it injects the predicted
advance while the mind attends to the body (its consciousness direction in a subjective
awareness region) or the Consciousness Modifier reacted on the joint's last reading, and
nothing while attention is on the world ("The robot awareness status plays a crucial
role in determining the Pain Originator module by influencing the activation of the
Booster module").
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

from .regions import FaultyRegion, PainDictionary, pm_danger

CURRENT_PAIN = "2.2"  # IP (Table 3.1)
PREDICTED_PAIN = "1.0"  # PP (Table 3.1)
_CM_LEVEL = {"standard": "moderate", "critical": "severe"}
_RESPONSE = {"moderate": "medium", "severe": "high"}


BOOSTERS = ("constant", "predicted_advance", "attended")


@dataclass(frozen=True)
class Booster:
    """Bo: what the Robot Mind injects into the Pain Originator with current data."""

    kind: str = "constant"
    value: float = 0.0  # the constant's value

    def __post_init__(self):
        if self.kind not in BOOSTERS:
            raise ValueError(f"unknown Booster {self.kind!r}; use a number, "
                             f"predicted_advance or attended")

    def __call__(self, belief_state: str, current: float, predictions,
                 attended: bool = True) -> float:
        """``attended``: the mind attends to the body, or the Consciousness Modifier
        reacted on the joint's last reading (only the ``attended`` Booster asks)."""
        if belief_state != "current":  # a prediction is not boosted (docs/rules.md §8)
            return 0.0
        if self.kind == "constant":
            return self.value
        if not predictions or self.kind == "attended" and not attended:
            return 0.0
        return max(0.0, abs(predictions[0]) - abs(current))

    def describe(self) -> str:
        return f"{self.value:g}" if self.kind == "constant" else self.kind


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


INITIATIONS = ("internal", "proprioceptive", "exteroceptive")  # Table 3.3's columns


def counter_feedback(current: float, expected: Optional[float], false_rad: float) -> Optional[float]:
    """The Booster's counter-feedback (Sec. 3.4.2: "if the information obtained contains
    false information, the Consciousness Direction will activate the Booster and provide
    counter feedback, reducing the values of the accumulated information"). False
    information: a reading further than ``false_rad`` from what the mind's own last first
    prediction expected of it, and larger in magnitude. The feedback takes back the
    unexpected part, so that the Pain Originator sees what was expected. None when there is
    nothing to counter (or ``false_rad`` is 0: off, as in the thesis's tables)."""
    if false_rad <= 0 or expected is None:
        return None
    excess = abs(current) - abs(expected)
    if abs(current - expected) > false_rad and excess > 0:
        return -excess
    return None


@dataclass(frozen=True)
class PainMatrixResult:
    painorg: float
    sigdist: float
    boost: float
    cm: Optional[str]
    danger: tuple  # per prediction: none | low | medium
    pain: tuple
    warning: str  # none | future_pain | next_pain
    acts: bool
    response: Optional[str]  # RM's proposal: medium | high
    initiation: str = "proprioceptive"  # Table 3.3: how the data came in
    routes: tuple = ()  # where SD sent the signal: consciousness_modifier, response_modifier
    response_kind: Optional[str] = None  # RM: self (own joint) | empathic (a projection)
    feedback: Optional[str] = None  # the Booster's: boost | counter

    @property
    def warned(self) -> bool:
        return any(d != "none" for d in self.danger)


def assess(current: float, predictions, region: FaultyRegion, pains: PainDictionary,
           boost, previously_warned: bool, extero: tuple = (0.0, 0.0),
           initiation: str = "proprioceptive", expected: Optional[float] = None,
           false_rad: float = 0.0, warn_low: bool = False,
           attended: bool = True) -> PainMatrixResult:
    """``boost`` is a :class:`Booster`, or a number for a constant one. ``initiation`` is
    proprioceptive for the robot's own joint, exteroceptive for a projection (empathy).
    ``expected``: the first prediction the last reading made of this one, for the
    Booster's counter-feedback (``false_rad`` > 0). ``warn_low``: a danger "low"
    prediction warns Future Pain too. ``attended``: whether the mind's consciousness
    direction is on the body or the Consciousness Modifier reacted on the last reading
    (for the ``attended`` Booster)."""
    if initiation not in INITIATIONS[1:]:
        raise ValueError(f"the Pain Matrix assesses external data, not {initiation!r}")
    if not isinstance(boost, Booster):
        boost = Booster("constant", float(boost))
    b = boost("current", current, predictions, attended)
    feedback = "boost" if b else None
    counter = counter_feedback(current, expected, false_rad)
    if counter is not None:
        b, feedback = counter, "counter"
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
    # SD: an internal reaction (the Consciousness Modifier changes where attention is) as
    # soon as CM is active; an external one (the Response Modifier acts) once the data is
    # confirmed by the previous reading's warning (docs/rules.md §8)
    routes = (("consciousness_modifier",) if cm is not None else ()) + (
        ("response_modifier",) if acts else ())
    kind = ("empathic" if initiation == "exteroceptive" else "self") if acts else None
    warns = any(d != "none" for d in danger) if warn_low else "medium" in danger
    warning = "next_pain" if acts else ("future_pain" if warns else "none")
    return PainMatrixResult(painorg, sigdist, b, cm, danger, tuple(pain), warning, acts,
                            response, initiation, routes, kind, feedback)
