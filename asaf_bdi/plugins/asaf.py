"""What the ASAF reasoning tells plans: the beliefs and pain events ``asaf.mind`` raises.

Beliefs (percepts of the mind itself):
- ``predicted(Joint, Step, Value, Time)``, in the *prediction* state: the H predictions;
- ``warning(Joint, Kind, Interval)``: the model's recommendation for the last reading,
  Kind none, future_pain, next_pain or in_pain; Interval the danger interval (0: none);
- ``reach(Joint, Angle, Within_s, Region)``: where the joint can be, at worst, before the
  mind can next act, and the SPD pain region of that angle (asaf/reflex.py; only when the
  program declares the reflex's params, plans/reflex.plan);

Pain events (``on pain ...``):
- ``pp(Joint, Code, Level, Interval)``: proprioceptive pain from a prediction;
- ``ip(Joint, Code, Level)``: inflammatory pain from a current reading;
- ``smp(Joint, Code, Level, Diagnosis)``: sensory malfunction, temporary or damaged.
"""

from __future__ import annotations

from ..core.registry import Registry

PLUGIN = "asaf"


def register(registry: Registry) -> Registry:
    registry.declare_percept("predicted", ("joint", "step", "value", "time"),
                             "a predicted joint reading (prediction state)", PLUGIN, key=2)
    registry.declare_percept("warning", ("joint", "kind", "interval"),
                             "the pain model's warning for the joint's last reading", PLUGIN, key=1,
                             values={"kind": ("none", "future_pain", "next_pain", "in_pain")})
    registry.declare_percept("pm_response", ("joint", "kind", "level"),
                             "the Pain Matrix Response Modifier's choice for the joint's last "
                             "reading: kind self or empathic, level medium or high", PLUGIN,
                             key=1, values={"kind": ("self", "empathic"),
                                            "level": ("medium", "high")})
    registry.declare_percept("pm_internal", ("joint", "level"),
                             "the Pain Matrix Signal Distributor's internal route for the "
                             "joint's last reading: the Consciousness Modifier active, level "
                             "standard or critical (the reaction that moves attention)", PLUGIN,
                             key=1, values={"level": ("standard", "critical")})
    registry.declare_percept("change", ("joint", "kind"),
                             "how the joint's last trusted reading changed, once prediction "
                             "has started: instant when its step goes the predictions' way "
                             "and outgrew the step before by param instant_factor (and the "
                             "sensor's noise), else gradual (Sec. 4.1.3: changes that 'occur "
                             "instantly')", PLUGIN, key=1,
                             values={"kind": ("instant", "gradual")})
    registry.declare_percept("reach", ("joint", "angle", "within_s", "region"),
                             "the joint's worst-case reach before the mind can next act, and "
                             "its pain region (1 outside, 2 past low, 3 past medium)", PLUGIN,
                             key=1)
    registry.declare_pain("pp", ("joint", "code", "level", "interval"),
                          "proprioceptive pain: a prediction in the faulty region", PLUGIN)
    registry.declare_pain("ip", ("joint", "code", "level"),
                          "inflammatory pain: a current reading in the faulty region", PLUGIN)
    registry.declare_pain("smp", ("joint", "code", "level", "diagnosis"),
                          "sensory malfunction pain: a reading the sensor could not produce",
                          PLUGIN)
    return registry
