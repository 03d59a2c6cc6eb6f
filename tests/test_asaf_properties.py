"""Invariants of the ASAF reasoning, for any readings (hypothesis)."""

from __future__ import annotations

import math
import os

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from asaf_bdi.asaf.config import from_program
from asaf_bdi.asaf.mind import RobotMind
from asaf_bdi.asaf.regions import LEVELS, FaultyRegion, Thresholds, intensity
from asaf_bdi.core.agent import Agent
from asaf_bdi.plugins.discovery import build_registry
from asaf_bdi.program import load
from asaf_bdi.resources import shipped

SETTINGS = settings(max_examples=int(os.environ.get("ASAF_EXAMPLES", "100")), deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])
REGISTRY = build_registry(["replay"])
PROGRAMS = {m: load(shipped("plans", f"{m}.plan"), REGISTRY).raise_on_errors()
            for m in ("spd", "pain_matrix")}

finite = st.floats(min_value=-3.0, max_value=3.0, allow_nan=False)
anything = st.one_of(finite, st.just(math.nan), st.just(math.inf), st.just(-math.inf),
                     st.floats(min_value=-50, max_value=50), st.none())
models = st.sampled_from(["spd", "pain_matrix"])


def mind_for(model, seed=0):
    agent = Agent(PROGRAMS[model], REGISTRY, seed=seed)
    return RobotMind(agent, from_program(agent.program, model))


def feed(model, values, joint="RElbowRoll", with_agent=True):
    mind = mind_for(model)
    out = []
    for i, v in enumerate(values, start=1):
        t = 0.52 * (i - 1)
        out.append(mind.perceive(joint, i, t, v) if with_agent else mind.assess(joint, i, t, v))
    return mind, out


thresholds = st.tuples(st.floats(0.01, 3), st.floats(0.01, 3), st.floats(0.01, 3)).map(sorted) \
    .filter(lambda t: t[0] < t[1] < t[2])


# (1) pain never lessens as |value| grows past the thresholds ---------------------------

@SETTINGS
@given(thresholds, st.floats(0, 5), st.floats(0, 5), st.booleans())
def test_pain_level_never_decreases_with_magnitude(th, a, b, negative):
    region = FaultyRegion("j", Thresholds(*th), Thresholds(*th))
    lo, hi = sorted((a, b))
    sign = -1 if negative else 1
    assert LEVELS.index(intensity(sign * lo, region)) <= LEVELS.index(intensity(sign * hi, region))


# (2) PP never exceeds Slight; every level is one its class allows ----------------------

@SETTINGS
@given(models, st.lists(anything, max_size=25))
def test_pain_levels_are_allowed_by_their_class(model, values):
    mind, records = feed(model, values, with_agent=False)
    kinds = mind.config.pains.kinds
    for rec in records:
        for pain in rec["pain"]:
            assert pain["level"] in kinds[pain["code"]].levels
            assert pain["class"] == kinds[pain["code"]].pain_class
            if pain["class"] == "PP":
                assert LEVELS.index(pain["level"]) <= LEVELS.index("slight")


# (3) when constrained, the awareness region is 1 -----------------------------------------

@SETTINGS
@given(models, st.lists(finite, max_size=20), st.integers(0, 2**16))
def test_constrained_means_region_one(model, values, seed):
    mind = mind_for(model, seed)
    for i, v in enumerate(values, start=1):
        rec = mind.perceive("RElbowRoll", i, 0.52 * i, v)
        if rec["mind_state"] == "constrained":
            assert rec["region"] == 1
        assert 1 <= rec["region"] <= 6


# (4) no Stop Now without a reading or a prediction in the faulty region ------------------

@SETTINGS
@given(models, st.lists(finite, max_size=20))
def test_no_stop_now_outside_the_faulty_region(model, values):
    _, records = feed(model, values)
    for rec in records:
        if rec["stop_now"]:
            current = rec["belief"] == "current" and \
                rec["value"] > 1.5521  # the elbow's low, either model
            assert current or any(p["region"] >= 2 for p in rec["predictions"])


# (5) impossible readings: a special belief and SMP, never taken as truth, never a crash -

@SETTINGS
@given(models, st.lists(anything, max_size=25))
def test_impossible_readings_are_special_and_not_believed(model, values):
    mind, records = feed(model, values)
    limits = mind.config.limits["RElbowRoll"]
    trusted = []
    for rec, v in zip(records, values):
        impossible = v is None or not math.isfinite(v) or \
            v > limits.upper + limits.tolerance or v < limits.lower - limits.tolerance
        if impossible:
            assert rec["belief"] == "special" and rec["predictions"] == []
            assert any(p["class"] == "SMP" for p in rec["pain"])
        if rec["belief"] == "current":
            trusted.append(v)
            if rec["predictions"]:  # made from the last two trusted readings only
                p1 = rec["predictions"][0]["value"]
                assert abs(abs(p1 - trusted[-1]) - abs(trusted[-1] - trusted[-2])) <= 1e-9


# (6) predictions are d_k + j * step, exactly ---------------------------------------------

@SETTINGS
@given(st.lists(st.floats(min_value=-1.5, max_value=1.5, allow_nan=False), min_size=1,
                max_size=25))
def test_predictions_are_d_k_plus_j_step(values):
    # readings no faster than the motor: 0.52 s apart, steps under 8 * 0.52 rad; the
    # shoulder's range holds every value of either sign
    _, records = feed("spd", values, joint="RShoulderPitch", with_agent=False)
    direction = None
    same = diff = 0
    for k, rec in enumerate(records):
        d_k = values[k]
        if k > 0:
            if d_k == values[k - 1]:
                same += 1
            else:
                diff += 1
        if direction is None and (same == 3 or diff == 3):
            s = math.copysign(1, values[k] - values[0]) if values[k] != values[0] else 1
            direction = int(s)
        if direction is None:
            assert rec["predictions"] == []
            continue
        step = direction * abs(d_k - values[k - 1])
        assert [p["value"] for p in rec["predictions"]] == [d_k + j * step for j in (1, 2, 3, 4)]


# (7) the Pain Matrix's Booster: it acts only on current data in CM after a warning, its
# predicted advance never delays a decision, and it never decides with both the reading
# and the first prediction outside the faulty region ------------------------------------

PM_REGION = FaultyRegion("RShoulderPitch", Thresholds(1.385669, 1.585669, 2.085669),
                         Thresholds(1.38313, 1.58313, 2.08313))
PM_PAINS = mind_for("pain_matrix").config.pains


@SETTINGS
@given(finite, st.lists(finite, min_size=1, max_size=4), st.booleans(), st.floats(0, 0.01))
def test_the_booster_never_delays_and_never_acts_outside_the_region(current, preds, warned,
                                                                     constant):
    from asaf_bdi.asaf import pain_matrix
    fixed = pain_matrix.assess(current, preds, PM_REGION, PM_PAINS, constant, warned)
    ahead = pain_matrix.assess(current, preds, PM_REGION, PM_PAINS,
                               pain_matrix.Booster("predicted_advance"), warned)
    for r in (fixed, ahead):
        assert not r.acts or (r.cm is not None and warned)
    assert ahead.painorg >= abs(current) and ahead.boost >= 0
    if fixed.acts and constant <= ahead.boost:
        assert ahead.acts
    if ahead.acts:
        low = PM_REGION.side(current).low
        assert abs(current) > low or abs(preds[0]) > low


# (the reflex) the worst-case reach covers every motion the bounds allow ---------------

from asaf_bdi.asaf.reflex import ReachBounds, reach, worst_travel  # noqa: E402

bounds = st.builds(ReachBounds, acceleration=st.floats(0.1, 50), speed=st.floats(0.1, 10),
                   latency_s=st.floats(0, 0.2), margin=st.floats(0, 0.1),
                   velocity_window_s=st.just(0.05))


@SETTINGS
@given(st.floats(0, 10), st.floats(0.1, 50), st.floats(0.1, 10), st.floats(0, 1),
       st.floats(0, 1), st.floats(0, 1))
def test_worst_travel_bounds_any_allowed_motion(v, a, top, within, frac_a, frac_t):
    """A joint that speeds up more gently, or for less time, never goes further."""
    full = worst_travel(v, a, top, within)
    assert full >= v * within - 1e-9 or v > top  # at least keeping its speed
    assert worst_travel(v, a * frac_a, top, within) <= full + 1e-9
    assert worst_travel(v, a, top, within * frac_t) <= full + 1e-9
    assert full <= max(v, top) * within + 1e-9  # never faster than the top speed


@SETTINGS
@given(finite, st.floats(-5, 5), bounds, st.sampled_from([0.01, 0.1, 0.52]), thresholds)
def test_reach_is_at_least_as_far_as_the_motion_goes(value, v, b, period, th):
    """The reach is never nearer the region than keeping the current velocity would take
    the joint, so a region the joint could enter at its speed is always seen."""
    region = FaultyRegion("j", Thresholds(*th), Thresholds(*th))
    r = reach(value, v, b, period, region)
    within = period + b.latency_s
    ahead = value + v * within
    if r.angle >= value:
        assert r.angle >= ahead - 1e-9 or v < 0
    else:
        assert r.angle <= ahead + 1e-9 or v > 0
    from asaf_bdi.asaf.regions import pain_region
    assert r.region == pain_region(r.angle, region)
    assert r.region >= pain_region(ahead, region)


# (11) the stuck check's run of identical trusted readings, kept as they come, is the one
# a walk back through the kept values finds -----------------------------------------------

repeating = st.one_of(st.sampled_from([0.5, 0.5000001, 0.75, -0.2]), anything)


@SETTINGS
@given(st.lists(repeating, max_size=140), st.integers(4, 60))
def test_the_run_of_identical_trusted_readings_is_the_walked_one(values, keep):
    mind = mind_for("spd")
    mind.keep = keep  # short lists (4 at the least, as 2 * lag + 2): runs outgrow them
    for i, v in enumerate(values, start=1):
        mind.assess("RElbowRoll", i, 0.01 * i, v)
        st_ = mind.joints["RElbowRoll"]
        walked = 0
        for x in reversed(st_.values):
            if x != st_.values[-1]:
                break
            walked += 1
        assert min(st_.same_tail, len(st_.values)) == walked


@given(st.lists(st.floats(-3.0, 3.0), min_size=2, max_size=40), st.integers(1, 300),
       st.floats(0.0, 0.05))
def test_noise_only_quietens_a_scaled_up_change_and_never_a_full_period(values, lag, noise):
    """The change over one prediction period (predict._span): with a noise allowance it
    is never larger, it keeps its sign, and once a whole period of readings has come the
    allowance changes nothing."""
    from asaf_bdi.asaf.predict import _span
    times = [0.001 * i for i in range(len(values))]
    plain, _ = _span(times, values, lag)
    quiet, _ = _span(times, values, lag, noise)
    assert abs(quiet) <= abs(plain) + 1e-12
    assert quiet == 0 or math.copysign(1, quiet) == math.copysign(1, plain)
    if lag <= len(values) - 1:
        assert quiet == plain
