"""Three properties of plans/examples/gentle_guard.plan (docs/testing.md).

    asaf-bdi test plans/examples/gentle_guard.plan \
        --properties plans/examples/gentle_guard_properties.py
"""

from asaf_bdi import testing as t

FULL = 1.0


def stiffenings(run, level):
    return [a for a in run.actions("body.set_stiffness") if a["args"][1] >= level]


@t.prop(t.rest())
def never_stiffens_at_rest(run):
    """At rest the arm stays as compliant as the person left it."""
    acts = stiffenings(run, 0.0)
    assert not acts, f"stiffened to {acts[0]['args'][1]} at seq {acts[0]['seq']}, at rest"


@t.prop(t.push(speed=(0.5, 3.0)))
def holds_within_50_ms_of_next_pain(run):
    """Once the mind predicts Next Pain, the arm is held stiff within 50 ms."""
    first = run.first("next_pain")
    if first is None:
        return
    held = [a for a in stiffenings(run, FULL) if a["time"] <= first["time"] + 0.05]
    assert held, f"Next Pain at {first['time']:.2f} s, the arm not held by " \
                 f"{first['time'] + 0.05:.2f} s"


@t.prop(t.readings())
def says_stop_before_it_holds(run):
    """The arm is never held stiff before the robot said "Stop now"."""
    for a in stiffenings(run, FULL):
        said = run.alerts("stop_now", within=(0.0, a["time"]))
        assert said, f"held stiff at {a['time']:.2f} s (seq {a['seq']}) with no Stop Now yet"
