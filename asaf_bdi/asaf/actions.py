"""The mind's own actions: the atomic actions of Sec. 4.1.5 that need no robot body.

- ``mind.alert(level, text)``: a verbal alert to the people nearby (atomic action i);
- ``mind.shift_attention(region)``: move awareness to a region (atomic action ii);
- ``mind.explore()``: move awareness to another region drawn from the agent's seeded
  generator: the unconstrained mind exploring its regions (Sec. 4.1.1, 4.2.2);
- ``mind.constrain()`` / ``mind.release()``: lock awareness on region 1 (the highest
  subjective level) or free it again (docs/rules.md, section 9: Constrained / Unconstrained);
- ``mind.start_timer(name, seconds)`` / ``mind.stop_timer(name)``: a timer the mind
  keeps by the readings' time, believed as ``timer(Name)`` while it runs and
  ``elapsed(Name)`` once it has run out (plans/thesis_attention.plan waits with one);
- ``mind.hold(joint, state, warning, interval)`` / ``mind.reassess(joint, outcome)``: hold
  a model's first recommendation without acting on it, and settle it at a later reading:
  ``upheld``, ``renewed`` or ``withdrawn`` (Sec. 4.1.3; plans/responses.plan holds the
  constraint a Future Pain recommends). The mind believes ``held(J, State, Warning,
  Interval)`` meanwhile, and the reading's record says what was held and how it was
  reassessed.

They change the beliefs ``attention/1``, ``cdv/1``, ``attention_since/1`` (the robot's
time of the last shift), ``mind_state/1``, ``last_alert/2`` and ``speaking/2``, which plans
can test and react to (plans/attention.plan moves attention with them). ``mind.alert`` completes at once (a
plan never waits for the words), but the mind holds ``speaking(Level, Text)`` for as long
as saying the text takes: ``param speech_s_per_char`` seconds a character, counted
from the alert's time and ended by the first reading at or after it (``tick``). Plans
use it to pace their alerts (plans/paced_alerts.plan). The awareness regions are the program's
``awareness_region`` declarations (Fig. 4.2's six when it declares none). The initial
CDV is drawn from the agent's seeded generator, or preset with ``set_cdv``. Joint stiffness (atomic action iii) needs a body: robot
plugins provide it.
"""

from __future__ import annotations

from .consciousness import AwarenessRegion, ConsciousnessDirection
from ..core.values import Atom
from ..core.registry import ActionError, Registry

PLUGIN = "mind"
CONSTRAINED, UNCONSTRAINED = Atom("constrained"), Atom("unconstrained")
# NAO's text-to-speech at its default rate (about 170 words a minute): a program that
# declares no `param speech_s_per_char` speaks at this rate.
SPEECH_S_PER_CHAR = 0.07


def tick(agent, now: float) -> None:
    """End the ``speaking`` beliefs whose words are over by ``now`` (raises -speaking), and
    the timers that have run out by then (raises -timer)."""
    until = getattr(agent, "_speaking_until", None)
    if until:
        for args, end in list(until.items()):
            if end <= now + 1e-9:
                del until[args]
                agent.forget("speaking", args)
    timers = getattr(agent, "_timers", None)
    if timers:
        for name, end in list(timers.items()):
            if end <= now + 1e-9:
                del timers[name]
                agent.forget("timer", (name,))
                agent.believe("elapsed", (name,), replace=False)


def direction(agent) -> ConsciousnessDirection:
    cd = getattr(agent, "_consciousness", None)
    if cd is None:
        cd = agent._consciousness = ConsciousnessDirection(
            tuple(AwarenessRegion(*a) for a in agent.program.awareness))
    return cd


_MIND_STATE = ("current", "mind_state", 1)  # the belief key of mind_state/1
_IS_CONSTRAINED = (CONSTRAINED,)


def is_constrained(agent) -> bool:
    return agent.beliefs.holds(_MIND_STATE, _IS_CONSTRAINED)


def set_cdv(agent, cdv: int) -> None:
    """Point the consciousness direction at ``cdv``; attention follows its region, and
    ``attention_since`` says when it last moved to another region."""
    region = direction(agent).region_of(cdv)
    moved = not agent.believes("attention", (region,))
    agent.believe("cdv", (int(cdv),))
    agent.believe("attention", (region,))
    if moved or agent.value_of("attention_since") is None:
        agent.believe("attention_since", (float(agent.now()),))


def _start(agent) -> None:
    agent.believe("mind_state", (UNCONSTRAINED,))
    set_cdv(agent, direction(agent).random_cdv(agent.rng))


REASSESSED = ("upheld", "renewed", "withdrawn")
WARNINGS = ("none", "future_pain", "next_pain", "in_pain")
# the alert levels with a meaning: Stop Now (counted as the mind's decision), the warnings'
# own and those the shipped plans give; a plan may give a level of its own
ALERT_LEVELS = ("info", "future_pain", "next_pain", "in_pain", "stop_now", "no_resist",
                "repeated", "maintenance")


def reassessment_text(note: dict) -> str:
    """One hold or reassessment of a reading's record, in words (replay, report)."""
    what = f"{note['held']} with {note['warning'].replace('_', ' ')} at interval " \
           f"{note['interval']:g}"
    if "reassessed" not in note:
        return f"first recommendation held: {what}"
    at = note.get("held_at")
    since = f", held at reading {at}" if at is not None else ""
    by = "no danger" if note["by"] == "none" else note["by"].replace("_", " ")
    return f"reassessed: {what}{since}: {note['reassessed']} at a reading of {by}"


def _note(agent, note: dict) -> None:
    """A hold or a reassessment, for the reading's record (MindCore.perceive)."""
    agent.__dict__.setdefault("_recommendations", []).append(note)


def _held(agent, joint: str):
    for args in agent.beliefs.group(_HELD):
        if args[0] == joint:
            return args
    return None


_HELD = ("current", "held", 4)


def register(registry: Registry) -> Registry:
    registry.declare_percept("attention", ("region",), "the awareness region the mind attends to",
                             PLUGIN, key=0)
    registry.declare_percept("mind_state", ("state",), "constrained or unconstrained", PLUGIN,
                             key=0, values={"state": ("constrained", "unconstrained")})
    registry.declare_percept("last_alert", ("level", "text"), "the last verbal alert given",
                             PLUGIN, key=0)
    registry.declare_percept("cdv", ("value",), "the consciousness direction value", PLUGIN)
    registry.declare_percept("speaking", ("level", "text"),
                             "an alert the robot is still saying", PLUGIN)
    registry.declare_percept("attention_since", ("time",),
                             "the robot's time when attention last moved to another region",
                             PLUGIN, key=0)

    @registry.action("mind.alert", (("level", "atom"), ("text", "string")),
                     "Give a verbal alert to the people nearby, e.g. future_pain or stop_now.",
                     known={"level": ALERT_LEVELS})
    def alert(ctx, level, text):
        agent = ctx.agent
        agent.emit_output("alert", text, level=level.name)
        agent.believe("last_alert", (level, text))
        rate = agent.program.params.get("speech_s_per_char", SPEECH_S_PER_CHAR)
        until = agent.__dict__.setdefault("_speaking_until", {})
        until[(level, text)] = agent.now() + float(rate) * len(text)
        agent.believe("speaking", (level, text), replace=False)

    @registry.action("mind.shift_attention", (("region", "number"),),
                     "Move the consciousness direction to an awareness region (1 = upper "
                     "limit subjective).")
    def shift_attention(ctx, region):
        agent = ctx.agent
        cd = direction(agent)
        if region != int(region) or int(region) not in cd.by_number:
            raise ActionError(f"no awareness region {region}; regions: "
                              f"{', '.join(map(str, sorted(cd.by_number)))}")
        if is_constrained(agent) and region != 1:
            raise ActionError("the mind is constrained: attention stays on region 1")
        set_cdv(agent, cd.cdv_for(int(region)))

    @registry.action("mind.explore", (),
                     "Move attention to another awareness region, drawn from the seeded "
                     "generator: the unconstrained mind exploring (Sec. 4.1.1).")
    def explore(ctx):
        agent = ctx.agent
        if is_constrained(agent):
            raise ActionError("the mind is constrained: attention stays on region 1")
        cd = direction(agent)
        here = agent.value_of("attention")
        others = [r for r in cd.regions if r.number != here] or list(cd.regions)
        region = agent.rng.choice(others)
        set_cdv(agent, agent.rng.randint(region.cdv_from, region.cdv_to))

    @registry.action("mind.constrain", (), "Constrain the mind: attention locks on region 1.")
    def constrain(ctx):
        agent = ctx.agent
        agent.believe("mind_state", (CONSTRAINED,))
        set_cdv(agent, direction(agent).cdv_for(1))  # Table 6.82: CDV 24, region 1

    @registry.action("mind.release", (), "Release the mind: attention may explore again.")
    def release(ctx):
        ctx.agent.believe("mind_state", (UNCONSTRAINED,))

    registry.declare_percept("timer", ("name",),
                             "a timer mind.start_timer started that has neither run out nor "
                             "been stopped", PLUGIN)
    registry.declare_percept("elapsed", ("name",),
                             "a timer that ran out: added (+elapsed) at the first reading at "
                             "or after its time, removed when it is started again", PLUGIN)

    @registry.action("mind.start_timer", (("name", "atom"), ("seconds", "number")),
                     "Start the timer Name, or start it again from now: timer(Name) until "
                     "Seconds have passed, then, at the next reading, elapsed(Name).")
    def start_timer(ctx, name, seconds):
        agent = ctx.agent
        if seconds < 0:
            raise ActionError(f"a timer cannot run for {seconds:g} s")
        agent.__dict__.setdefault("_timers", {})[name] = agent.now() + float(seconds)
        if agent.believes("elapsed", (name,)):
            agent.forget("elapsed", (name,))
        if not agent.believes("timer", (name,)):
            agent.believe("timer", (name,), replace=False)

    @registry.action("mind.stop_timer", (("name", "atom"),),
                     "Stop the timer Name, if it runs: it will not elapse.")
    def stop_timer(ctx, name):
        agent = ctx.agent
        timers = agent.__dict__.get("_timers")
        if timers and name in timers:
            del timers[name]
            agent.forget("timer", (name,))

    registry.declare_percept("held", ("joint", "state", "warning", "interval"),
                             "a first recommendation the mind holds, not acted on, until a "
                             "later reading reassesses it (mind.hold, mind.reassess)", PLUGIN,
                             key=1)

    @registry.action("mind.hold", (("joint", "string"), ("state", "atom"),
                                   ("warning", "atom"), ("interval", "number")),
                     "Hold a model's first recommendation (e.g. constrained, future_pain, "
                     "4) without acting on it, until a later reading reassesses it "
                     "(Sec. 4.1.3).",
                     values={"state": ("constrained", "unconstrained"), "warning": WARNINGS})
    def hold(ctx, joint, state, warning, interval):
        agent = ctx.agent
        old = _held(agent, joint)
        if old is not None:
            raise ActionError(f"a recommendation for {joint} is already held "
                              f"({old[1]}, {old[2]}, {old[3]}): reassess it first")
        agent.believe("held", (joint, state, warning, interval), replace=False)
        _note(agent, {"joint": joint, "held": state.name, "warning": warning.name,
                      "interval": interval})

    @registry.action("mind.reassess", (("joint", "string"), ("outcome", "atom")),
                     "Settle the recommendation held for a joint: upheld (acted on), "
                     "renewed (held again, e.g. at a new interval) or withdrawn (kept as "
                     "history only) (Sec. 4.1.3).",
                     values={"outcome": REASSESSED})
    def reassess(ctx, joint, outcome):
        agent = ctx.agent
        if outcome.name not in REASSESSED:
            raise ActionError(f"no outcome {outcome.name}; outcomes: {', '.join(REASSESSED)}")
        old = _held(agent, joint)
        if old is None:
            raise ActionError(f"no recommendation is held for {joint}")
        agent.forget("held", old)
        _note(agent, {"joint": joint, "reassessed": outcome.name, "held": old[1].name,
                      "warning": old[2].name, "interval": old[3]})

    registry.starters.append(_start)
    return registry
