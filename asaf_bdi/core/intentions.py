"""Intentions: stacks of goal frames, each running a plan body with AND/OR logic.

Semantics (docs/plan-language.md, "Intentions"):
- ``all`` runs its children in order and succeeds when every child succeeds; the first
  failing child fails it. ``any`` tries its children in order and succeeds with the first
  that succeeds; it fails when all fail. A guard that does not hold fails its node
  without running it.
- A plan body is compiled to instructions whose success and failure jumps carry the
  AND/OR structure (``compile.link``); a frame's ``pc`` is where its plan stands.
- One *step* of an intention runs mental operations (let, belief updates, guards,
  sub-goal adoption) up to and including one atomic action, or until the intention
  waits, finishes or reaches ``MAX_OPS`` operations. Actions are asynchronous: the
  intention waits for the handle without blocking the cycle.
- A goal whose plan fails raises ``-!goal`` with the error kind, message, failed action
  and source location. The nearest ``on -!goal`` pair handles it in the same intention;
  the handler's success counts as the goal's success. With no handler the failure
  passes to the parent frame as a failed step (an ``any`` there may recover). An
  intention whose root goal fails unhandled is reported, never dropped in silence.
- An achieve goal succeeds as soon as its condition holds, even mid-plan; when its plan
  ends without the condition holding, a plan is selected again (``retry N`` bounds it).
- A plan or goal with a maintenance condition (``while``) is reassessed whenever a belief
  that condition reads has changed, before the intention's next operation (and, while it
  waits for an action, in the cycle's ``reassess`` step). When the condition no longer
  holds, that frame and every frame above it are dropped and its goal fails with
  ``dropped``: a ``-!goal`` handler may take over, else the failure passes to the parent
  frame; a root goal dropped without a handler ends the intention (``finished`` result
  ``dropped``), and that is not reported as an unhandled failure.
"""

from __future__ import annotations

from .compile import (DONE, FAILED, K_ACTION, K_GUARD, K_LET, K_SUBGOAL, K_SUCCEED, K_UPDATE,
                      UNBOUND, ByArgument)
from .trace import GIVEN, SELECTED, STEP
from .values import Atom, conforms, show, show_literal, to_json

MAX_OPS = 256  # mental operations one step may run before it yields to other intentions
MAX_DEPTH = 1000  # goal frames one intention may stack (runaway recursion fails the goal)
# plan attempts of an achieve goal declared without `retry N`: its plans are selected
# again while its condition does not hold, at most this many times
MAX_ATTEMPTS = 10_000

_EVAL_ERRORS = (ArithmeticError, TypeError, ValueError)


class GoalFailure:
    """Why a goal failed: the content of a ``-!goal`` event."""

    __slots__ = ("kind", "message", "action", "where", "cause")

    def __init__(self, kind: str, message: str, action: str = "", where: str = "",
                 cause: str = ""):
        self.kind, self.message, self.action, self.where = kind, message, action, where
        self.cause = cause or message  # the innermost failure's message

    def values(self) -> tuple:
        return (Atom(self.kind), self.message, self.action, self.where)

    def as_dict(self) -> dict:
        return {"error": self.kind, "message": self.message, "action": self.action,
                "at": self.where}


class Frame:
    """A goal being pursued: its plan, variables and program counter."""

    __slots__ = ("sig", "args", "plan", "code", "env", "pc", "info", "attempts", "handles",
                 "error", "_text")

    def __init__(self, sig, args, plan, env, info, handles=None):
        self.sig, self.args, self.info = sig, args, info
        self.plan, self.code, self.env, self.pc = plan, plan.code, env, plan.entry
        self.attempts = 0
        self.handles = handles  # the GoalFailure this frame is handling (a -!g handler)
        self.error = None
        self._text = None

    def restart(self, plan, env) -> None:
        self.plan, self.code, self.env, self.pc = plan, plan.code, env, plan.entry

    def goal_text(self) -> str:
        text = self._text
        if text is None:  # formatted once: every traced step names its goal
            text = self._text = show_literal("current", self.sig[0], self.args)
        return text


class Intention:
    __slots__ = ("id", "frames", "waiting", "goal", "achieving", "failure", "checked")

    def __init__(self, iid: int, goal: tuple):
        self.checked = -1  # the agent's belief_version its maintenance conditions last held at
        self.id, self.goal = iid, goal  # goal: (name, args) of the root goal
        self.failure = None  # the GoalFailure that ended it, when it failed unhandled
        self.frames: list[Frame] = []
        self.waiting = None  # (handle, instruction) of the action it waits for
        self.achieving = 0  # frames with an achieve condition

    @property
    def finished(self) -> bool:
        return not self.frames

    @property
    def root(self) -> str:
        return show_literal("current", self.goal[0], self.goal[1])


def first_applicable(plans, args):
    """The first of ``plans`` whose head matches ``args`` and whose context condition holds
    (one that cannot be evaluated does not), with its variables; (None, None) if none."""
    if type(plans) is ByArgument:  # only those whose head can match
        plans = plans.candidates(args)
    for plan in plans:
        pad = plan.pad
        if pad is not None:  # a head of plain variables: they are the arguments
            env = [*args, *pad]
        else:
            env = [UNBOUND] * plan.nslots
            if not plan.match(args, env):
                continue
        context = plan.context
        if context is None:
            return plan, env
        try:
            if context(env):
                return plan, env
        except _EVAL_ERRORS:
            continue
    return None, None


def _trace_step(rec, intention: Intention, frame: Frame, instr) -> None:
    """A steps entry: the operation ``instr`` of ``frame``'s plan ran (its goal formatted
    when the record is read)."""
    rec.extend((STEP, intention.id, frame.sig[0], frame.args, instr.text, instr.at))


def _where(pos) -> str:
    return str(pos) if pos is not None else ""


def _advance(frame: Frame, ok: bool) -> None:
    """The instruction at ``pc`` succeeded or failed: jump accordingly."""
    instr = frame.code[frame.pc]
    frame.pc = instr.s if ok else instr.f


def _guard_failure(node) -> GoalFailure:
    failure = node.gfail
    if failure is None:
        failure = node.gfail = GoalFailure("guard", "guard does not hold", "", _where(node.pos))
    return failure


class Executor:
    """Runs intention steps for one agent. Kept apart from the cycle so the AND/OR and
    failure semantics read on their own."""

    def __init__(self, agent):
        self.agent = agent
        self.goals = agent.program.goals
        self.maintains = bool(agent.program.maintained_keys)  # it has `while` conditions
        self._goal_facts: dict = {}  # (name, arity) -> what adopt needs of it (_learn_goal)

    # ---- goal adoption
    def adopt(self, intention: Intention, sig, args, rec, handles=None) -> bool:
        """Push a frame for goal ``sig(args)``; on no plan, run the goal's failure handling."""
        info, plans, plus, plain = self._goal_facts.get(sig) or self._learn_goal(sig)
        frames = intention.frames
        if not plain and info is not None and info.achieve is not None and handles is None \
                and info.achieve(args):
            if frames:
                _advance(frames[-1], True)
            return True
        if len(frames) >= MAX_DEPTH:
            parent = frames[-1]
            at = parent.code[parent.pc] if 0 <= parent.pc < len(parent.code) else None
            self.goal_failed(intention, sig, args, GoalFailure(
                "too_deep", f"more than {MAX_DEPTH} nested goals: runaway recursion of "
                f"{sig[0]}/{sig[1]}", "", _where(at.pos) if at is not None else ""),
                rec, handles)
            return False
        plan, env = first_applicable(plans, args)
        if plan is None:
            why = "no_plan" if not plans else "no_applicable"
            msg = (f"no plan for {sig[0]}/{sig[1]}" if why == "no_plan" else
                   f"no applicable plan for {show_literal('current', sig[0], args)}")
            self.goal_failed(intention, sig, args, GoalFailure(why, msg), rec, handles)
            return False
        frames.append(Frame(sig, args, plan, env, info, handles))
        if plan.maintain is not None or (info is not None and info.maintain is not None):
            intention.checked = -1  # its `while` must hold before the plan's first operation
        if plain:
            return True
        if info is not None and info.achieve is not None:
            intention.achieving += 1
        if plus:
            self.agent.events.append(("+!", sig, args, None))
        return True

    def _learn_goal(self, sig) -> tuple:
        """What ``adopt`` needs of a goal, decided once: its declaration, its plans,
        whether a pair listens to its adoption (``+!g``), and whether it is plain: no
        achieve condition and no such pair, so that adopting it is finding its plan."""
        agent = self.agent
        info = self.goals.get(sig)
        plus = sig in agent._on_adopted
        plain = not plus and (info is None or info.achieve is None)
        facts = self._goal_facts[sig] = (info, agent.program.plans.get(sig, ()), plus, plain)
        return facts

    # ---- failure
    def goal_failed(self, intention, sig, args, failure: GoalFailure, rec, handled_by=None):
        """Goal ``sig(args)`` failed (its frame, if any, is already popped)."""
        agent = self.agent
        goal = show_literal("current", sig[0], args)
        handler = None if handled_by is not None else agent.failure_handler(sig, args, failure)
        if rec is not None:
            entry = {"intention": intention.id, "goal": goal, "handled": handler is not None}
            entry.update(failure.as_dict())
            rec.extend((GIVEN["failures"], entry))
            rec.extend((GIVEN["events"], {"trigger": f"-!{goal}"}))
        if handler is not None:
            pair, hargs = handler
            if rec is not None:
                rec.extend((SELECTED, pair.at, pair.goal[0], hargs, pair.priority,
                            intention.id, None))
            self.adopt(intention, pair.goal, hargs, rec, handles=failure)
            return
        if intention.frames:
            parent = intention.frames[-1]
            # one level of "sub-goal ... failed", then the innermost cause: a deep chain
            # (runaway recursion) stays one line
            parent.error = GoalFailure(failure.kind, f"sub-goal {goal} failed: {failure.cause}",
                                       failure.action, failure.where, failure.cause)
            _advance(parent, False)
        elif failure.kind == "dropped":
            # the reason for the intention is gone and no failure plan took over: it
            # ends, which is not a failure of the plans; the trace says why
            intention.failure = failure
        else:
            agent.unhandled(intention, goal, failure)

    # ---- reassessment
    def reassess(self, intention: Intention, rec) -> bool:
        """Check the maintenance conditions of the intention's frames, outermost first.
        The first that no longer holds is dropped with every frame above it, and its
        goal fails with ``dropped``. True when a frame was dropped."""
        intention.checked = self.agent.belief_version
        frames = intention.frames
        for depth, frame in enumerate(frames):
            plan, info = frame.plan, frame.info
            if plan.maintain is not None and not plan.maintain(frame.env):
                text, pos = plan.maintain_text, plan.maintain_pos
            elif info is not None and info.maintain is not None and not info.maintain(frame.args):
                text, pos = info.maintain_text, info.maintain_pos
            else:
                continue
            for gone in frames[depth + 1:]:
                if gone.info is not None and gone.info.achieve is not None:
                    intention.achieving -= 1
            del frames[depth + 1:]
            intention.waiting = None
            frame.error = GoalFailure("dropped", f"{frame.goal_text()} dropped: its "
                                      f"maintenance condition `{text}` no longer holds",
                                      "", _where(pos))
            frame.pc = FAILED
            if rec is not None:
                rec.extend((GIVEN["steps"], {
                    "intention": intention.id, "goal": frame.goal_text(),
                    "node": f"while {text}", "at": _where(pos)}))
            self._frame_done(intention, frame, rec)
            return True
        return False

    # ---- one step
    def step(self, intention: Intention, rec) -> None:
        """Run the intention's next operations: mental ones up to and including one action,
        or until it waits, finishes or has run ``MAX_OPS`` operations (guards are free).

        The inner loop runs one frame's instructions with its ``pc`` in a local and goes
        back to the outer loop only when the frame stack may have changed (a sub-goal, an
        action, the plan's end) or a belief changed while a maintenance or achieve
        condition may read it: only a belief change can make those conditions change, so
        checking them there and at each frame's entry is checking them before every
        operation."""
        agent = self.agent
        frames = intention.frames
        ops = 0
        maintains = self.maintains
        while frames and ops < MAX_OPS:
            if maintains and intention.checked != agent.belief_version \
                    and self.reassess(intention, rec):
                continue
            if intention.achieving and self._achieved(intention):
                continue
            frame = frames[-1]
            pc = frame.pc
            if pc < 0:
                ops += 1  # a plan that ends at once and is selected again still costs
                if pc == DONE and not intention.achieving and frame.handles is None:
                    # _frame_done's usual case: the plan ended and its goal, which has no
                    # achieve condition, succeeded
                    frames.pop()
                    if frames:
                        _advance(frames[-1], True)
                    continue
                self._frame_done(intention, frame, rec)
                continue
            code, env = frame.code, frame.env
            watch = maintains or intention.achieving
            while pc >= 0:  # one frame's instructions
                instr = code[pc]
                kind = instr.kind
                if kind == K_GUARD:
                    try:
                        holds = instr.a(env)
                    except _EVAL_ERRORS as err:
                        holds = False
                        frame.error = GoalFailure("eval", f"guard: {err}", "", instr.at)
                    else:
                        if not holds:
                            frame.error = instr.gfail or _guard_failure(instr)
                    pc = instr.s if holds else instr.f
                    continue
                ops += 1
                try:
                    if kind == K_LET:
                        env[instr.a] = instr.b(env)
                        pc = instr.s
                    elif kind == K_UPDATE:
                        agent.update_belief(instr.a, instr.b, instr.c, env)
                        pc = instr.s
                        if watch:  # a condition may read the belief: check it first
                            if rec is not None:
                                _trace_step(rec, intention, frame, instr)
                            frame.pc = pc
                            break
                    elif kind == K_SUCCEED:
                        pc = instr.s
                    elif kind == K_ACTION:
                        frame.pc = pc
                        if self._act(intention, frame, instr, rec):
                            self._unwind(intention, rec)
                        return
                    elif kind == K_SUBGOAL:
                        args = instr.b(env)
                        frame.pc = pc
                        if rec is not None:
                            _trace_step(rec, intention, frame, instr)
                        self.adopt(intention, instr.a, args, rec)
                        break
                    else:  # K_FAIL, the one kind left: link lays out leaves and guards only
                        msg = str(instr.a(env)) if instr.a is not None else "fail"
                        frame.error = GoalFailure("fail", msg, "", instr.at)
                        pc = instr.f
                except _EVAL_ERRORS as err:
                    frame.error = GoalFailure("eval", f"{instr.text}: {err}", "", instr.at)
                    pc = instr.f
                if rec is not None:  # _trace_step, written out: a call here cost a traced
                    # run about 3.5% of its instructions (callgrind, bench/peer.plan)
                    rec.extend((STEP, intention.id, frame.sig[0], frame.args,
                                instr.text, instr.at))
                if ops >= MAX_OPS:
                    frame.pc = pc
                    break
            else:  # the plan ended
                frame.pc = pc
                if pc == DONE and not watch and frame.handles is None:
                    # the outer loop's usual case, here: no condition to check first (and
                    # ops < MAX_OPS: the loop breaks as soon as an operation reaches it)
                    ops += 1
                    frames.pop()
                    if not frames:
                        return
                    _advance(frames[-1], True)

    def _unwind(self, intention: Intention, rec) -> None:
        """After the step's action: close the frames whose plans have ended, so an
        intention ends in the cycle of its last action. Nothing else runs here."""
        frames = intention.frames
        while frames and frames[-1].pc < 0:
            frame = frames[-1]
            self._frame_done(intention, frame, rec)
            if frames and frames[-1] is frame:
                return  # an achieve goal chose its plan again

    def _achieved(self, intention: Intention) -> bool:
        """Drop frames above an achieve goal whose condition now holds."""
        for depth, frame in enumerate(intention.frames):
            info = frame.info
            if info is not None and info.achieve is not None and frame.handles is None \
                    and info.achieve(frame.args):
                for gone in intention.frames[depth:]:
                    if gone.info is not None and gone.info.achieve is not None:
                        intention.achieving -= 1
                del intention.frames[depth:]
                if intention.frames:
                    _advance(intention.frames[-1], True)
                return True
        return False

    def _frame_done(self, intention: Intention, frame: Frame, rec) -> None:
        frames = intention.frames
        info = frame.info
        ok = frame.pc == DONE
        if ok and info is not None and info.achieve is not None and frame.handles is None:
            # the plan ended; the goal holds only if its condition does
            if not info.achieve(frame.args):
                frame.attempts += 1
                if frame.attempts <= (MAX_ATTEMPTS if info.retry is None else info.retry):
                    plan, env = self.agent.select_plan(frame.sig, frame.args)
                    if plan is not None:
                        frame.restart(plan, env)
                        if plan.maintain is not None:
                            intention.checked = -1  # as adopt does: checked before it runs
                        return
                ok = False
                frame.error = GoalFailure("not_achieved", f"{frame.goal_text()} was not achieved "
                                          f"after {frame.attempts} attempt(s)", "",
                                          _where(frame.plan.pos))
        frames.pop()
        if info is not None and info.achieve is not None:
            intention.achieving -= 1
        if ok:
            if frames:
                _advance(frames[-1], True)
            return
        failure = frame.error or GoalFailure("fail", "plan failed")
        if frame.handles is not None:
            # a failing -!g handler fails the goal it handled, without handling it again
            if frames:
                frames[-1].error = failure
                _advance(frames[-1], False)
            else:
                self.agent.unhandled(intention, frame.goal_text(), failure)
            return
        self.goal_failed(intention, frame.sig, frame.args, failure, rec)

    # ---- actions
    def _act(self, intention: Intention, frame: Frame, instr, rec) -> bool:
        """Run an action; True when its outcome is already known (no waiting)."""
        agent = self.agent
        env = frame.env
        spec = instr.a
        args = instr.b(env)
        for i, pname, ptype, fast, bounds in instr.c:  # argument types: exact types first
            value = args[i]
            why = None
            # (the failure names the action: "A failed: argument ...")
            if type(value) not in fast and not conforms(value, ptype):
                why = f"argument {pname} must be {ptype}, got {show(value)}"
            elif bounds is not None and not bounds[0] <= value <= bounds[1]:
                why = (f"argument {pname} must be from {bounds[0]:g} to {bounds[1]:g}, "
                       f"got {show(value)}")
            if why is not None:
                frame.error = GoalFailure("wrong_arguments", why, spec.name, instr.at)
                frame.pc = instr.f
                if rec is not None:
                    _trace_step(rec, intention, frame, instr)
                return True
        handle = agent.dispatch(intention, spec, args, instr, rec)
        if rec is not None:
            _trace_step(rec, intention, frame, instr)
        if handle is None:
            frame.pc = instr.s
        elif handle.done:
            self.resume(intention, handle, instr, rec)
        else:
            intention.waiting = (handle, instr)
            return False
        return True

    def resume(self, intention: Intention, handle, instr, rec) -> None:
        """An action of this intention completed: feed its outcome into the plan."""
        intention.waiting = None
        frame = intention.frames[-1]
        if rec is not None:
            entry = {"intention": intention.id, "name": handle.name,
                     "args": [to_json(a) for a in handle.args], "status": handle.status,
                     "handle": handle.id}
            if handle.status == handle.FAILED:
                entry["error"] = handle.error
            elif handle.result is not None:
                entry["result"] = to_json(handle.result) if isinstance(
                    handle.result, (int, float, str, bool, Atom)) else repr(handle.result)
            rec.extend((GIVEN["actions"], entry))
        if handle.status == handle.SUCCEEDED:
            frame.pc = instr.s
        else:
            frame.error = GoalFailure("action_failed", handle.error, handle.name,
                                      instr.at)
            frame.pc = instr.f


__all__ = ["Executor", "Intention", "Frame", "GoalFailure", "MAX_OPS", "UNBOUND"]
