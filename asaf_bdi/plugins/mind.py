"""The mind's own actions: the atomic actions of Sec. 4.1.5 that need no robot body.

- ``mind.alert(level, text)``: a verbal alert to the people nearby (atomic action i);
- ``mind.shift_attention(region)``: move awareness to a region (atomic action ii);
- ``mind.constrain()`` / ``mind.release()``: lock awareness on region 1 (the highest
  subjective level) or free it again (Sec. 9 of the rules: Constrained / Unconstrained).

They change the beliefs ``attention/1``, ``mind_state/1`` and ``last_alert/2``, which
plans can test and react to. Joint stiffness (atomic action iii) needs a body: robot
plugins provide it.
"""

from __future__ import annotations

from .registry import ActionError, Registry
from ..core.values import Atom

PLUGIN = "mind"
CONSTRAINED, UNCONSTRAINED = Atom("constrained"), Atom("unconstrained")
DEFAULT_REGIONS = 6  # Fig. 4.2: six awareness regions, when a program declares none


def _region_count(agent) -> int:
    n = agent.program.params.get("awareness_regions")
    return int(n) if isinstance(n, (int, float)) else DEFAULT_REGIONS


def register(registry: Registry) -> Registry:
    registry.declare_percept("attention", ("region",), "the awareness region the mind attends to",
                             PLUGIN, key=0)
    registry.declare_percept("mind_state", ("state",), "constrained or unconstrained", PLUGIN,
                             key=0)
    registry.declare_percept("last_alert", ("level", "text"), "the last verbal alert given",
                             PLUGIN, key=0)

    @registry.action("mind.alert", (("level", "atom"), ("text", "string")),
                     "Give a verbal alert to the people nearby, e.g. future or stop_now.")
    def alert(ctx, level, text):
        agent = ctx.agent
        agent.emit_output("alert", text, level=level.name)
        agent.believe("last_alert", (level, text))

    @registry.action("mind.shift_attention", (("region", "number"),),
                     "Move the consciousness direction to an awareness region (1 = upper "
                     "limit subjective).")
    def shift_attention(ctx, region):
        agent = ctx.agent
        count = _region_count(agent)
        if region != int(region) or not 1 <= region <= count:
            raise ActionError(f"awareness region must be a whole number from 1 to {count}, "
                              f"not {region}")
        if agent.believes("mind_state", (CONSTRAINED,)) and region != 1:
            raise ActionError("the mind is constrained: attention stays on region 1")
        agent.believe("attention", (int(region),))

    @registry.action("mind.constrain", (), "Constrain the mind: attention locks on region 1.")
    def constrain(ctx):
        agent = ctx.agent
        agent.believe("mind_state", (CONSTRAINED,))
        agent.believe("attention", (1,))

    @registry.action("mind.release", (), "Release the mind: attention may explore again.")
    def release(ctx):
        ctx.agent.believe("mind_state", (UNCONSTRAINED,))

    registry.starters.append(lambda agent: agent.believe("mind_state", (UNCONSTRAINED,)))
    return registry
