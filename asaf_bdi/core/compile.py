"""Checked AST -> executable form.

Expressions become closures over a slot array (``env``); plan text is never turned
into Python source, and nothing here calls ``eval`` or ``exec``. The same pass does
the static analysis the checker reports: unknown beliefs, goals and actions, wrong
arity, argument types, unbound variables and belief queries used as values.

Binding is decided statically. At every point of a clause the compiler knows which
variables are bound, so a belief query compiles to a dict probe (all arguments ground),
a first-argument index lookup, or a scan of one name's beliefs, and binds only the
slots that are still free.
"""

from __future__ import annotations

import math
import operator
from dataclasses import dataclass, field
from typing import Callable, Optional

from ..lang import ast as A
from ..lang.diagnostics import Diagnostic, SourceMap
from .beliefs import CURRENT
from .values import FAST_TYPES, Atom, conforms, type_name

UNBOUND = object()

ALL = "all"  # a Block's mode; the other is "any"
K_BLOCK, K_LET, K_UPDATE, K_ACTION, K_SUBGOAL, K_SUCCEED, K_FAIL, K_GUARD = range(8)
DONE, FAILED = -1, -2  # jump targets past the end of a plan: it succeeded, it failed

MAX_STRING = 1_000_000  # characters a string value may have (docs/plan-language.md, Limits)


def _too_long(n: int) -> ValueError:
    return ValueError(f"a string of {n} characters; strings have at most {MAX_STRING}")


def _add(a, b):
    out = a + b
    if out.__class__ is str and len(out) > MAX_STRING:
        raise _too_long(len(out))
    return out


def _mul(a, b):
    """``*``; a string repeated is refused before it is built when it would be too long."""
    if a.__class__ is str or b.__class__ is str:
        text, times = (a, b) if a.__class__ is str else (b, a)
        if isinstance(times, int) and len(text) * max(times, 0) > MAX_STRING:
            raise _too_long(len(text) * times)
    return a * b


def _mod(a, b):
    """``%`` on numbers. On a string it would be printf-style formatting, whose widths
    (``"%999999999s"``) allocate at will: it is refused."""
    if a.__class__ is str:
        raise TypeError("% takes numbers; strings have no formatting operator")
    return a % b


_ARITH = {"+": _add, "-": operator.sub, "*": _mul, "/": operator.truediv, "%": _mod}
_COMPARE = {"==": operator.eq, "!=": operator.ne, "<": operator.lt, "<=": operator.le,
            ">": operator.gt, ">=": operator.ge}


def _sign(x):
    return (x > 0) - (x < 0)


# Pure builtin functions a plan may call in an expression: name -> (arity, function).
BUILTINS: dict[str, tuple[int, Callable]] = {
    "abs": (1, abs), "min": (2, min), "max": (2, max), "round": (1, round),
    "floor": (1, math.floor), "ceil": (1, math.ceil), "sqrt": (1, math.sqrt),
    "sign": (1, _sign), "is_finite": (1, math.isfinite),
}
RANDOM_BUILTINS = {"random": 0, "random_int": 2}  # drawn from the agent's seeded generator
RESERVED = set(BUILTINS) | set(RANDOM_BUILTINS)


# ---- compiled forms -------------------------------------------------------------------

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

    __slots__ = ("kind", "guard", "pos", "a", "b", "c", "text", "gfail", "s", "f")

    def __init__(self, kind, guard, pos, a=None, b=None, c=None, text=""):
        self.kind, self.guard, self.pos = kind, guard, pos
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


@dataclass
class CompiledPair:
    kind: str
    key: tuple
    match: Callable  # (args, env) -> bool
    bind_extra: Optional[Callable]  # (event, env) -> bool, for error/sender patterns
    context: Optional[Callable]
    goal: tuple  # (name, arity)
    goal_args: Callable  # env -> the goal's arguments
    priority: float
    nslots: int
    pos: Optional[A.Pos]
    index: int
    text: str


@dataclass
class GoalInfo:
    name: str
    arity: int
    achieve: Optional[Callable] = None  # (args) -> bool
    retry: Optional[int] = None
    pos: Optional[A.Pos] = None
    maintain: Optional[Callable] = None  # `while`: (args) -> bool
    maintain_text: str = ""
    maintain_pos: Optional[A.Pos] = None


@dataclass
class CompiledProgram:
    plans: dict = field(default_factory=dict)  # (name, arity) -> [CompiledPlan]
    pairs: dict = field(default_factory=dict)  # (kind, key) -> [CompiledPair]
    goals: dict = field(default_factory=dict)  # (name, arity) -> GoalInfo
    initial: list = field(default_factory=list)  # [(key, args)]
    params: dict = field(default_factory=dict)  # name -> value
    pair_list: list = field(default_factory=list)
    # the ASAF declarations, with constant values: read by asaf.config
    pains: list = field(default_factory=list)  # (code, class, levels, meaning)
    faulty_regions: list = field(default_factory=list)  # (joint, side, low, medium, high)
    awareness: list = field(default_factory=list)  # (number, name, cdv_from, cdv_to)
    used_beliefs: set = field(default_factory=set)  # (name, arity) the program mentions
    # belief keys that maintenance conditions (`while`) read: a change to one of them
    # has the agent reassess its intentions
    maintained_keys: set = field(default_factory=set)


# ---- scopes ---------------------------------------------------------------------------

class Scope:
    """Variables of one clause: their slots, and which are bound at this point."""

    def __init__(self, slots: Optional[dict] = None, bound: Optional[set] = None):
        self.slots = slots if slots is not None else {}
        self.bound = bound if bound is not None else set()

    def slot(self, name: str) -> int:
        s = self.slots.get(name)
        if s is None:
            s = self.slots[name] = len(self.slots)
        return s

    def fork(self) -> "Scope":
        return Scope(self.slots, set(self.bound))


class Compiler:
    def __init__(self, registry, beliefs_declared: dict, goals_declared: dict,
                 sources: SourceMap, runtime=None):
        self.registry = registry
        self.beliefs_declared = beliefs_declared  # (name, arity) -> pos or spec
        self._arities: Optional[dict] = None
        self.goals_declared = goals_declared  # (name, arity) -> GoalDecl
        self.sources = sources
        self.rt = runtime  # provides .beliefs and .rng at run time; None when only checking
        self.diags: list[Diagnostic] = []
        self.used_beliefs: set = set()  # (name, arity) of every belief the program mentions

    # ---- reporting
    def error(self, msg: str, pos, hint: str = "") -> None:
        self.diags.append(Diagnostic.at("error", msg, pos, self.sources, hint))

    def _bb(self):
        return self.rt.beliefs if self.rt is not None else None

    # ---- values
    def value(self, e: A.Expr, sc: Scope) -> Callable:
        if isinstance(e, A.Num):
            v = e.value
            return lambda env: v
        if isinstance(e, A.Str):
            v = e.value
            return lambda env: v
        if isinstance(e, A.Bool):
            v = e.value
            return lambda env: v
        if isinstance(e, A.Var):
            if e.anonymous:
                self.error("'_' matches anything and has no value; it cannot be used here", e.pos)
                return lambda env: None
            if e.name not in sc.bound:
                self.error(f"variable {e.name} is not bound here", e.pos,
                           "bind it in the trigger, the context condition, a query or a let")
                return lambda env: None
            i = sc.slot(e.name)
            f = lambda env: env[i]  # noqa: E731
            f.slot = i  # lets tuple_of read the slot directly
            return f
        if isinstance(e, A.Lit):
            return self._lit_value(e, sc)
        if isinstance(e, A.Unary):
            if e.op == "-":
                f = self.value(e.operand, sc)
                if isinstance(e.operand, A.Num):
                    v = -e.operand.value
                    return lambda env: v
                return lambda env: -f(env)
            cond = self.condition(e, sc.fork())
            return cond
        if isinstance(e, A.Binary):
            if e.op in ("and", "or"):
                return self.condition(e, sc.fork())
            lf, rf = self.value(e.left, sc), self.value(e.right, sc)
            op = _ARITH.get(e.op) or _COMPARE[e.op]
            return _binary(op, lf, rf, e.left, e.right, sc)
        raise TypeError(e)

    def _lit_value(self, e: A.Lit, sc: Scope) -> Callable:
        if e.state is None and e.args is None and e.name not in RESERVED:
            atom = Atom(e.name)
            return lambda env: atom
        if e.state is None and e.name in BUILTINS:
            arity, fn = BUILTINS[e.name]
            if e.arity != arity:
                self.error(f"{e.name} takes {arity} argument(s), not {e.arity}", e.pos)
                return lambda env: None
            fs = [self.value(a, sc) for a in e.args or ()]
            if arity == 1:
                f0 = fs[0]
                return lambda env: fn(f0(env))
            return lambda env: fn(*[f(env) for f in fs])
        if e.state is None and e.name in RANDOM_BUILTINS:
            if e.arity != RANDOM_BUILTINS[e.name]:
                self.error(f"{e.name} takes {RANDOM_BUILTINS[e.name]} argument(s)", e.pos)
                return lambda env: None
            rt = self.rt
            if e.name == "random":
                return lambda env: rt.rng.random()
            lo, hi = (self.value(a, sc) for a in e.args)
            return lambda env: rt.rng.randint(lo(env), hi(env))
        self.error(f"the belief query {e.name}/{e.arity} cannot be used as a value", e.pos,
                   "test beliefs in a condition: after if, in a [guard], or with and/or/not")
        return lambda env: None

    # ---- conditions
    def condition(self, e: A.Expr, sc: Scope) -> Callable:
        """Compile a condition; returns env -> bool that leaves the first solution bound."""
        gen, pure = self._cond(e, sc)
        if pure is not None:
            return pure
        if isinstance(gen, _Query):
            return gen.first
        def first(env, gen=gen):
            for _ in gen(env):
                return True
            return False
        return first

    def _cond(self, e: A.Expr, sc: Scope):
        """-> (generator function or None, pure test or None). Exactly one is set when the
        condition binds nothing (pure); a binding condition gives a generator, and a
        single binding query also gives a direct first-solution test."""
        if isinstance(e, A.Lit) and not (e.state is None and e.name in RESERVED):
            return self._query(e, sc)
        if isinstance(e, A.Unary) and e.op == "not":
            inner = self.condition(e.operand, sc.fork())
            return None, (lambda env: not inner(env))
        if isinstance(e, A.Binary) and e.op == "and":
            lg, lp = self._cond(e.left, sc)
            rg, rp = self._cond(e.right, sc)
            if lg is None and rg is None:
                return None, (lambda env: lp(env) and rp(env))
            lgen = lg if lg is not None else _pure_gen(lp)
            rgen = rg if rg is not None else _pure_gen(rp)
            def conj(env):
                for _ in lgen(env):
                    yield from rgen(env)
            return conj, None
        if isinstance(e, A.Binary) and e.op == "or":
            left, right = sc.fork(), sc.fork()
            lg, lp = self._cond(e.left, left)
            rg, rp = self._cond(e.right, right)
            sc.bound |= left.bound & right.bound  # bound after only if both sides bind it
            if lg is None and rg is None:
                return None, (lambda env: lp(env) or rp(env))
            lgen = lg if lg is not None else _pure_gen(lp)
            rgen = rg if rg is not None else _pure_gen(rp)
            def disj(env):
                yield from lgen(env)
                yield from rgen(env)
            return disj, None
        f = self.value(e, sc)
        if isinstance(e, A.Binary) and e.op in _COMPARE or isinstance(e, A.Bool):
            return None, f  # already a bool
        return None, (lambda env: bool(f(env)))

    def _query(self, e: A.Lit, sc: Scope):
        """A belief query: probe, first-argument lookup or scan, binding free slots."""
        state = e.state or CURRENT
        self.check_belief(e)
        key = (state, e.name, e.arity)
        ground: list[tuple[int, Callable]] = []  # (position, value fn)
        binds: list[tuple[int, int]] = []  # (position, slot)
        same: list[tuple[int, int]] = []  # (position, earlier position) for repeats
        first_pos: dict[str, int] = {}
        for i, a in enumerate(e.args or ()):
            if isinstance(a, A.Var):
                if a.anonymous:
                    continue
                if a.name in sc.bound:
                    ground.append((i, self.value(a, sc)))
                elif a.name in first_pos:
                    same.append((i, first_pos[a.name]))
                else:
                    first_pos[a.name] = i
                    binds.append((i, sc.slot(a.name)))
            else:
                ground.append((i, self.value(a, sc)))
        for name in first_pos:
            sc.bound.add(name)
        bb = self._bb()
        arity = e.arity
        if bb is None:  # checking only
            return None, (lambda env: False)
        if len(ground) == arity:
            fns = [f for _, f in sorted(ground)]
            if arity == 0:
                return None, (lambda env: bb.holds(key, ()))
            if arity == 1:
                f0 = fns[0]
                return None, (lambda env: bb.holds(key, (f0(env),)))
            return None, (lambda env: bb.holds(key, tuple(f(env) for f in fns)))
        has_first = bool(ground) and ground[0][0] == 0
        first_fn = ground[0][1] if has_first else None
        if has_first:
            bb.index(key)
        checks = [(i, f) for i, f in ground if not (has_first and i == 0)]

        def matches(args, env):
            for i, f in checks:
                if args[i] != f(env):
                    return False
            for i, j in same:
                if args[i] != args[j]:
                    return False
            return True

        def candidates(env):
            if has_first:
                return bb.with_first(key, first_fn(env))
            return bb.group(key)

        if len(binds) == 1 and not checks and not same:
            (bpos, bslot), = binds
            if has_first:
                def first1(env):
                    for args in bb.with_first(key, first_fn(env)):
                        env[bslot] = args[bpos]
                        return True
                    return False
            else:
                groups = bb._groups
                def first1(env):
                    group = groups.get(key)
                    if group:
                        for args in group:
                            env[bslot] = args[bpos]
                            return True
                    return False
            def gen1(env):
                for args in list(candidates(env)):
                    env[bslot] = args[bpos]
                    yield True
                env[bslot] = UNBOUND
            return _Query(gen1, first1), None

        def gen(env):
            for args in list(candidates(env)):
                if matches(args, env):
                    for i, s in binds:
                        env[s] = args[i]
                    yield True
            for _, s in binds:
                env[s] = UNBOUND
        return gen, None

    # ---- patterns (triggers, plan heads)
    def pattern(self, args, sc: Scope) -> Callable:
        """Matcher of a trigger or plan head: (values, env) -> bool, binding variables."""
        steps = []
        for i, a in enumerate(args or ()):
            if isinstance(a, A.Var):
                if a.anonymous:
                    continue
                if a.name in sc.bound:
                    steps.append(("eq", i, sc.slot(a.name)))
                else:
                    sc.bound.add(a.name)
                    steps.append(("bind", i, sc.slot(a.name)))
            else:
                f = self.value(a, sc)
                steps.append(("const", i, f))
        if all(s[0] == "bind" for s in steps):
            pairs = [(i, s) for _, i, s in steps]
            if len(pairs) == 1:
                (i0, s0), = pairs
                def match1(vals, env):
                    env[s0] = vals[i0]
                    return True
                return match1
            def match_binds(vals, env):
                for i, s in pairs:
                    env[s] = vals[i]
                return True
            return match_binds

        def match(vals, env):
            for kind, i, x in steps:
                if kind == "bind":
                    env[x] = vals[i]
                elif kind == "eq":
                    if env[x] != vals[i]:
                        return False
                elif vals[i] != x(env):
                    return False
            return True
        return match

    # ---- declarations
    def check_belief(self, lit: A.Lit) -> None:
        sig = (lit.name, lit.arity)
        self.used_beliefs.add(sig)
        if sig in self.beliefs_declared:
            return
        if self._arities is None:  # name -> its declared arities, built at the first miss
            self._arities = {}
            for n, a in self.beliefs_declared:
                self._arities.setdefault(n, []).append(a)
        arities = sorted(self._arities.get(lit.name, ()))
        if arities:
            self.error(f"belief {lit.name} takes {' or '.join(map(str, arities))} argument(s), "
                       f"not {lit.arity}", lit.pos)
        else:
            self.error(f"unknown belief {lit.name}/{lit.arity}", lit.pos,
                       f"declare it with `belief {lit.name}{_param_hint(lit.arity)};` "
                       f"or use a percept a plugin provides")

    def check_goal(self, lit: A.Lit) -> bool:
        if lit.state is not None:
            self.error(f"a goal has no belief state; remove '{lit.state}'", lit.pos)
        sig = (lit.name, lit.arity)
        if sig in self.goals_declared:
            return True
        arities = sorted(a for (n, a) in self.goals_declared if n == lit.name)
        if arities:
            self.error(f"goal {lit.name} takes {' or '.join(map(str, arities))} argument(s), "
                       f"not {lit.arity}", lit.pos)
        else:
            self.error(f"unknown goal {lit.name}/{lit.arity}", lit.pos,
                       f"declare it with `goal {lit.name}{_param_hint(lit.arity)};`")
        return False

    def check_action(self, node: A.Action):
        spec = self.registry.actions.get(node.name)
        if spec is None:
            plugin = node.name.split(".")[0]
            same = sorted(n for n in self.registry.actions if n.startswith(plugin + "."))
            hint = f"{plugin} has: {', '.join(same)}" if same else \
                "no plugin registers it; `asaf-bdi actions` lists what is registered"
            self.error(f"unknown action {node.name}", node.pos, hint)
            return None
        if len(node.args) != spec.arity:
            self.error(f"{node.name} takes {spec.arity} argument(s), not {len(node.args)}",
                       node.pos, spec.signature())
            return None
        for (pname, ptype), arg in zip(spec.params, node.args):
            const = _constant(arg)
            if const is not _NOT_CONST and not conforms(const, ptype):
                self.error(f"argument {pname} of {node.name} must be {ptype}, "
                           f"not {type_name(const)}", getattr(arg, "pos", node.pos),
                           spec.signature())
        return spec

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
                (i, pname, ptype, FAST_TYPES[ptype])
                for i, (pname, ptype) in enumerate(spec.params) if ptype != "any")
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

    def constant(self, e: A.Expr, what: str):
        """Evaluate an expression that must not depend on variables or beliefs."""
        value = _constant(e)
        if value is _NOT_CONST:
            self.error(f"{what} must be a constant", getattr(e, "pos", None))
            return None
        return value


class _Query:
    """A single-binding query: a generator for backtracking plus a direct first test."""

    __slots__ = ("gen", "first")

    def __init__(self, gen, first):
        self.gen, self.first = gen, first

    def __call__(self, env):
        return self.gen(env)


def tuple_of(fns) -> Callable:
    """env -> tuple of the values of ``fns``, without a generator on the hot path."""
    fns = tuple(fns)
    n = len(fns)
    if n == 0:
        return lambda env: ()
    slots = [getattr(f, "slot", None) for f in fns]
    if None not in slots:  # only variables: read the slots directly
        if n == 1:
            i, = slots
            return lambda env: (env[i],)
        return operator.itemgetter(*slots)
    if n == 1:
        f0, = fns
        return lambda env: (f0(env),)
    if n == 2:
        f0, f1 = fns
        return lambda env: (f0(env), f1(env))
    if n == 3:
        f0, f1, f2 = fns
        return lambda env: (f0(env), f1(env), f2(env))
    return lambda env: tuple([f(env) for f in fns])


def _pure_gen(test):
    def gen(env):
        if test(env):
            yield True
    return gen


def _removal(key, lit, sc: Scope, comp: Compiler):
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


_NOT_CONST = object()


def _constant(e):
    if isinstance(e, (A.Num, A.Str, A.Bool)):
        return e.value
    if isinstance(e, A.Unary) and e.op == "-":
        v = _constant(e.operand)
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            return -v
        return _NOT_CONST
    if isinstance(e, A.Lit) and e.args is None and e.state is None and e.name not in RESERVED:
        return Atom(e.name)
    if isinstance(e, A.Binary) and e.op in _ARITH:
        lv, rv = _constant(e.left), _constant(e.right)
        if _NOT_CONST in (lv, rv):
            return _NOT_CONST
        try:
            return _ARITH[e.op](lv, rv)
        except (ArithmeticError, TypeError, ValueError):
            return _NOT_CONST
    return _NOT_CONST


# A comparison of a variable with a constant, written out per operator: guards such as
# [P > 1.5621] are the hottest expressions of a pain response.
_VAR_CONST = {
    operator.gt: lambda i, c: lambda env: env[i] > c,
    operator.ge: lambda i, c: lambda env: env[i] >= c,
    operator.lt: lambda i, c: lambda env: env[i] < c,
    operator.le: lambda i, c: lambda env: env[i] <= c,
    operator.eq: lambda i, c: lambda env: env[i] == c,
    operator.ne: lambda i, c: lambda env: env[i] != c,
}


def _binary(op, lf, rf, le, re_, sc):
    """A binary operation, specialised for variable and constant operands (the hot case)."""
    lc, rc = _constant(le), _constant(re_)
    if isinstance(le, A.Var) and rc is not _NOT_CONST:
        i = sc.slots[le.name] if le.name in sc.slots else None
        if i is not None:
            if op in _VAR_CONST:
                return _VAR_CONST[op](i, rc)
            return lambda env: op(env[i], rc)
    if isinstance(le, A.Var) and isinstance(re_, A.Var) and le.name in sc.slots \
            and re_.name in sc.slots:
        i, j = sc.slots[le.name], sc.slots[re_.name]
        return lambda env: op(env[i], env[j])
    if lc is not _NOT_CONST and rc is not _NOT_CONST:
        return lambda env: op(lc, rc)
    if isinstance(le, A.Var) and le.name in sc.slots:
        i = sc.slots[le.name]
        return lambda env: op(env[i], rf(env))
    if isinstance(re_, A.Var) and re_.name in sc.slots:
        j = sc.slots[re_.name]
        return lambda env: op(lf(env), env[j])
    return lambda env: op(lf(env), rf(env))


def _param_hint(arity: int) -> str:
    if arity == 0:
        return ""
    return "(" + ", ".join(f"a{i + 1}" for i in range(arity)) + ")"


# ---- whole programs -------------------------------------------------------------------

def declared_beliefs(items, registry) -> dict:
    out: dict = {sig: spec for sig, spec in registry.percepts.items()}
    for it in items:
        if isinstance(it, A.BeliefDecl):
            out.setdefault((it.name, len(it.params)), it)
    return out


def declared_goals(items) -> dict:
    out: dict = {}
    for it in items:
        if isinstance(it, A.GoalDecl):
            out.setdefault((it.name, len(it.params)), it)
    return out


def compile_program(items, registry, sources: SourceMap, runtime=None):
    """Compile every item. With ``runtime`` None this only checks (closures are built
    but bound to no belief base). Returns (CompiledProgram, diagnostics)."""
    from ..lang.formatter import fmt_literal, fmt_trigger

    comp = Compiler(registry, declared_beliefs(items, registry), declared_goals(items),
                    sources, runtime)
    prog = CompiledProgram()
    for it in items:
        if isinstance(it, A.GoalDecl):
            prog.goals[(it.name, len(it.params))] = _goal_info(comp, it)
            if it.maintain is not None:
                prog.maintained_keys |= _belief_keys(it.maintain)
        elif isinstance(it, A.Initial):
            comp.check_belief(it.belief)
            vals = tuple(comp.constant(a, "an initial belief's argument")
                         for a in it.belief.args or ())
            prog.initial.append(((it.belief.state or CURRENT, it.belief.name, it.belief.arity),
                                 vals))
        elif isinstance(it, A.Param):
            prog.params[it.name] = comp.constant(it.value, f"param {it.name}")
        elif isinstance(it, A.Pair):
            pair = _pair(comp, it, len(prog.pair_list), fmt_trigger(it.trigger) + " => " +
                         fmt_literal(it.goal))
            if pair is not None:
                prog.pair_list.append(pair)
                prog.pairs.setdefault((pair.kind, pair.key), []).append(pair)
        elif isinstance(it, A.Plan):
            plan = _plan(comp, it, fmt_literal(it.goal))
            prog.plans.setdefault(plan.goal, []).append(plan)
            if it.maintain is not None:
                prog.maintained_keys |= _belief_keys(it.maintain)
        elif isinstance(it, A.PainDecl):
            prog.pains.append((it.code, it.pain_class, it.levels, it.meaning))
        elif isinstance(it, A.FaultyRegion):
            prog.faulty_regions.append((it.joint, it.side) + tuple(
                comp.constant(e, "a threshold") for e in (it.low, it.medium, it.high)))
        elif isinstance(it, A.AwarenessRegion):
            prog.awareness.append((it.number, it.name, it.cdv_from, it.cdv_to))
    prog.used_beliefs = comp.used_beliefs
    return prog, comp.diags


def _goal_info(comp: Compiler, it: A.GoalDecl) -> GoalInfo:
    from ..lang.formatter import fmt_expr

    info = GoalInfo(it.name, len(it.params), None, it.retry, it.pos)
    if it.achieve is not None:
        info.achieve = _args_condition(comp, it.params, it.achieve)
        if it.retry is not None and it.retry < 0:
            comp.error("retry must be 0 or more", it.pos)
    if it.maintain is not None:
        info.maintain = _args_condition(comp, it.params, it.maintain)
        info.maintain_text, info.maintain_pos = fmt_expr(it.maintain), it.maintain.pos
    return info


def _args_condition(comp: Compiler, params, expr) -> Callable:
    """A condition over a goal's declared parameters: (args) -> bool. One that cannot be
    evaluated does not hold."""
    sc = Scope()
    for p in params:
        if p[0].isupper():
            sc.slot(p)
            sc.bound.add(p)
    slots = [sc.slots.get(p) for p in params]
    cond = comp.condition(expr, sc)

    def holds(args, cond=cond, slots=slots):
        env = [UNBOUND] * len(sc.slots)
        for s, v in zip(slots, args):
            if s is not None:
                env[s] = v
        try:
            return cond(env)
        except (ArithmeticError, TypeError, ValueError):
            return False
    return holds


def _belief_keys(expr) -> set:
    """The belief keys (state, name, arity) of every literal in an expression."""
    keys, todo = set(), [expr]
    while todo:
        e = todo.pop()
        if isinstance(e, A.Lit):
            keys.add((e.state or CURRENT, e.name, e.arity))
            todo.extend(e.args or ())
        elif isinstance(e, A.Unary):
            todo.append(e.operand)
        elif isinstance(e, A.Binary):
            todo += (e.left, e.right)
    return keys


def _trigger_key(comp: Compiler, t: A.Trigger):
    lit = t.literal
    if t.kind in ("+", "-", "~"):
        comp.check_belief(lit)
        return (lit.state or CURRENT, lit.name, lit.arity)
    if t.kind in ("+!", "-!"):
        comp.check_goal(lit)
        return (lit.name, lit.arity)
    if t.kind == "pain":
        if (lit.name, lit.arity) not in comp.registry.pains:
            known = ", ".join(f"{n}/{a}" for n, a in sorted(comp.registry.pains)) or "none"
            comp.error(f"unknown pain event {lit.name}/{lit.arity}", lit.pos,
                       f"pain events registered: {known}")
        return (lit.name, lit.arity)
    return (lit.name, lit.arity)  # message


def _pair(comp: Compiler, it: A.Pair, index: int, text: str) -> Optional[CompiledPair]:
    sc = Scope()
    t = it.trigger
    key = _trigger_key(comp, t)
    match = comp.pattern(t.literal.args, sc)
    bind_extra = None
    if t.error is not None:
        if len(t.error) > 4:
            comp.error("error(...) has at most 4 parts: Kind, Message, Action, Where", t.pos)
        err_match = comp.pattern(t.error, sc)
        bind_extra = lambda event, env: err_match(event[3].values(), env)
    if t.sender is not None:
        smatch = comp.pattern((A.Var(t.sender),), sc)
        bind_extra = lambda event, env: smatch((event[3],), env)
    context = comp.condition(it.condition, sc) if it.condition is not None else None
    comp.check_goal(it.goal)
    goal_args = tuple_of(comp.value(a, sc) for a in it.goal.args or ())
    priority = 0
    if it.priority is not None:
        priority = comp.constant(it.priority, "a priority")
        if priority is not None and not isinstance(priority, (int, float)):
            comp.error("a priority must be a number", it.priority.pos)
            priority = 0
        priority = priority or 0
    return CompiledPair(t.kind, key, match, bind_extra, context, (it.goal.name, it.goal.arity),
                        goal_args, priority, len(sc.slots), it.pos, index, text)


def _plan(comp: Compiler, it: A.Plan, text: str) -> CompiledPlan:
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
    if maintain is not None:
        plan.maintain = maintain
        plan.maintain_text, plan.maintain_pos = fmt_expr(it.maintain), it.maintain.pos
    return plan
