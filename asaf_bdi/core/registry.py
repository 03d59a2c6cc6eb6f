"""The plugin registry: what plans may perceive and do.

Robot plugins fill it with percept declarations (the beliefs their sensors push),
sensors and actions. An action has a qualified name (``mind.alert``), typed arguments
and a one-line doc. Its implementation is called with an :class:`ActionContext` and the
argument values and returns at once: either a plain result (done) or an
:class:`ActionHandle` that reports success or failure later. Plans can reach nothing else.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
from typing import Any, Callable, Optional

ARG_TYPES = ("number", "string", "atom", "bool", "text", "any")


class ActionError(Exception):
    """Raised by an action implementation to make the action fail with a message."""


@dataclass(frozen=True)
class ActionSpec:
    name: str  # qualified: plugin.action
    params: tuple[tuple[str, str], ...]  # (name, type)
    doc: str
    plugin: str
    # one per param: the (least, greatest) a number argument may be, or None; () for none
    ranges: tuple = ()
    # one per param: None, or (atoms, closed) for an atom argument: closed, the only atoms
    # it takes (any other is an error); open, the atoms with a meaning (another is allowed,
    # but one a slip of the keyboard away from them is warned about); () for none
    values: tuple = ()

    @property
    def arity(self) -> int:
        return len(self.params)

    def range_of(self, i: int):
        """The (least, greatest) of argument ``i``, or None."""
        return self.ranges[i] if self.ranges else None

    def values_of(self, i: int):
        """(atoms, closed) of argument ``i``, or None."""
        return self.values[i] if self.values else None

    def known(self) -> str:
        """The atoms with a meaning of the open atom params, in words, or ""."""
        return "; ".join(f"{n}: {', '.join(v[0])} (or one of your own)"
                         for (n, _), v in zip(self.params, self.values or [None] * self.arity)
                         if v is not None and not v[1])

    def signature(self) -> str:
        def one(i: int, n: str, t: str) -> str:
            r, v = self.range_of(i), self.values_of(i)
            if v is not None and v[1]:  # a closed set; an open one is in known()
                return f"{n}: {t} " + "|".join(v[0])
            return f"{n}: {t}" if r is None else f"{n}: {t} {r[0]:g}..{r[1]:g}"
        return f"{self.name}({', '.join(one(i, n, t) for i, (n, t) in enumerate(self.params))})"


@dataclass(frozen=True)
class PerceptSpec:
    """A belief a plugin provides. ``key`` arguments identify it: a new percept replaces
    the belief of the same name whose first ``key`` arguments are equal (0: any)."""

    name: str
    params: tuple[str, ...]
    doc: str
    plugin: str
    key: int = 0
    # per param, the atoms it can be (a closed set the checker holds a plan's atoms to),
    # or None: any value
    values: tuple = ()

    @property
    def arity(self) -> int:
        return len(self.params)


@dataclass(frozen=True)
class PainSpec:
    """A pain event a plugin can evoke (``on pain name(args)``)."""

    name: str
    params: tuple[str, ...]
    doc: str
    plugin: str

    @property
    def arity(self) -> int:
        return len(self.params)


class ActionHandle:
    """The promise an asynchronous action returns. Call :meth:`succeed` or :meth:`fail`
    once, from any thread; the interpreter picks the result up in its next cycle."""

    __slots__ = ("name", "args", "status", "result", "error", "_feedback", "id")

    PENDING, SUCCEEDED, FAILED = "pending", "succeeded", "failed"

    def __init__(self, name: str = "", args: tuple = ()):
        self.name, self.args = name, args
        self.status = self.PENDING
        self.result: Any = None
        self.error: str = ""
        self._feedback: Optional[deque] = None
        self.id = 0

    @property
    def done(self) -> bool:
        return self.status != self.PENDING

    def succeed(self, result: Any = None) -> None:
        self._finish(self.SUCCEEDED, result, "")

    def fail(self, message: str) -> None:
        self._finish(self.FAILED, None, str(message))

    def _finish(self, status: str, result: Any, error: str) -> None:
        if self.status != self.PENDING:
            return
        self.result, self.error = result, error
        self.status = status
        if self._feedback is not None:
            self._feedback.append(self)


class ActionContext:
    """What an action implementation may touch: the agent's public interface, the id of
    the intention that runs the action, and the action's spec."""

    __slots__ = ("agent", "intention", "spec")

    def __init__(self, agent: Any, intention: int, spec: ActionSpec):
        self.agent, self.intention, self.spec = agent, intention, spec


@dataclass
class SensorSpec:
    name: str
    plugin: str
    doc: str
    percepts: tuple[str, ...]


@dataclass
class Registry:
    actions: dict[str, ActionSpec] = field(default_factory=dict)
    impls: dict[str, Callable] = field(default_factory=dict)
    percepts: dict[tuple[str, int], PerceptSpec] = field(default_factory=dict)
    pains: dict[tuple[str, int], PainSpec] = field(default_factory=dict)
    sensors: dict[str, SensorSpec] = field(default_factory=dict)
    # joint name -> the plugin whose robot has it (the checker holds faulty_region to them)
    joints: dict[str, str] = field(default_factory=dict)
    # called with each new agent, e.g. to set a plugin's initial beliefs
    starters: list[Callable] = field(default_factory=list)

    # ---- declaring
    def declare_action(self, name: str, params, doc: str, plugin: str,
                       ranges=None, values=None, known=None) -> ActionSpec:
        """``ranges``: one per param, the (least, greatest) a number argument may be, or
        None: an argument outside it is refused, by the checker when it is a constant and
        when the action is called otherwise. ``values``: param name -> the only atoms an
        atom param takes (the checker refuses another); ``known``: param name -> the atoms
        with a meaning for an open atom param (the checker warns of a near miss)."""
        if "." not in name:
            raise ValueError(f"action name {name!r} must be qualified as plugin.action")
        params = tuple((str(n), str(t)) for n, t in params)
        for n, t in params:
            if t not in ARG_TYPES:
                raise ValueError(f"action {name}: argument {n} has unknown type {t!r}; "
                                 f"use one of {', '.join(ARG_TYPES)}")
        ranges = tuple(ranges or ())
        if ranges:
            if len(ranges) != len(params):
                raise ValueError(f"action {name}: one range (or None) for each argument")
            checked = []
            for (n, t), r in zip(params, ranges):
                if r is not None:
                    lo, hi = float(r[0]), float(r[1])
                    if t != "number" or not lo <= hi:
                        raise ValueError(f"action {name}: argument {n}: a range is "
                                         f"(least, greatest) of a number argument")
                    r = (lo, hi)
                checked.append(r)
            ranges = tuple(checked) if any(r is not None for r in checked) else ()
        sets = {}
        for closed, given in ((True, values or {}), (False, known or {})):
            for n, atoms in given.items():
                if dict(params).get(n) != "atom" or n in sets:
                    raise ValueError(f"action {name}: {n} is not an atom param, or has two "
                                     f"sets of atoms")
                sets[n] = (tuple(str(a) for a in atoms), closed)
        spec = ActionSpec(name, params, doc, plugin, ranges,
                          tuple(sets.get(n) for n, _ in params) if sets else ())
        old = self.actions.get(name)
        if old is not None and (old.params, old.ranges, old.values) != \
                (spec.params, spec.ranges, spec.values):
            raise ValueError(f"action {name} is declared twice, differently, by {old.plugin} "
                             f"and {plugin}")
        if old is not None and old.plugin != plugin and not name.startswith("body."):
            raise ValueError(f"action {name} is declared by both {old.plugin} and {plugin}")
        self.actions.setdefault(name, spec)
        return self.actions[name]

    def declare_percept(self, name: str, params, doc: str, plugin: str, key: int = 0,
                        values=None) -> PerceptSpec:
        """``values``: param name -> the atoms it can be, for the params that take a closed
        set (a warning's kind, a mind state): the checker refuses any other atom there."""
        params = tuple(params)
        values = values or {}
        unknown = set(values) - set(params)
        if unknown:
            raise ValueError(f"percept {name}: no param {sorted(unknown)[0]!r} to give values")
        spec = PerceptSpec(name, params, doc, plugin, key,
                           tuple(tuple(values[n]) if n in values else None for n in params)
                           if values else ())
        old = self.percepts.get((name, spec.arity))
        if old is not None and (old.params, old.key) != (spec.params, spec.key):
            raise ValueError(f"percept {name}/{spec.arity} is declared differently by "
                             f"{old.plugin} and {plugin}")
        self.percepts.setdefault((name, spec.arity), spec)
        return spec

    def declare_pain(self, name: str, params, doc: str, plugin: str) -> PainSpec:
        spec = PainSpec(name, tuple(params), doc, plugin)
        self.pains.setdefault((name, spec.arity), spec)
        return spec

    def action(self, name: str, params=(), doc: str = "", plugin: Optional[str] = None,
               values=None, known=None):
        """Decorator: declare an action and bind its implementation in one go."""
        def wrap(fn):
            self.declare_action(name, params, doc or (fn.__doc__ or "").strip().split("\n")[0],
                                plugin or name.split(".")[0], values=values, known=known)
            self.impls[name] = fn
            return fn
        return wrap

    def bind(self, name: str, fn: Callable) -> None:
        if name not in self.actions:
            raise ValueError(f"cannot bind {name}: no plugin declared it")
        self.impls[name] = fn

    def unbound_actions(self) -> list[str]:
        return sorted(n for n in self.actions if n not in self.impls)

    def copy(self) -> "Registry":
        return Registry(dict(self.actions), dict(self.impls), dict(self.percepts),
                        dict(self.pains), dict(self.sensors), list(self.starters))
