"""Checked AST -> executable form: whole programs.

Expressions become closures over a slot array (``env``); plan text is never turned
into Python source, and nothing here calls ``eval`` or ``exec``. The same pass does
the static analysis the checker reports: unknown beliefs, goals and actions, wrong
arity, argument types, unbound variables and belief queries used as values.

Binding is decided statically. At every point of a clause the compiler knows which
variables are bound, so a belief query compiles to a dict probe (all arguments ground),
a first-argument index lookup, or a scan of one name's beliefs, and binds only the
slots that are still free.

The compiler is one class made of three parts, each in its own module: expressions
(expressions.py), belief queries and patterns (queries.py) and plan bodies (bodies.py).
This module adds the declarations (beliefs, goals, actions) and compiles whole programs:
event-goal pairs, goals, initial beliefs, params and the ASAF declarations.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Optional

from ..lang import ast as A
from ..lang.diagnostics import Diagnostic, SourceMap
from .beliefs import CURRENT
from .bodies import (ALL, DONE, FAILED, K_ACTION, K_BLOCK, K_FAIL, K_GUARD, K_LET, K_SUBGOAL,
                     K_SUCCEED, K_UPDATE, Bodies, Block, CompiledPlan, Leaf, compile_plan,
                     distinct_vars, link)
from .expressions import (BUILTINS, MAX_STRING, RANDOM_BUILTINS, RESERVED, UNBOUND, _NOT_CONST,
                          Expressions, Scope, _constant, belief_keys, keyed_constants, reads,
                          tuple_of)
from .queries import Queries
from .values import conforms, type_name

__all__ = ["ALL", "BUILTINS", "Block", "ByArgument", "CompiledPair", "CompiledPlan", "CompiledProgram",
           "Compiler", "DONE", "FAILED", "GoalInfo", "K_ACTION", "K_BLOCK", "K_FAIL", "K_GUARD",
           "K_LET", "K_SUBGOAL", "K_SUCCEED", "K_UPDATE", "Leaf", "MAX_STRING",
           "RANDOM_BUILTINS", "RESERVED", "Scope", "UNBOUND", "by_argument", "compile_program",
           "keyed_constants", "link", "tuple_of"]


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
    # a pass-through pair (`on +b(X, Y) => g(Y)`: distinct variables, no condition): the
    # positions of the event's arguments that make the goal's, decided at compile time,
    # so that matching it needs no variables; None for any other pair
    direct: Optional[tuple] = None
    identity: bool = False  # direct, and the goal takes the event's arguments as they are
    at: str = ""  # file:line:col, formatted once
    consts: tuple = ()  # (position, value) of the trigger's constant arguments (by_argument)

    def __post_init__(self) -> None:
        self.at = str(self.pos) if self.pos is not None else ""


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
    maintain_keys: Optional[frozenset] = frozenset()  # what it reads (expressions.reads)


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
    root: str = ""  # the program's own file, as diagnostics name it (its refusals name it)


class Compiler(Expressions, Queries, Bodies):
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

    def warning(self, msg: str, pos, hint: str = "") -> None:
        self.diags.append(Diagnostic.at("warning", msg, pos, self.sources, hint))

    def _bb(self):
        return self.rt.beliefs if self.rt is not None else None

    # ---- declarations
    def check_belief(self, lit: A.Lit) -> None:
        sig = (lit.name, lit.arity)
        self.used_beliefs.add(sig)
        if sig in self.beliefs_declared:
            spec = self.registry.percepts.get(sig)
            if spec is not None and spec.values and lit.args:
                self._check_values(lit, spec)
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
            near = _near(lit.name, {n for n, a in self.beliefs_declared if a == lit.arity})
            self.error(f"unknown belief {lit.name}/{lit.arity}", lit.pos,
                       (f"did you mean {near}/{lit.arity}? Else " if near else "") +
                       f"declare it with `belief {lit.name}{_param_hint(lit.arity)};` "
                       f"or use a percept a plugin provides")

    def _check_values(self, lit: A.Lit, spec) -> None:
        """An atom where a percept's param takes a closed set must be one of it."""
        for arg, allowed, pname in zip(lit.args, spec.values, spec.params):
            if allowed is None or not isinstance(arg, A.Lit) or arg.args is not None \
                    or arg.state is not None or arg.name in allowed or arg.name == "_" \
                    or arg.name[:1].isupper():
                continue
            near = _near(arg.name, set(allowed))
            self.error(f"{lit.name}'s {pname} is one of {', '.join(allowed)}, not {arg.name}",
                       arg.pos or lit.pos, f"did you mean {near}?" if near else "")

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
            near = _near(lit.name, {n for n, a in self.goals_declared if a == lit.arity})
            self.error(f"unknown goal {lit.name}/{lit.arity}", lit.pos,
                       (f"did you mean {near}/{lit.arity}? Else " if near else "") +
                       f"declare it with `goal {lit.name}{_param_hint(lit.arity)};`")
        return False

    def check_action(self, node: A.Action):
        spec = self.registry.actions.get(node.name)
        if spec is None:
            plugin = node.name.split(".")[0]
            same = sorted(n for n in self.registry.actions if n.startswith(plugin + "."))
            hint = f"{plugin} has: {', '.join(same)}" if same else \
                "no plugin registers it; `asaf-bdi actions` lists what is registered"
            near = _near(node.name, set(self.registry.actions))
            if near:
                hint = f"did you mean {near}? ({hint})"
            self.error(f"unknown action {node.name}", node.pos, hint)
            return None
        if len(node.args) != spec.arity:
            self.error(f"{node.name} takes {spec.arity} argument(s), not {len(node.args)}",
                       node.pos, spec.signature())
            return None
        for i, ((pname, ptype), arg) in enumerate(zip(spec.params, node.args)):
            const = _constant(arg)
            if const is _NOT_CONST:
                continue
            if not conforms(const, ptype):
                self.error(f"argument {pname} of {node.name} must be {ptype}, "
                           f"not {type_name(const)}", getattr(arg, "pos", node.pos),
                           spec.signature())
                continue
            atoms = spec.values_of(i)
            if atoms is not None and const.name not in atoms[0]:
                self._check_atom(node, pname, const.name, atoms, getattr(arg, "pos", node.pos))
            bounds = spec.range_of(i)
            if bounds is not None and not bounds[0] <= const <= bounds[1]:
                self.error(f"argument {pname} of {node.name} must be from {bounds[0]:g} to "
                           f"{bounds[1]:g}, not {const:g}", getattr(arg, "pos", node.pos),
                           spec.signature())
        return spec

    def _check_atom(self, node: A.Action, pname: str, atom: str, atoms, pos) -> None:
        """An atom outside an action param's set: an error where the set is closed; a
        warning where it is open and the atom is a near miss of one with a meaning."""
        allowed, closed = atoms
        near = _near(atom, set(allowed))
        if closed:
            self.error(f"{pname} of {node.name} is one of {', '.join(allowed)}, not {atom}",
                       pos, f"did you mean {near}?" if near else "")
        elif near:
            self.warning(f"{pname} {atom} of {node.name} is none of those with a meaning "
                         f"({', '.join(allowed)})", pos,
                         f"did you mean {near}? (a {pname} of your own is fine)")

    def constant(self, e: A.Expr, what: str):
        """Evaluate an expression that must not depend on variables or beliefs."""
        value = _constant(e)
        if value is _NOT_CONST:
            self.error(f"{what} must be a constant", getattr(e, "pos", None))
            return None
        return value


def _shipped_plan(pos) -> bool:
    """Whether a position is in one of the plans the package ships (asaf:NAME)."""
    from ..resources import in_shipped_plans
    return in_shipped_plans(pos)


def _near(name: str, names) -> str:
    """The declared name closest to a misspelt one ("did you mean"), or ""."""
    import difflib
    close = difflib.get_close_matches(name, sorted(names), n=1, cutoff=0.75)
    return close[0] if close else ""


def _param_hint(arity: int) -> str:
    if arity == 0:
        return ""
    return "(" + ", ".join(f"a{i + 1}" for i in range(arity)) + ")"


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
    prog.root = sources.root()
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
            plan = compile_plan(comp, it, fmt_literal(it.goal))
            prog.plans.setdefault(plan.goal, []).append(plan)
            if it.maintain is not None:
                prog.maintained_keys |= _belief_keys(it.maintain)
        elif isinstance(it, A.PainDecl):
            prog.pains.append((it.code, it.pain_class, it.levels, it.meaning))
        elif isinstance(it, A.FaultyRegion):
            joints = registry.joints
            if joints and it.joint not in joints and not _shipped_plan(it.pos):
                # (a shipped plan declares regions for every robot's joints it serves)
                # a warning: the replay robot replays a recorded joint of any name
                near = _near(it.joint, set(joints))
                comp.warning(f"no installed robot has a joint {it.joint!r}", it.pos,
                             f"did you mean {near!r}?" if near else
                             f"their joints: {', '.join(sorted(joints))}")
            prog.faulty_regions.append((it.joint, it.side) + tuple(
                comp.constant(e, "a threshold") for e in (it.low, it.medium, it.high)))
        elif isinstance(it, A.AwarenessRegion):
            prog.awareness.append((it.number, it.name, it.cdv_from, it.cdv_to))
    prog.used_beliefs = comp.used_beliefs
    for sig, plans in prog.plans.items():
        prog.plans[sig] = by_argument(plans)
    for kind_key, pairs in prog.pairs.items():
        prog.pairs[kind_key] = by_argument(pairs)
    return prog, comp.diags


# ---- indexed matching
#
# An event is matched against the pairs of its kind and key, and a goal against the plans
# of its name and arity, in program order. Where many of them have a constant at the same
# argument position (`on +mode(arm, X)`, `on +mode(leg, X)`, ...), only those whose
# constant equals the event's argument there can match, with those that have a variable
# there: ByArgument holds, for each constant, that list, merged in program order, so the
# order pairs are adopted and plans tried in does not change. Shorter lists, and those
# where too many have a variable at the position, stay plain lists.
INDEX_MIN = 4  # items with a constant at the position, for the list to be indexed
REST_MAX = 16  # items with a variable there, which every bucket holds too


class ByArgument(list):
    """Pairs or plans in program order (the list itself), with the candidates for the
    argument at ``pos``: ``candidates(args)``."""

    __slots__ = ("pos", "buckets", "rest")

    def candidates(self, args):
        """Those of the list that can match ``args``, in program order: the bucket of
        ``args[pos]``, or those with a variable there when no constant equals it (the
        whole list for an argument that cannot be a dict key)."""
        try:
            return self.buckets.get(args[self.pos], self.rest)
        except TypeError:  # an unhashable value: compared with each, as without the index
            return self


def by_argument(items: list) -> list:
    """``items`` (each with ``consts``, keyed_constants of its pattern) as a ByArgument
    on the position most of them hold a constant at, or as they are when indexing would
    not pay (see INDEX_MIN and REST_MAX)."""
    if len(items) < INDEX_MIN:
        return items
    counts: dict = {}
    for it in items:
        for pos, _ in it.consts:
            counts[pos] = counts.get(pos, 0) + 1
    if not counts:
        return items
    pos = min(counts, key=lambda p: (-counts[p], p))
    if counts[pos] < INDEX_MIN or len(items) - counts[pos] > REST_MAX:
        return items
    at = [dict(it.consts).get(pos, _NOT_CONST) for it in items]
    buckets: dict = {v: [] for v in at if v is not _NOT_CONST}
    rest = []
    for it, v in zip(items, at):
        if v is _NOT_CONST:
            rest.append(it)
            for bucket in buckets.values():
                bucket.append(it)
        else:
            buckets[v].append(it)
    out = ByArgument(items)
    out.pos, out.buckets, out.rest = pos, buckets, rest
    return out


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
        info.maintain_keys = reads(it.maintain)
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
    return belief_keys(expr)[0]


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
    direct = _direct(t, it)
    pair = CompiledPair(t.kind, key, match, bind_extra, context, (it.goal.name, it.goal.arity),
                        goal_args, priority, len(sc.slots), it.pos, index, text, direct,
                        direct is not None and direct == tuple(range(t.literal.arity)))
    pair.consts = keyed_constants(t.literal.args)
    return pair


def _direct(t: A.Trigger, it: A.Pair) -> Optional[tuple]:
    """Where each of the goal's arguments stands among the event's, for a pair whose
    trigger's arguments are distinct named variables and whose goal's arguments are some
    of them, with no condition and no error or sender pattern; None otherwise."""
    if it.condition is not None or t.error is not None or t.sender is not None:
        return None
    names = distinct_vars(t.literal.args)
    if names is None:
        return None
    out = []
    for a in it.goal.args or ():
        if not isinstance(a, A.Var) or a.name not in names:
            return None
        out.append(names.index(a.name))
    return tuple(out)
