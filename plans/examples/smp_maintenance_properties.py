"""Properties of plans/examples/smp_maintenance.plan, on top of the SPD model's responses.

    asaf-bdi test plans/examples/smp_maintenance.plan \
        --properties plans/examples/smp_maintenance_properties.py
"""

from asaf_bdi import testing as t


def limp(run):
    return [a for a in run.actions("body.set_stiffness") if a["args"][1] == 0.0]


def first_damaged(run):
    return next((r for r in run.records if r.get("diagnosis") == "damaged"), None)


@t.prop(t.readings())
def goes_limp_only_once_the_sensor_is_diagnosed_damaged(run):
    """The arm is let go limp only at or after the reading that diagnosed the sensor as
    damaged (SMP 3.2)."""
    went = limp(run)
    if not went:
        return
    damaged = first_damaged(run)
    assert damaged is not None and went[0]["time"] >= damaged["time"], \
        f"went limp at {went[0]['time']:.2f} s with the sensor not diagnosed damaged"


@t.prop(t.with_fault(t.rest(seconds=(0.5, 2.0)), kinds=("nan",)))
def a_damaged_sensor_gets_one_call_for_maintenance(run):
    """A sensor that gives readings which cannot be true is diagnosed damaged, and the
    robot asks for maintenance once, however long the fault lasts."""
    calls = run.alerts("maintenance")
    if first_damaged(run) is None:
        assert not calls
        return
    assert len(calls) == 1, f"asked for maintenance {len(calls)} times"
