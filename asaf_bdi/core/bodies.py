"""Plan bodies: AND/OR intention nodes compiled to linked instructions.

Each node (a sub-goal, an update, an action, a ``let``, ``succeed``, ``fail``, a guard)
becomes a :class:`Leaf` whose success and failure jump to the next instruction; ``all``
and ``any`` blocks are laid out by :func:`link` so that the jumps carry their logic.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Optional

from ..lang import ast as A
from .beliefs import CURRENT
from .expressions import UNBOUND, Scope, keyed_constants, reads, tuple_of
from .values import FAST_TYPES

ALL = "all"  # a Block's mode; the other is "any"


K_BLOCK, K_LET, K_UPDATE, K_ACTION, K_SUBGOAL, K_SUCCEED, K_FAIL, K_GUARD = range(8)


DONE, FAILED = -1, -2  # jump targets past the end of a plan: it succeeded, it failed


class Block:
    """An ``all`` or ``any`` node: ``mode`` says which."""

    __slots__ = ("kind", "mode", "children", "n", "guard", "pos", "gfail")

    def __init__(self, mode, children, pos):
        self.kind, self.mode, self.children, self.guard, self.pos = K_BLOCK, mode, children, None, pos
        self.n = len(children)
        self.gfail = None  # the failure its guard gives, made when first needed


class Leaf:
    """One instruction of a plan. ``a``, ``b``, ``c`` hold what the kind needs; ``s`` and
    ``f`` are where the plan goes on when it succeeds or fails (an index, DONE, FAILED)."""

    __slots__ = ("kind", "guard", "pos", "a", "b", "c", "text", "gfail", "s", "f", "at")

    def __init__(self, kind, guard, pos, a=None, b=None, c=None, text=""):
        self.kind, self.guard, self.pos = kind, guard, pos
        self.at = str(pos) if pos is not None else ""  # file:line:col, formatted once
        self.a, self.b, self.c, self.text = a, b, c, text
        self.gfail = None  # a guard's failure, made when first needed
        self.s = self.f = FAILED


def link(body: Block) -> tuple[list, int]:
    """Lay a plan body out as instructions whose jumps carry the AND/OR logic:

    - in ``all``, a child's success goes to the next child, its failure fails the block;
    - in ``any``, a child's failure goes to the next child, its success ends the block;
    - a guard is an instruction of its own: true enters its node, false fails the node.

    Returns (instructions, entry index)."""
    code: list = []

    def place(node, s: int, f: int) -> int:
        if node.kind == K_BLOCK:
            target = s if node.mode == ALL else f
            for child in reversed(node.children):
                target = place(child, target, f) if node.mode == ALL else place(child, s, target)
            entry = target
        else:
            node.s, node.f = s, f
            code.append(node)
            entry = len(code) - 1
        if node.guard is not None:
            test = Leaf(K_GUARD, None, node.pos, node.guard, text="guard")
            test.s, test.f = entry, f
            code.append(test)
            entry = len(code) - 1
        return entry

    entry = place(body, DONE, FAILED)
    return code, entry


@dataclass
class CompiledPlan:
    goal: tuple  # (name, arity)
    match: Callable  # (args, env) -> bool
    context: Optional[Callable]  # env -> bool
    body: Block
    nslots: int
    pos: Optional[A.Pos]
    text: str
    code: list = field(default_factory=list)  # the body as linked instructions
    entry: int = DONE
    # `while`: env -> bool, on a copy of the frame's variables; None without one
    maintain: Optional[Callable] = None
    maintain_text: str = ""
    maintain_pos: Optional[A.Pos] = None
    maintain_keys: Optional[frozenset] = frozenset()  # what it reads (expressions.reads)
    # a head of distinct named variables (`plan g(X, Y)`) binds slots 0..arity-1 to the
    # goal's arguments as they are: then the variables' start is ``[*args, *pad]``, with no
    # matching; None for any other head
    pad: Optional[tuple] = None
    # (position, value) of the head's constant arguments (compile.by_argument)
    consts: tuple = ()


def distinct_vars(args) -> Optional[list]:
    """The names of a literal's arguments when they are distinct named variables, else None."""
    names = []
    for a in args or ():
        if not isinstance(a, A.Var) or a.anonymous or a.name in names:
            return None
        names.append(a.name)
    return names


class Bodies:
    """The part of the compiler that compiles plan bodies (a mixin of ``Compiler``)."""

    # ---- plan bodies
    def node(self, n: A.Node, sc: Scope):
        guard = None
        own = sc
        if n.guard is not None:
            own = sc.fork()  # what a guard binds is visible to its node only
            guard = self.condition(n.guard, own)
        out = self._node(n, own)
        out.guard = guard
        return out

    def _node(self, n: A.Node, sc: Scope):
        pos = n.pos
        if isinstance(n, A.Block):
            children = []
            for stmt in n.body:
                children.append(self.node(stmt, sc if n.kind == ALL else sc.fork()))
            return Block(n.kind, tuple(children), pos)
        if isinstance(n, A.Let):
            f = self.value(n.value, sc)
            if n.var in sc.bound:
                self.error(f"variable {n.var} is already bound; a let binds a new variable",
                           pos)
            sc.bound.add(n.var)
            return Leaf(K_LET, None, pos, sc.slot(n.var), f, text=f"let {n.var}")
        if isinstance(n, A.Update):
            lit = n.belief
            self.check_belief(lit)
            key = (lit.state or CURRENT, lit.name, lit.arity)
            if n.op == "-":
                removal = _removal(key, lit, sc, self)
                return Leaf(K_UPDATE, None, pos, "-", key, removal, text=f"-{lit.name}")
            fs = tuple_of(self.value(a, sc) for a in lit.args or ())
            return Leaf(K_UPDATE, None, pos, n.op, key, fs, text=f"{n.op}{lit.name}")
        if isinstance(n, A.Action):
            spec = self.check_action(n)
            fs = tuple_of(self.value(a, sc) for a in n.args)
            checks = () if spec is None else tuple(
                (i, pname, ptype, FAST_TYPES[ptype], spec.range_of(i))
                for i, (pname, ptype) in enumerate(spec.params)
                if ptype != "any" or spec.range_of(i) is not None)
            return Leaf(K_ACTION, None, pos, spec, fs, checks, text=n.name)
        if isinstance(n, A.SubGoal):
            self.check_goal(n.goal)
            fs = tuple_of(self.value(a, sc) for a in n.goal.args or ())
            return Leaf(K_SUBGOAL, None, pos, (n.goal.name, n.goal.arity), fs,
                        text=f"!{n.goal.name}")
        if isinstance(n, A.Succeed):
            return Leaf(K_SUCCEED, None, pos, text="succeed")
        if isinstance(n, A.Fail):
            f = self.value(n.message, sc) if n.message is not None else None
            return Leaf(K_FAIL, None, pos, f, text="fail")
        raise TypeError(n)


def _removal(key, lit, sc: Scope, comp):
    """`-b(args)`: remove every belief matching the pattern (free variables and _ match all)."""
    fixed = []
    for i, a in enumerate(lit.args or ()):
        if isinstance(a, A.Var) and (a.anonymous or a.name not in sc.bound):
            continue
        fixed.append((i, comp.value(a, sc)))
    arity = lit.arity
    if len(fixed) == arity:
        fns = [f for _, f in fixed]
        return lambda bb, env: [tuple(f(env) for f in fns)]
    def matching(bb, env):
        vals = [(i, f(env)) for i, f in fixed]
        return [args for args in bb.group(key) if all(args[i] == v for i, v in vals)]
    return matching


def compile_plan(comp, it: A.Plan, text: str) -> CompiledPlan:
    from ..lang.formatter import fmt_expr

    sc = Scope()
    comp.check_goal(it.goal)
    match = comp.pattern(it.goal.args, sc)
    context = comp.condition(it.condition, sc) if it.condition is not None else None
    maintain = None
    if it.maintain is not None:
        cond = comp.condition(it.maintain, sc.fork())

        def maintain(env, cond=cond):
            # on a copy: variables the condition binds stay its own, not the body's
            try:
                return cond(list(env))
            except (ArithmeticError, TypeError, ValueError):
                return False  # a condition that cannot be evaluated does not hold
    children = tuple(comp.node(n, sc) for n in it.body)
    body = Block(ALL, children, it.pos)
    code, entry = link(body)
    plan = CompiledPlan((it.goal.name, it.goal.arity), match, context, body, len(sc.slots),
                        it.pos, text, code, entry)
    if distinct_vars(it.goal.args) is not None:
        plan.pad = (UNBOUND,) * (len(sc.slots) - it.goal.arity)
    plan.consts = keyed_constants(it.goal.args)
    if maintain is not None:
        plan.maintain = maintain
        plan.maintain_text, plan.maintain_pos = fmt_expr(it.maintain), it.maintain.pos
        plan.maintain_keys = reads(it.maintain)
    return plan
