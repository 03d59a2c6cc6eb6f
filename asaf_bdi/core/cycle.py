"""The reasoning cycle, as named steps (Jason's TransitionSystem, Gwendolen's rules).

Each step is a small function of the agent and ``rec``, the flat list the cycle's trace
record's entries go to (core/trace.py; None when no one is tracing). ``STEPS`` is the
cycle, in order; ``Agent.cycle`` runs them, the reference driver (a step whose input is
empty does nothing), and ``Agent.run_until_idle`` fuses them into one loop for speed.

    perceive -> revise beliefs -> action feedback -> reassess waiting intentions -> events
    -> select event-goal pair -> applicable plans -> select intention (round robin)
    -> execute one step -> clear finished intentions
"""

from __future__ import annotations

import heapq

from .intentions import Intention
from .trace import SELECTED


def perceive(agent, rec) -> None:
    """Take every percept and message the sensors and other agents have pushed."""
    inbox = agent.inbox
    batch = []
    while inbox:
        batch.append(inbox.popleft())
    agent._percepts = batch


def revise_beliefs(agent, rec) -> None:
    """Belief revision: a percept replaces the belief it updates (by its key arguments)."""
    revise = agent.revise
    for item in agent._percepts:
        revise(item, rec)


def process_feedback(agent, rec) -> None:
    """Completed asynchronous actions resume the intentions that wait for them."""
    feedback = agent.feedback
    while feedback:
        handle = feedback.popleft()
        agent.action_completed(handle)
        entry = agent.waiting.pop(handle.id, None)
        if entry is None:
            continue  # completed before it was waited for: already handled at dispatch
        agent._unwatch(handle.id)
        intention, leaf = entry
        agent.executor.resume(intention, handle, leaf, rec)
        agent.runnable.append(intention)


# Reassess only the waiting intentions whose conditions read a changed belief; False
# keeps to the plain path, every waiting intention (the tests compare the two).
REASSESS_WATCHED = True


def reassess(agent, rec) -> None:
    """The belief state changed: an intention waiting for an action whose maintenance
    condition (`while`) no longer holds is dropped now, not when its action completes
    (thesis Sec. 4.1.3: the first recommendation is reassessed whenever the beliefs
    change). Runnable intentions are reassessed before each of their steps."""
    if agent.belief_version == agent._reassessed:
        return
    agent._reassessed = agent.belief_version
    executor = agent.executor
    # only those whose conditions read a belief changed since the last time (Agent._watch):
    # the others' conditions would give what they gave then. In the order they began to
    # wait, which is their handles' order.
    changed, agent._changed = agent._changed, set()
    if not REASSESS_WATCHED:  # the plain path: every waiting intention
        checked = agent.waiting
    else:
        checked = set(agent._watch_every)
        watching = agent._watching
        for key in changed:
            watchers = watching.get(key)
            if watchers:
                checked.update(watchers)
    waiting = agent.waiting
    for handle_id in sorted(checked):
        intention = waiting[handle_id][0]  # a watched one waits (Agent._unwatch)
        if not executor.reassess(intention, rec):
            continue
        del waiting[handle_id]  # its action's outcome no longer matters to it
        agent._unwatch(handle_id)
        if intention.frames:
            agent.runnable.append(intention)
        elif rec is not None:
            agent.finished(intention, rec)


def match_events(agent, rec) -> None:
    """Each event adopts the goal of every event-goal pair it matches, once, into the queue."""
    events = agent.events
    if not events:
        return
    agent.events = []
    for event in events:
        agent.match(event, rec)


def select_pair(agent, rec) -> None:
    """Serve the Event-Goal Pair Queue: the highest priority first, then arrival order."""
    agent._selected = heapq.heappop(agent.egpq) if agent.egpq else None


def applicable_plans(agent, rec) -> None:
    """The selected pair's goal becomes a new intention with its first applicable plan."""
    chosen = agent._selected
    if chosen is None:
        return
    _, _, pair, args, trigger = chosen
    if len(agent.runnable) + len(agent.waiting) >= MAX_INTENTIONS:
        agent._overload(pair, args, f"the agent already pursues {MAX_INTENTIONS} intentions")
        return
    agent._next_intention += 1
    intention = Intention(agent._next_intention, (pair.goal[0], args))
    if rec is not None:
        rec.extend((SELECTED, pair.at, pair.goal[0], args, pair.priority,
                    intention.id, trigger))
    agent.executor.adopt(intention, pair.goal, args, rec)
    if intention.frames:
        agent.runnable.append(intention)
    elif rec is not None:
        agent.finished(intention, rec)


def select_intention(agent, rec) -> None:
    """Round robin over the runnable intentions, so none starves."""
    agent._current = agent.runnable.popleft() if agent.runnable else None


def execute(agent, rec) -> None:
    """One step of the selected intention: mental operations up to one atomic action."""
    intention = agent._current
    if intention is None:
        return
    agent.executor.step(intention, rec)
    agent.requeue(intention)


def clear_finished(agent, rec) -> None:
    """An intention with no frames left is done; record how it ended."""
    intention = agent._current
    if rec is not None and intention is not None and not intention.frames:
        agent.finished(intention, rec)
    agent._current = None


MAX_INTENTIONS = 10_000  # live intentions (runnable or waiting); a pair past it is refused

STEPS = (perceive, revise_beliefs, process_feedback, reassess, match_events, select_pair,
         applicable_plans, select_intention, execute, clear_finished)
