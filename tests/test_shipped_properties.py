"""The shipped plans' invariants, stated with the plan author's kit (asaf_bdi.testing) on
realistic readings at NAO's 10 ms: rests, pushes, abrupt changes and sensor faults.
(test_asaf_properties.py states the kernels' invariants on arbitrary numbers.)"""

from __future__ import annotations

import pytest

from asaf_bdi import testing as t
from asaf_bdi.resources import shipped

PLANS = [("spd.plan", "spd"), ("pain_matrix.plan", "pain_matrix"),
         ("protective_spd.plan", "spd"), ("protective_pain_matrix.plan", "pain_matrix")]
PROTECTIVE = PLANS[2:]
LOW = 1.5521  # the elbow's faulty region starts here (the shipped plans' RElbowRoll)
REFLEX_SPEED = 1.4  # rad/s: the protective plans' bound on a push (param reflex_speed)


@t.prop(t.push(speed=(0.2, REFLEX_SPEED - 0.05)))
def stops_before_the_faulty_region(run):
    """A push no faster than the reflex's bound gets Stop Now before a reading enters the
    faulty region."""
    entered = next((r for r in run.records if r["value"] is not None and r["value"] >= LOW),
                   None)
    if entered is None:
        return
    stop = run.first("stop_now")
    assert stop is not None and stop["time"] < entered["time"], \
        f"entered at {entered['time']:.2f} s, Stop Now " + \
        (f"at {stop['time']:.2f} s" if stop else "never")


@t.prop(t.readings())
def constrained_means_attention_on_region_one(run):
    """Whenever the mind is constrained, its attention is on awareness region 1."""
    for r in run.records:
        if r["mind_state"] == "constrained":
            assert r["region"] == 1, f"constrained at seq {r['seq']} in region {r['region']}"


@pytest.mark.parametrize("plan,model", PLANS, ids=[p for p, _ in PLANS])
def test_every_shipped_plan_holds_the_kits_defaults(plan, model):
    for fn in t.DEFAULTS:
        assert t.verify(shipped("plans", plan), fn, model=model, examples=40) == 40


@pytest.mark.parametrize("plan,model", PROTECTIVE, ids=[p for p, _ in PROTECTIVE])
def test_the_protective_plans_stop_before_the_region_and_lock_attention(plan, model):
    for fn in (stops_before_the_faulty_region, constrained_means_attention_on_region_one):
        assert t.verify(shipped("plans", plan), fn, model=model, examples=60) == 60


def test_the_stop_property_fails_where_no_mind_could_stop_in_time():
    """A reading that jumps into the region from one sample to the next cannot be stopped
    before it: the property says so, with that example."""
    @t.prop(t.abrupt(jump=(0.6, 0.62)))
    def jump(run):
        stops_before_the_faulty_region(run)
    with pytest.raises(t.PropertyFailed) as failed:
        t.verify(shipped("plans", "protective_spd.plan"), jump, model="spd", examples=60)
    assert "entered at" in str(failed.value.error)
