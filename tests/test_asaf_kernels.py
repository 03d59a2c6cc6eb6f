"""The ASAF kernels on the thesis's own examples (docs/rules.md, sections 2-9)."""

from __future__ import annotations

import math
import random

import pytest

from asaf_bdi.asaf import pain_matrix, spd
from asaf_bdi.asaf.consciousness import ConsciousnessDirection
from asaf_bdi.asaf.pattern import Pattern, pattern_counts, prediction_start
from asaf_bdi.asaf.predict import make_predictor
from asaf_bdi.asaf.regions import (FaultyRegion, PainDictionary, PainKind, Thresholds, intensity,
                                   pain_region, pm_danger)
from asaf_bdi.asaf.special import SensorLimits, diagnose, why_special

ELBOW = FaultyRegion("RElbowRoll", Thresholds(1.5521, 1.5621, 1.6621))
PM_SHOULDER = FaultyRegion("RShoulderPitch", Thresholds(1.385669, 1.585669, 2.085669),
                        Thresholds(1.385669, 1.585669, 2.085669))
PAINS = PainDictionary([PainKind("1.0", "PP", ("none", "slight"), ""),
                        PainKind("2.2", "IP", ("moderate", "severe"), ""),
                        PainKind("3.1", "SMP", ("none", "slight"), ""),
                        PainKind("3.2", "SMP", ("moderate", "severe"), "")])


def test_counts_are_cumulative_and_start_prediction_at_c():
    # offline push trial 2: S, D, S, D, D -> the third D at seq 6 (docs/rules.md §2)
    values = [0.02919, 0.02919, 0.03072, 0.03072, 0.13043, 0.45871]
    same, diff = pattern_counts(values)
    assert list(same) == [0, 1, 1, 2, 2, 2] and list(diff) == [0, 0, 1, 1, 2, 3]
    assert prediction_start(values, 3) == 6
    p = Pattern(3)
    for v in values:
        p = p.observe(v)
    assert p.started and p.direction == 1


def test_a_reading_against_the_direction_keeps_the_direction():
    # a reading against the direction keeps it (docs/rules.md §3): 0.5 x4, then 0.49847
    p = Pattern(3)
    for v in (0.5, 0.5, 0.5, 0.5):
        p = p.observe(v)
    assert p.started and p.direction == 1
    f = make_predictor("asaf").predict([0, 1, 2, 3, 4], [0.5, 0.5, 0.5, 0.5, 0.49847],
                                       p.direction, 4)
    assert f.values == pytest.approx((0.5, 0.50153, 0.50306, 0.50459), abs=1e-9)
    assert f.times == (5, 6, 7, 8)


def test_other_predictors():
    times, values = [0.0, 0.5, 1.0, 1.5], [0.1, 0.2, 0.3, 0.4]
    assert make_predictor("velocity").predict(times, values, -1, 2).values == \
        pytest.approx((0.5, 0.6))
    k = make_predictor("kalman").predict(times, values, 1, 4)
    assert k.values[0] > values[-1] and k.values[3] > k.values[0]
    with pytest.raises(ValueError, match="unknown predictor"):
        make_predictor("oracle")


def test_regions_levels_and_danger():
    assert [pain_region(x, ELBOW) for x in (1.5, 1.555, 1.57)] == [1, 2, 3]
    assert [intensity(x, ELBOW) for x in (1.0, 1.555, 1.6, 1.7)] == \
        ["none", "slight", "moderate", "severe"]
    assert pain_region(-1.6, ELBOW) == 1  # no faulty region declared on that side
    assert [pm_danger(x, PM_SHOULDER) for x in (-1.5, -1.69963, -2.09388)] == ["none", "low", "medium"]


def test_every_pp_in_table_6_31_is_slight():
    assert PAINS.evoke("1.0", intensity(1.94362, ELBOW)) == \
        {"class": "PP", "code": "1.0", "level": "slight"}
    assert PAINS.evoke("2.2", "slight")["level"] == "moderate"


def test_spd_cases():
    assert spd.assess(1.56, [1.7] * 4, ELBOW, PAINS).warning == "in_pain"
    assert spd.assess(1.3, [1.6, 1.7, 1.8, 1.9], ELBOW, PAINS).warning == "next_pain"
    r = spd.assess(0.95572, [1.12292, 1.29012, 1.45732, 1.62452], ELBOW, PAINS)
    assert (r.warning, r.interval) == ("future_pain", 4)
    assert spd.assess(0.5, [0.6] * 4, ELBOW, PAINS).warning == "none"


def test_pain_matrix_elbow_example():
    # Table 6.63/6.64: 1.4772 + 0.000856642 = 1.4780566; sigdist 1.478913284
    r = pain_matrix.assess(-1.4772, [-1.68276, -1.88832, -2.09388, -2.29944], PM_SHOULDER, PAINS,
                           0.000856642, previously_warned=True)
    assert r.painorg == pytest.approx(1.4780566, abs=1e-7)
    assert r.sigdist == pytest.approx(1.478913284, abs=1e-9)
    assert r.cm is None and r.danger == ("low", "low", "medium", "medium") and not r.acts
    r = pain_matrix.assess(-1.61526, [-1.75332] * 4, PM_SHOULDER, PAINS, 0.000856642, True)
    assert (r.cm, r.acts, r.warning, r.response) == ("standard", True, "next_pain", "medium")
    first = pain_matrix.assess(-1.61526, [-1.0] * 4, PM_SHOULDER, PAINS, 0.000856642, False)
    assert first.cm == "standard" and not first.acts  # no earlier warning: maybe noise
    assert pain_matrix.consciousness_modifier(2.2, 2.2, PM_SHOULDER, -2.2) == "critical"


def test_the_predicted_advance_booster():
    bo = pain_matrix.Booster("predicted_advance")
    # the first prediction expects the magnitude to grow by 0.2: that is what it injects
    assert bo("current", -1.2, [-1.4, -1.6]) == pytest.approx(0.2)
    assert bo("prediction", -1.2, [-1.4]) == 0.0  # a prediction is never boosted
    assert bo("current", -1.2, [-1.0]) == 0.0  # moving away: nothing
    assert bo("current", 0.3, []) == 0.0  # before prediction starts
    # boosted, current data still below low acts once the advance carries sigdist past
    # medium after a warning; the constant Booster waits for the data to get there
    preds = [-1.6, -1.8, -2.0, -2.2]
    early = pain_matrix.assess(-1.35, preds, PM_SHOULDER, PAINS, bo, previously_warned=True)
    assert early.boost == pytest.approx(0.25)
    assert early.painorg == pytest.approx(1.6) and early.sigdist == pytest.approx(1.85)
    assert (early.cm, early.acts, early.warning) == ("standard", True, "next_pain")
    late = pain_matrix.assess(-1.35, preds, PM_SHOULDER, PAINS, 0.000787, previously_warned=True)
    assert late.cm is None and not late.acts and late.warning == "future_pain"
    # no earlier warning: the boosted detection too is taken as possibly noisy
    assert not pain_matrix.assess(-1.35, preds, PM_SHOULDER, PAINS, bo, False).acts
    with pytest.raises(ValueError, match="predicted_advance"):
        pain_matrix.Booster("guess")


def test_the_attended_booster_injects_only_what_the_mind_attends_to():
    """Sec. 3.4.2, item 3: the Booster takes the Consciousness Direction's and the
    Consciousness Modifier's recommendations."""
    bo = pain_matrix.Booster("attended")
    assert bo("current", -1.2, [-1.4], attended=True) == pytest.approx(0.2)
    assert bo("current", -1.2, [-1.4], attended=False) == 0.0
    assert bo("prediction", -1.2, [-1.4], attended=True) == 0.0
    preds = [-1.6, -1.8, -2.0, -2.2]
    on = pain_matrix.assess(-1.35, preds, PM_SHOULDER, PAINS, bo, True, attended=True)
    off = pain_matrix.assess(-1.35, preds, PM_SHOULDER, PAINS, bo, True, attended=False)
    assert on.acts and on.feedback == "boost"
    assert not off.acts and off.boost == 0.0 and off.feedback is None
    # the other Boosters do not ask
    assert pain_matrix.Booster("predicted_advance")("current", -1.2, [-1.4],
                                                    attended=False) == pytest.approx(0.2)


@pytest.mark.parametrize("cdv, decides", [(10, 12), (119, 13)])
def test_the_attended_booster_follows_the_consciousness_direction_on_the_shoulder_trial(
        cdv, decides):
    """pm-push-up with the attended Booster: attention on the body (CDV 10, region 1)
    boosts, and the Matrix decides at reading 12 as with predicted_advance; on the world
    (CDV 119, region 5, the thesis's) it does not until the Consciousness Modifier has
    reacted, and decides at 13, as the thesis's constant does."""
    from asaf_bdi.plugins.replay_episode import replay
    records = replay("pm-push-up", booster="attended", cdv=cdv).records
    assert [r["seq"] for r in records if r["stop_now"]] == [decides]
    boosts = {r["seq"]: r["pain_matrix"]["booster"] for r in records
              if r.get("pain_matrix") and r["pain_matrix"]["painorg"] is not None}
    assert (boosts[11] > 0) == (cdv == 10)


def test_special_readings_and_diagnosis():
    lim = SensorLimits(0.0, 1.5621, 0.1, 8.0)
    assert why_special(math.nan, 1, 0.5, 0.5, lim) == "not a finite number"
    assert why_special(None, 1, 0.5, 0.5, lim) == "missing: the sensor gave no reading"
    assert "above" in why_special(1.7, 1, 1.5, 0.5, lim)
    assert "faster" in why_special(1.5, 0.1, 0.0, 0.0, lim)
    assert why_special(1.6, 1, 1.55, 0.5, lim) is None
    assert "stuck" in why_special(0.5, 1, 0.5, 0.5, lim, commanded_moving=True, identical_run=5)
    assert [diagnose(n, 3).code for n in (1, 2, 3, 6)] == ["3.1", "3.1", "3.2", "3.2"]
    assert diagnose(6, 3).level == "severe" and diagnose(1, 3).diagnosis == "temporary"


def test_consciousness_direction_regions():
    cd = ConsciousnessDirection()
    # the (CDV, region) pairs the thesis prints that fit equal widths of 24
    assert [cd.region_of(c) for c in (6, 126, 138, 65, 105, 119, 2, 24)] == [1, 6, 6, 3, 5, 5, 1, 1]
    assert cd.cdv_for(1) == 24
    a, b = random.Random(7), random.Random(7)
    assert cd.random_cdv(a) == cd.random_cdv(b)


# ---- a joint hurt only below 0 rad, and a noisy sensor read every millisecond

def test_prediction_starts_towards_a_region_below_zero_only_when_asked():
    flat = [-2.356, -2.356, -2.356, -2.356]
    up, down = Pattern(3, 0.01), Pattern(3, 0.01, at_rest=-1)
    for v in flat:
        up.observe(v)
        down.observe(v)
    assert up.started and up.direction == 1  # the thesis's: +1 when there is no direction
    assert down.started and down.direction == -1
    moving = Pattern(3, 0.01, at_rest=-1)
    for v in (0.0, 0.05, 0.1, 0.15):
        moving.observe(v)
    assert moving.direction == 1  # a direction the readings show wins over at_rest


def test_the_mind_predicts_downwards_for_a_joint_hurt_only_below_zero():
    from asaf_bdi.asaf.config import from_program
    from asaf_bdi.asaf.mind import RobotMind
    from asaf_bdi.core.agent import Agent
    from asaf_bdi.plugins.discovery import build_registry
    from asaf_bdi.program import load_string
    from asaf_bdi.resources import shipped
    registry = build_registry(["replay"])

    def first_predictions(at_rest: str):
        text = ('include "asaf:spd.plan";\n'
                'faulty_region "J4" negative low -3.07 medium -3.14 high -3.24;\n'
                + (f"param prediction_at_rest = {at_rest};\n" if at_rest else ""))
        program = load_string(text, registry, file="down.plan",
                              base=shipped("plans")).raise_on_errors()
        agent = Agent(program, registry, seed=0, name="down")
        mind = RobotMind(agent, from_program(agent.program, "spd"))
        for i in range(1, 12):  # still: prediction starts with no direction shown
            rec = mind.perceive("J4", i, i * 0.52, -2.356)
        assert rec["predictions"]
        rec = mind.perceive("J4", 12, 12 * 0.52, -2.5)  # then the elbow folds
        return rec["predictions"][0]["value"]
    assert first_predictions("") > -2.5  # up: the thesis's rule, away from the region
    assert first_predictions("towards_region") < -2.5


def test_a_noisy_sensor_read_fast_is_not_faster_than_its_motor():
    limits = SensorLimits(-3.14, 0.0, 0.02, 2.175)
    # 4 mrad in 1 ms is 4 rad/s: noise of 0.002 rad, not motion
    assert why_special(-2.352, 0.002, -2.356, 0.001, limits) == "moved faster than 2.175 rad/s"
    assert why_special(-2.352, 0.002, -2.356, 0.001, limits, noise=0.01) is None
    # a real jump is still one
    assert why_special(-2.2, 0.002, -2.356, 0.001, limits, noise=0.01) is not None


def test_an_early_prediction_scales_up_the_change_beyond_noise_only():
    asaf = make_predictor("asaf")
    times, values = [0.001, 0.002, 0.003], [-2.356, -2.358, -2.353]
    loud = asaf.predict(times, values, -1, 4, lag=260)
    asaf.noise = 0.01
    quiet = asaf.predict(times, values, -1, 4, lag=260)
    assert loud.values[0] < -2.5  # 3 mrad of noise scaled 130 times: a push
    assert quiet.values[0] == pytest.approx(-2.353)  # within the noise: no change
