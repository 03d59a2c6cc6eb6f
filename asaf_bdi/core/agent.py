"""The agent: its circumstance (beliefs, events, the Event-Goal Pair Queue, intentions)
and the interface that sensors, actions and other agents use."""

from __future__ import annotations

import heapq
import random
from collections import deque
from typing import Callable, Optional

from ..lang.diagnostics import PlanError
from .registry import ActionContext, ActionError, ActionHandle, Registry
from .beliefs import CURRENT, STATES, BeliefBase
from .compile import UNBOUND, ByArgument, compile_program
from . import cycle as _cycle
from .cycle import STEPS, applicable_plans, process_feedback, reassess
from .intentions import Executor, GoalFailure, Intention, first_applicable
from .trace import (ACTION, ADOPTED, CHANGE, EVENT, FINISHED, GIVEN, INBOX, PERCEPT, SELECTED,
                    CycleTrace)
from .values import show_literal, to_json

MAX_BELIEFS = 100_000  # beliefs an agent may hold; a `+b` past it fails its step
MAX_QUEUED = 10_000  # goals waiting in the Event-Goal Pair Queue; more are refused, reported
MAX_KEPT = 10_000  # outputs and unhandled failures an agent keeps; older ones are counted only


class Kept(list):
    """The most recent entries of a stream that may be endless (an agent's outputs, its
    unhandled failures), at least ``limit`` of them and never more than twice that, with
    ``total``, how many there ever were. A list, so that it reads as one; ``since(n)``
    gives the entries added after ``total`` was ``n``."""

    def __init__(self, limit: int = MAX_KEPT):
        super().__init__()
        self.limit, self.total = limit, 0

    def append(self, entry) -> None:
        super().append(entry)
        self.total += 1
        if len(self) > 2 * self.limit:  # drop the oldest in one go: amortised O(1)
            del self[:len(self) - self.limit]

    @property
    def dropped(self) -> int:
        return self.total - len(self)

    def since(self, total: int) -> list:
        new = min(self.total - total, len(self))
        return self[len(self) - new:] if new > 0 else []
_EVAL_ERRORS = (ArithmeticError, TypeError, ValueError)


class Agent:
    """One BDI agent running a checked program against a plugin registry.

    ``seed`` seeds the agent's random generator (``random()`` in plans, and plugins that
    draw through ``agent.rng``), so a run is a function of its percepts and its seed.
    ``trace`` is called with one record per cycle (see schema/trace.schema.json). With
    ``trace_beliefs`` False the records leave percepts, belief changes and events empty:
    the decisions (pairs, steps, actions, failures) cost far less to record.
    """

    def __init__(self, program, registry: Registry, *, seed: int = 0, name: str = "agent",
                 trace: Optional[Callable[[dict], None]] = None, trace_beliefs: bool = True):
        self.name = name
        self.registry = registry
        self.seed = seed
        self.rng = random.Random(seed)
        self.beliefs = BeliefBase()
        compiled, diags = compile_program(program.items, registry, program.sources, runtime=self)
        errors = [d for d in diags if d.is_error]
        if errors:
            raise PlanError(errors)
        self.program = compiled
        self._plans = compiled.plans
        missing = sorted({leaf_action for leaf_action in _actions_used(compiled)
                          if leaf_action not in registry.impls})
        if missing:
            raise PlanError([_no_impl(name_, registry) for name_ in missing])
        # kind -> key -> pairs: which events any pair listens to (others are never raised)
        self.pairs_on: dict = {k: {} for k in ("+", "-", "~", "+!", "-!", "pain", "message")}
        for (kind, key), pairs in compiled.pairs.items():
            self.pairs_on[kind][key] = pairs
        self._on_changed = self.pairs_on["~"]
        self._on_adopted = self.pairs_on["+!"]
        self._on_added, self._on_removed = self.pairs_on["+"], self.pairs_on["-"]
        self.percept_keys = {sig: spec.key for sig, spec in registry.percepts.items()}
        # a percept name declared with one arity -> (arity, key arguments, its current
        # belief key): push_percept's usual case, one string lookup and one key tuple
        arities: dict = {}
        for (pname, arity) in registry.percepts:
            arities.setdefault(pname, []).append(arity)
        self._percept_names = {
            pname: (ars[0], self.percept_keys[(pname, ars[0])], (CURRENT, pname, ars[0]))
            for pname, ars in arities.items() if len(ars) == 1}
        for (pname, arity), spec in registry.percepts.items():
            if spec.key:
                for state in STATES:
                    self.beliefs.index((state, pname, arity))
        self.inbox: deque = deque()
        self.feedback: deque = deque()
        self.events: list = []
        self.egpq: list = []
        self.runnable: deque = deque()
        self.waiting: dict = {}
        self.executor = Executor(self)
        self.cycle_no = 0
        self.time = 0.0
        self._trace = None
        self._trace_beliefs = trace_beliefs
        # whether the records keep the goals adopted into the Event-Goal Pair Queue
        # (``adopted``) and the intentions that finished (``finished``): a sink that keeps
        # only what the database stores (the goals selected, the steps, the actions) turns
        # it off, and the run then neither records nor sends them
        self.trace_queue = True
        self.unhandled_failures: Kept = Kept()
        self.outputs: Kept = Kept()
        self.on_output: Optional[Callable[[dict], None]] = None
        self.clock: Optional[Callable[[], float]] = None  # the robot's time, between percepts too
        self.on_unhandled: Optional[Callable[[dict], None]] = None
        # on_action_done(handle id, intention id, name, args, status, error): every action's
        # outcome, at dispatch when it completed at once, else when its handle completed
        self.on_action_done: Optional[Callable] = None
        self._seq = 0
        self._next_intention = 0
        self._handle_ids = 0
        self._reporting: dict = {}  # handle id -> intention id, for on_action_done
        self._rec = None
        self._percepts = ()
        self._selected = None
        self._current = None
        self.beliefs.on_change = self._belief_changed
        self._facts: dict = {}  # belief key -> what _replace needs of it (_learn_key)
        # what run_until_idle keeps in locals, made once: the queues and the bound methods
        self._fused = (self.inbox, self.feedback, self.egpq, self.runnable, self.waiting,
                       self.pairs_on, self.executor.step, self.executor.adopt,
                       self.match_pair, self._replace, heapq.heappush, heapq.heappop)
        # maintenance conditions (`while`): a change to a belief one reads bumps
        # belief_version, and intentions are reassessed against it before they go on
        self._maint_keys = frozenset(compiled.maintained_keys)
        self.belief_version = 0
        self._reassessed = 0  # the belief_version the waiting intentions were checked at
        # Only the waiting intentions whose conditions read a changed belief are checked:
        # the keys changed since the last reassessment; key -> {handle id: None} of the
        # waiting intentions that read it; those that read anything (they draw random
        # numbers); and what each waiting intention was registered under (_watch).
        self._changed: set = set()
        self._watching: dict = {}
        self._watch_every: dict = {}
        self._watched: dict = {}
        self.beliefs.watch_add = set(self.pairs_on["+"]) | self._maint_keys
        self.beliefs.watch_remove = set(self.pairs_on["-"]) | self._maint_keys
        for start in registry.starters:
            start(self)
        for key, args in compiled.initial:
            self.beliefs.add(key, args, 0.0)
        self.trace = trace

    # ---- what sensors, other agents and the ASAF call
    def push_percept(self, name: str, args, state: str = CURRENT, time: Optional[float] = None):
        if type(args) is not tuple:
            args = tuple(args)
        known = self._percept_names.get(name)
        if known is not None and state is CURRENT and known[0] == len(args):  # the usual
            self.inbox.append(("percept", known[2], args, time, known[1]))
            return
        n = len(args)
        key_args = self.percept_keys.get((name, n))
        if key_args is None:
            raise ValueError(f"percept {name}/{n} is not declared by any plugin")
        if state is not CURRENT and state not in STATES:
            raise ValueError(f"unknown belief state {state!r}")
        self.inbox.append(("percept", (state, name, n), args, time, key_args))

    def tell(self, sender: str, name: str, args=()) -> None:
        """A message from another agent: raises ``message name(args) from sender``."""
        args = tuple(args)
        self.inbox.append(("message", (name, len(args)), args, None, sender))

    def evoke_pain(self, name: str, args=()) -> None:
        """Raise ``pain name(args)``; the ASAF reasoning calls this."""
        args = tuple(args)
        self.inbox.append(("pain", (name, len(args)), args, None, None))

    def emit_output(self, kind: str, text: str, **extra) -> None:
        entry = {"kind": kind, "text": text, "time": self.now(), "cycle": self.cycle_no}
        entry.update(extra)
        self.outputs.append(entry)
        if self.on_output is not None:
            self.on_output(entry)

    def now(self) -> float:
        """The robot's clock when a plugin set one (``clock``), else the last percept's time."""
        return self.clock() if self.clock is not None else self.time

    def believes(self, name: str, args=(), state: str = CURRENT) -> bool:
        args = tuple(args)
        return self.beliefs.holds((state, name, len(args)), args)

    def believe(self, name: str, args, state: str = CURRENT, replace: bool = True) -> None:
        """Set a belief from a plugin (e.g. an action's effect), raising its events."""
        args = tuple(args)
        key = (state, name, len(args))
        if replace:
            self._replace(key, args, 0)
        else:
            self.beliefs.add(key, args, self.time)

    def beliefs_of(self, name: str, state: str = CURRENT) -> list:
        """The argument tuples of every belief ``name`` the agent holds in ``state``
        (current, prediction or special), in the order they were added; atoms come back as
        their names, numbers and strings as themselves."""
        out = []
        for (st, n, _), args in self.beliefs.all():
            if st == state and n == name:
                out.append(tuple(to_json(a) for a in args))
        return out

    def intentions(self) -> list:
        """The intentions under way: ``id``, the root ``goal`` (as a plan writes it), the
        goal ``stack`` from root to the one being pursued, and whether it ``waits`` for
        an action to complete."""
        live = list(self.runnable)
        live += [i for i, _ in self.waiting.values() if i not in live]
        return [{"id": i.id, "goal": i.root, "stack": [f.goal_text() for f in i.frames],
                 "waits": i.waiting is not None} for i in live if not i.finished]

    def forget(self, name: str, args, state: str = CURRENT) -> None:
        """Remove a belief from a plugin, raising ``-name(args)``."""
        args = tuple(args)
        self.beliefs.remove((state, name, len(args)), args)

    # ---- running
    @property
    def idle(self) -> bool:
        return not (self.inbox or self.events or self.egpq or self.runnable or self.feedback)

    @property
    def trace(self):
        return self._trace

    @trace.setter
    def trace(self, sink) -> None:
        """A callable that gets each cycle's record: the CycleTrace itself when it says
        ``lazy_trace = True`` (trace.TraceRecorder, trace.JsonLinesWriter), else its dict."""
        self._trace = sink
        self._in_place = getattr(sink, "in_place", None)  # a TraceRecorder's store
        self._deliver = sink if getattr(sink, "lazy_trace", False) else \
            (lambda rec: sink(rec.to_dict()))  # not the sink itself: the named steps run
        self.beliefs.watch_all = sink is not None and self.trace_beliefs

    @property
    def trace_beliefs(self) -> bool:
        return self._trace_beliefs

    @trace_beliefs.setter
    def trace_beliefs(self, on: bool) -> None:
        self._trace_beliefs = on
        self.beliefs.watch_all = self._trace is not None and on

    def cycle(self) -> Optional[dict]:
        """One reasoning cycle: the steps of ``cycle.STEPS``, in order. Traced, each step
        records what it does into the cycle's trace record (built lazily: core/trace.py),
        which goes to the sink and is returned. This is the reference driver of the cycle;
        ``run_until_idle`` fuses the same steps into one loop for speed."""
        self.cycle_no += 1
        if self._trace is None:
            for step in STEPS:
                step(self, None)
            return None
        record = CycleTrace(self.name, self.cycle_no, self.time)
        rec = record.entries  # what the steps extend
        self._rec = rec if self._trace_beliefs else None
        for step in STEPS:
            step(self, rec)
        self._rec = None
        record.time = self.time
        self._deliver(record)
        return record

    def run_until_idle(self, max_cycles: int = 10_000) -> int:
        """Run cycles until nothing is left to do (waiting actions aside).

        Untraced, or traced by a sink that takes raw records, this is ``cycle()`` run until
        idle with its steps fused into one loop, the agent's queues in locals and the
        common cases inline (percepts revised, pass-through pairs matched, goals adopted,
        intentions requeued); ``traced``: each cycle's record goes raw to the sink. A sink
        that takes dicts runs ``cycle()``, the named steps, which are the reference. The
        two drivers exist for speed alone (docs/architecture.md, "Two drivers of the
        cycle", has the measurement); tests/test_fast_path.py holds them equal, traced
        and not, on generated programs."""
        if self._trace is not None and self._deliver is not self._trace:
            n = 0
            while n < max_cycles and (self.inbox or self.events or self.egpq or self.runnable
                                      or self.feedback):
                self.cycle()
                n += 1
            return n
        deliver = self._trace
        traced = deliver is not None
        # a TraceRecorder: each cycle's record is written into its store in place, as
        # trace.InPlace describes, unless one is open there already (an agent run from
        # a cycle). A record of its own per cycle, copied in at the end, cost a traced
        # peer benchmark 6.4% of its instructions (callgrind).
        in_place = self._in_place
        if in_place is not None:
            flat, starts = in_place.entries, in_place.starts
        (inbox, feedback, egpq, runnable, waiting, pairs_on, executor_step, adopt, match_pair,
         replace, heappush, heappop) = self._fused
        beliefs_traced = traced and self._trace_beliefs
        queue_traced = traced and self.trace_queue
        maintains = self.executor.maintains  # `while` conditions: waiting ones are watched
        record = rec = brec = None  # the cycle's record; the flat list its entries go to
        n = 0
        try:
            while n < max_cycles and (inbox or self.events or egpq or runnable or feedback):
                n += 1
                self.cycle_no += 1
                if traced:
                    if in_place is not None and in_place.open_at < 0:
                        in_place.open_at = len(flat)
                        flat += (self.name, self.cycle_no, 0.0, 0)
                        record, rec = in_place, flat
                    else:
                        record = CycleTrace(self.name, self.cycle_no, self.time)
                        rec = record.entries
                    brec = self._rec = rec if beliefs_traced else None
                while inbox:  # perceive and revise beliefs
                    kind, key, args, at, extra = inbox.popleft()
                    if at is not None and at > self.time:
                        self.time = float(at)
                    if kind == "percept":
                        if brec is not None:
                            brec.extend((PERCEPT, key, args, self.time))
                        replace(key, args, extra)
                        continue
                    if brec is not None:
                        brec.extend((INBOX, kind, key, args, self.time))
                    if key in pairs_on[kind]:
                        self.events.append((kind, key, args, extra))
                if feedback:
                    process_feedback(self, rec)
                # only an intention that waits needs reassessing (with none waiting,
                # reassess only notes the belief version and records nothing)
                if waiting and self.belief_version != self._reassessed:
                    reassess(self, rec)
                events = self.events
                if events:  # match_events and Agent.match, pass-through pairs inline
                    self.events = []
                    for event in events:
                        if brec is not None:
                            rec.extend((EVENT, event))
                        trigger = event if rec is not None else ""  # kept for the trace only
                        pairs = pairs_on[event[0]].get(event[1], ())
                        if type(pairs) is ByArgument:  # only those that can match
                            pairs = pairs.candidates(event[2])
                        for pair in pairs:
                            direct = pair.direct
                            if direct is None or len(egpq) >= MAX_QUEUED:
                                match_pair(pair, event, rec, trigger)
                                continue
                            eargs = event[2]
                            gargs = eargs if pair.identity else tuple([eargs[i] for i in direct])
                            self._seq += 1
                            heappush(egpq, (-pair.priority, self._seq, pair, gargs, trigger))
                            if queue_traced:
                                rec.extend((ADOPTED, pair.at, pair.goal[0], gargs,
                                            pair.priority, event))
                if egpq:
                    chosen = heappop(egpq)
                    if len(runnable) + len(waiting) < _cycle.MAX_INTENTIONS:  # applicable_plans
                        _, _, pair, args, trigger = chosen
                        goal = pair.goal
                        self._next_intention += 1
                        intention = Intention(self._next_intention, (goal[0], args))
                        if rec is not None:
                            rec.extend((SELECTED, pair.at, goal[0], args, pair.priority,
                                        intention.id, trigger))
                        adopt(intention, goal, args, rec)
                        if intention.frames:
                            runnable.append(intention)
                        elif rec is not None:
                            self.finished(intention, rec)
                    else:
                        self._selected = chosen
                        applicable_plans(self, rec)
                if runnable:  # one step of the next intention, round robin; then requeue it
                    intention = runnable.popleft()
                    executor_step(intention, rec)
                    if intention.frames:
                        if intention.waiting is None:
                            runnable.append(intention)
                        else:
                            handle, leaf = intention.waiting
                            waiting[handle.id] = (intention, leaf)
                            if maintains:
                                self._watch(handle.id, intention)
                    elif queue_traced:  # finished(), written out: one a percept, traced
                        failure = intention.failure
                        rec.extend((FINISHED, intention.id, intention.goal,
                                    "success" if failure is None else "dropped"
                                    if failure.kind == "dropped" else "failure"))
                if traced:
                    self._rec = None
                    if record is in_place:
                        head = in_place.open_at
                        flat[head + 2] = self.time
                        flat[head + 3] = len(flat) - head - 4
                        starts.append(head)
                        in_place.open_at = -1
                        if in_place.held:
                            in_place.place_held(head)
                    else:
                        record.time = self.time
                        deliver(record)
        except BaseException:
            if record is in_place and record is not None:
                in_place.drop_open()  # as an undelivered record: it is not kept
            raise
        return n

    def requeue(self, intention) -> bool:
        """After an intention's step: one with frames left goes back to the runnable queue,
        or waits for its action's handle. False when it has finished."""
        if not intention.frames:
            return False
        if intention.waiting is not None:
            handle, leaf = intention.waiting
            self.waiting[handle.id] = (intention, leaf)
            if self.executor.maintains:
                self._watch(handle.id, intention)
        else:
            self.runnable.append(intention)
        return True

    def _watch(self, handle_id, intention) -> None:
        """Register a waiting intention under the belief keys its frames' maintenance
        conditions read, so that reassessing after a change checks it only when it reads
        the changed belief (cycle.reassess)."""
        every, keys = False, set()
        for frame in intention.frames:
            for owner in (frame.plan, frame.info):  # the plan's `while`, and its goal's
                if owner is not None and owner.maintain is not None:
                    read = owner.maintain_keys
                    if read is None:
                        every = True
                    else:
                        keys |= read
        if every:
            self._watch_every[handle_id] = None
            self._watched[handle_id] = None
        elif keys:
            for key in keys:
                watchers = self._watching.get(key)
                if watchers is None:
                    watchers = self._watching[key] = {}
                watchers[handle_id] = None
            self._watched[handle_id] = keys

    def _unwatch(self, handle_id) -> None:
        """The intention waiting on ``handle_id`` waits no more."""
        if handle_id not in self._watched:
            return
        keys = self._watched.pop(handle_id)
        if keys is None:
            del self._watch_every[handle_id]
            return
        for key in keys:
            watchers = self._watching[key]
            del watchers[handle_id]
            if not watchers:
                del self._watching[key]

    def revise(self, item, rec) -> None:
        """Apply one inbox item: ``(kind, key, args, time, extra)``; extra is the percept's
        number of key arguments, or a message's sender."""
        kind, key, args, time, extra = item
        if time is not None and time > self.time:
            self.time = float(time)
        rec = self._rec  # None unless beliefs are traced
        if kind == "percept":
            if rec is not None:
                rec.extend((PERCEPT, key, args, self.time))
            self._replace(key, args, extra)
            return
        if rec is not None:
            rec.extend((INBOX, kind, key, args, self.time))
        if key in self.pairs_on[kind]:
            self.events.append((kind, key, args, extra))

    def _belief_changed(self, op: str, key, args) -> None:
        if key in self._maint_keys:
            self.belief_version += 1
            self._changed.add(key)
        rec = self._rec
        if rec is not None:
            rec.extend((CHANGE, op, key, args))
        if key in (self._on_added if op == "+" else self._on_removed):
            self.events.append((op, key, args, None))

    def update_belief(self, op: str, key, spec, env) -> None:
        """A plan's ``+b``, ``-b`` or ``-+b`` (the commonest in a pain response: first)."""
        if op == "-+":
            self._replace(key, spec(env), 0)
            return
        bb = self.beliefs
        if op == "+":
            if bb.count >= MAX_BELIEFS:  # the plan's step fails, at its location
                raise ValueError(f"the belief base is full: it holds {MAX_BELIEFS} beliefs")
            bb.add(key, spec(env), self.time)
        else:
            for args in spec(bb, env):
                bb.remove(key, args)

    def _replace(self, key, args: tuple, key_args: int) -> None:
        """Replace the beliefs ``args`` supersedes (see BeliefBase.replace), raising
        ``-b``, ``+b`` and ``~b`` (when one was there before) for the pairs that listen."""
        group, index, raises = self._facts.get(key) or self._learn_key(key)
        if index is None:
            swap = len(group) == 1  # one reading replaced by the next: the usual
            if swap:
                for old in group:
                    break
        elif key_args:  # the readings of one joint (say) replaced by its next
            bucket = index.get(args[0])
            swap = bucket is not None and len(bucket) == 1
            if swap:
                for old in bucket:
                    break
        else:
            swap = False
        if swap:
            if old == args:
                return
            if not key_args or old[:key_args] == args[:key_args]:
                del group[old]  # BeliefBase.group_of: the agent may swap one for another
                group[args] = self.time
                if index is not None:  # BeliefBase.index_of: the same for the index
                    del bucket[old]
                    bucket[args] = None
                rec = self._rec
                if rec is not None:
                    rec.extend((CHANGE, "-", key, old, CHANGE, "+", key, args))
                if raises is not None:  # what on_change would have done for the two changes
                    maintained, removed, added, changed = raises
                    if maintained:
                        self.belief_version += 1
                        self._changed.add(key)
                    if removed:
                        self.events.append(("-", key, old, None))
                    if added:
                        self.events.append(("+", key, args, None))
                    if changed:
                        self.events.append(("~", key, args, None))
                return
        # the general case: the belief base tells _belief_changed
        if self.beliefs.replace(key, args, self.time, key_args) is not None \
                and key in self._on_changed:
            self.events.append(("~", key, args, None))

    def _learn_key(self, key) -> tuple:
        """What ``_replace`` needs to know of a belief key, decided once (after the program's
        compilation asked for its indexes): its group, its first-argument index (or None),
        and what a change to it raises: None, or whether a maintenance condition reads it
        and whether pairs listen to ``-``, ``+`` and ``~`` of it."""
        raises = (key in self._maint_keys, key in self._on_removed, key in self._on_added,
                  key in self._on_changed)
        raises = raises if any(raises) else None
        bb = self.beliefs
        if bb.indexed_later(key):  # changed through the belief base only: an empty group
            facts = ({}, None, raises)  # of its own never swaps (_replace)
        else:
            facts = (bb.group_of(key), bb.index_of(key), raises)
        self._facts[key] = facts
        return facts

    def value_of(self, name: str, state: str = CURRENT):
        """The argument of the one-argument belief ``name`` (e.g. cdv, attention), or None."""
        for args in self.beliefs.group((state, name, 1)):
            return args[0]
        return None

    def match(self, event, rec) -> None:
        pairs = self.pairs_on[event[0]].get(event[1])
        trigger = event if rec is not None else ""  # the selected pair's trigger, in the trace
        if self._rec is not None:
            rec.extend((EVENT, event))
        if pairs:
            if type(pairs) is ByArgument:
                pairs = pairs.candidates(event[2])
            for pair in pairs:
                self.match_pair(pair, event, rec, trigger)

    def match_pair(self, pair, event, rec, trigger="") -> None:
        """Adopt ``pair``'s goal for ``event`` into the Event-Goal Pair Queue when the pair
        applies; an evaluation error or a full queue is reported."""
        try:
            args = _pair_goal(pair, event)
        except _EVAL_ERRORS as err:
            if rec is not None:
                rec.extend((GIVEN["failures"], {
                    "intention": 0, "goal": pair.text, "handled": False, "error": "eval",
                    "message": str(err), "action": "", "at": pair.at}))
            return
        if args is None:
            return
        if len(self.egpq) >= MAX_QUEUED:
            self._overload(pair, args)
            return
        self._seq += 1
        heapq.heappush(self.egpq, (-pair.priority, self._seq, pair, args, trigger))
        if rec is not None and self.trace_queue:
            rec.extend((ADOPTED, pair.at, pair.goal[0], args, pair.priority, event))

    def _overload(self, pair, args, why: str = "") -> None:
        """An event storm filled the Event-Goal Pair Queue (or the agent's intentions): the
        goal is not adopted, and that is reported as an unhandled failure at the pair."""
        goal = show_literal(CURRENT, pair.goal[0], args)
        why = why or f"the Event-Goal Pair Queue holds {MAX_QUEUED} goals"
        entry = {"agent": self.name, "cycle": self.cycle_no, "intention": 0, "goal": goal,
                 "error": "overload", "message": f"not adopted: {why}", "action": "",
                 "at": pair.at}
        self.unhandled_failures.append(entry)
        if self.on_unhandled is not None:
            self.on_unhandled(entry)

    def select_plan(self, sig, args):
        """The first applicable plan for goal ``sig(args)`` and its variables, or (None, None)."""
        return first_applicable(self._plans.get(sig, ()), args)

    def failure_handler(self, sig, args, failure: GoalFailure):
        pairs = self.program.pairs.get(("-!", sig))
        if not pairs:
            return None
        event = ("-!", sig, args, failure)
        best = None
        if type(pairs) is ByArgument:
            pairs = pairs.candidates(args)
        for pair in pairs:
            try:
                gargs = _pair_goal(pair, event)
            except _EVAL_ERRORS:
                continue
            if gargs is not None and (best is None or pair.priority > best[0].priority):
                best = (pair, gargs)
        return best

    def dispatch(self, intention: Intention, spec, args, leaf, rec):
        """Start an action. Returns None when it completed at once with success, else its
        handle (possibly already completed)."""
        self._handle_ids += 1
        impl = self.registry.impls[spec.name]
        try:
            out = impl(ActionContext(self, intention.id, spec), *args)
        except ActionError as err:
            out = ActionHandle(spec.name, args)
            out.fail(str(err))
        except Exception as err:  # a plugin's bug: the action fails, the run goes on
            out = ActionHandle(spec.name, args)
            out.fail(f"{spec.name} raised {type(err).__name__}: {err}")
        done = self.on_action_done
        if not isinstance(out, ActionHandle):
            if done is not None:
                done(self._handle_ids, intention.id, spec.name, args, ActionHandle.SUCCEEDED, "")
            if rec is not None:
                rec.extend((ACTION, intention.id, spec.name, args, "succeeded",
                            self._handle_ids))
            return None
        out.id = self._handle_ids
        if not out.name:
            out.name, out.args = spec.name, args
        if done is not None:
            done(out.id, intention.id, spec.name, args, out.status, out.error)
            if not out.done:
                self._reporting[out.id] = intention.id
        if not out.done:
            out._feedback = self.feedback
            if rec is not None:
                rec.extend((ACTION, intention.id, spec.name, args, "dispatched",
                            out.id))
        return out

    def action_completed(self, handle) -> None:
        """An asynchronous action's handle completed (the cycle's feedback step)."""
        iid = self._reporting.pop(handle.id, None)
        if iid is not None and self.on_action_done is not None:
            self.on_action_done(handle.id, iid, handle.name, handle.args, handle.status,
                                handle.error)

    def unhandled(self, intention: Intention, goal: str, failure: GoalFailure) -> None:
        intention.failure = failure
        entry = {"agent": self.name, "cycle": self.cycle_no, "intention": intention.id,
                 "goal": goal}
        entry.update(failure.as_dict())
        self.unhandled_failures.append(entry)
        if self.on_unhandled is not None:
            self.on_unhandled(entry)

    def finished(self, intention: Intention, rec) -> None:
        if rec is not None and self.trace_queue:
            failure = intention.failure
            result = "success" if failure is None else \
                "dropped" if failure.kind == "dropped" else "failure"
            rec.extend((FINISHED, intention.id, intention.goal, result))


def _pair_goal(pair, event):
    """The goal arguments ``pair`` adopts for ``event``, or None when it does not apply
    (pattern, error/sender pattern or context condition). Evaluation errors propagate. A
    pass-through pair (decided at compile time) takes them from the event's as they are."""
    direct = pair.direct
    if direct is not None:
        eargs = event[2]
        return eargs if pair.identity else tuple([eargs[i] for i in direct])
    env = [UNBOUND] * pair.nslots
    if not pair.match(event[2], env):
        return None
    if pair.bind_extra is not None and not pair.bind_extra(event, env):
        return None
    if pair.context is not None and not pair.context(env):
        return None
    return pair.goal_args(env)


def _actions_used(prog):
    from .compile import K_ACTION
    for plans in prog.plans.values():
        for plan in plans:
            for instr in plan.code:
                if instr.kind == K_ACTION and instr.a is not None:
                    yield instr.a.name


def _no_impl(action: str, registry: Registry):
    from ..lang.diagnostics import Diagnostic
    plugin = registry.actions[action].plugin
    return Diagnostic("error", f"action {action} is declared by {plugin} but no implementation "
                      f"is bound; is the {plugin} plugin active?", "<registry>", 0, 0)
