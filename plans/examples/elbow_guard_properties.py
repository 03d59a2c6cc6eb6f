"""Properties of plans/examples/elbow_guard.plan, a plain agent on the elbow's readings.

    asaf-bdi test plans/examples/elbow_guard.plan \
        --properties plans/examples/elbow_guard_properties.py
"""

from asaf_bdi import testing as t

MEDIUM = 1.5621  # the faulty region's medium threshold the plan stops at


@t.prop(t.push(towards=MEDIUM, overshoot=0.1))
def says_stop_by_the_first_reading_past_medium(run):
    """Pushed at a steady speed, the robot says "Stop now" no later than the first reading
    past the medium threshold: its one-step extrapolation sees it coming."""
    past = next((r for r in run.records if r["value"] is not None and r["value"] > MEDIUM),
                None)
    if past is None:
        return
    said = run.alerts("stop_now", within=(0.0, past["time"]))
    assert said, f"the elbow passed {MEDIUM} at {past['time']:.2f} s (seq {past['seq']}) " \
                 f"with no Stop Now by then"


@t.prop(t.readings())
def warns_of_future_pain_at_most_once(run):
    """Whatever the readings, the future-pain warning is given once at most."""
    warned = run.alerts("future_pain")
    assert len(warned) <= 1, f"warned {len(warned)} times, at " + \
        ", ".join(f"{a['time']:.2f} s" for a in warned)


@t.prop(t.readings())
def constrains_itself_before_it_says_stop(run):
    """Every "Stop now" comes after the mind constrained itself (mind.constrain)."""
    for said in run.alerts("stop_now"):
        done = run.actions("mind.constrain", within=(0.0, said["time"]))
        assert done, f"said Stop now at {said['time']:.2f} s before constraining itself"
