"""Agents that talk: a society of agents in one process, and the action they talk with.

``agents.tell(To, Message, About)`` delivers ``message Message(About) from Sender`` to the
agent named ``To``, which its plans can take up with an event-goal pair such as
``on message arm_resist(J) from S => resist(J);``.
"""

from __future__ import annotations

from ..core.registry import ActionError, Registry

PLUGIN = "agents"


class Society:
    def __init__(self):
        self.members: dict = {}

    def join(self, agent) -> None:
        self.members[agent.name] = agent
        agent.society = self


def register(registry: Registry) -> Registry:
    @registry.action("agents.tell", (("to", "text"), ("message", "atom"), ("about", "any")),
                     "Send a message to another agent of the society, e.g. arm_resist.")
    def tell(ctx, to, message, about):
        society = getattr(ctx.agent, "society", None)
        name = str(getattr(to, "name", to))
        if society is None or name not in society.members:
            raise ActionError(f"no agent named {name!r} to tell")
        society.members[name].tell(ctx.agent.name, message.name, (about,))
    return registry
