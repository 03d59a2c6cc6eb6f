"""Expressions of the plan language compiled to closures over a slot array (``env``):
values, conditions, the builtins, and the constant folding the checker and the hot guards
use. Nothing here turns plan text into Python source or calls ``eval``.

A condition compiles to a plain test when it binds nothing, and to a search for its first
solution when it binds variables (a belief query, an ``and`` or ``or`` of them): each
query loops over its candidates and calls the rest of the condition on each, so
backtracking makes no generator. ``Compiler`` (compile.py) combines this with the belief
queries (queries.py) and plan bodies (bodies.py).
"""

from __future__ import annotations

import math
import operator
from typing import Callable, Optional

from ..lang import ast as A
from .beliefs import CURRENT
from .values import Atom

UNBOUND = object()


MAX_STRING = 1_000_000  # characters a string value may have (docs/plan-language.md, Limits)


def _too_long(n: int) -> ValueError:
    return ValueError(f"a string of {n} characters; strings have at most {MAX_STRING}")


def _long(out: str) -> str:
    """The string a ``+`` made, refused past MAX_STRING."""
    if len(out) > MAX_STRING:
        raise _too_long(len(out))
    return out


# A whole number stays below this in magnitude, as a literal does (18 digits,
# lang/parser.py MAX_DIGITS): every operation that can make a larger one fails its step
# instead, so no plan can build numbers whose arithmetic grows without bound
# (docs/plan-language.md, Limits).
MAX_WHOLE = 10 ** 18


def _whole(out):
    """A whole number a step computed, refused past MAX_WHOLE."""
    if -MAX_WHOLE < out < MAX_WHOLE:
        return out
    raise OverflowError("overflow: a whole number past 18 digits")


def _add(a, b):
    out = a + b
    cls = out.__class__
    if cls is int:
        return _whole(out)
    return out if cls is not str else _long(out)


def _sub(a, b):
    out = a - b
    return _whole(out) if out.__class__ is int else out


def _mul(a, b):
    """``*``; a string repeated is refused before it is built when it would be too long."""
    if a.__class__ is str or b.__class__ is str:
        text, times = (a, b) if a.__class__ is str else (b, a)
        if isinstance(times, int) and len(text) * max(times, 0) > MAX_STRING:
            raise _too_long(len(text) * times)
    out = a * b
    return _whole(out) if out.__class__ is int else out


def _rounded(fn: Callable) -> Callable:
    """round, floor or ceil, whose whole number from a large float is bounded too."""
    return lambda x: _whole(fn(x))


def _mod(a, b):
    """``%`` on numbers. On a string it would be printf-style formatting, whose widths
    (``"%999999999s"``) allocate at will: it is refused."""
    if a.__class__ is str:
        raise TypeError("% takes numbers; strings have no formatting operator")
    return a % b


_ARITH = {"+": _add, "-": _sub, "*": _mul, "/": operator.truediv, "%": _mod}


_COMPARE = {"==": operator.eq, "!=": operator.ne, "<": operator.lt, "<=": operator.le,
            ">": operator.gt, ">=": operator.ge}


def _sign(x):
    return (x > 0) - (x < 0)


# Pure builtin functions a plan may call in an expression: name -> (arity, function).
BUILTINS: dict[str, tuple[int, Callable]] = {
    "abs": (1, abs), "min": (2, min), "max": (2, max), "round": (1, _rounded(round)),
    "floor": (1, _rounded(math.floor)), "ceil": (1, _rounded(math.ceil)),
    "sqrt": (1, math.sqrt),
    "sign": (1, _sign), "is_finite": (1, math.isfinite),
}


RANDOM_BUILTINS = {"random": 0, "random_int": 2}  # drawn from the agent's seeded generator


RESERVED = set(BUILTINS) | set(RANDOM_BUILTINS)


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


class Expressions:
    """The part of the compiler that turns expressions into closures (a mixin of
    ``Compiler``: it reports through ``self.error`` and queries through ``self._query``)."""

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
            first, rights = _chain(e, _ARITH)
            if len(rights) > SHORT_CHAIN:  # V + V + ...: folded in a loop, left to right
                f0 = self.value(first, sc)
                steps = tuple((_ARITH[op], self.value(r, sc)) for op, r in reversed(rights))

                def fold(env):
                    acc = f0(env)
                    for op, f in steps:
                        acc = op(acc, f(env))
                    return acc
                return fold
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
        make, pure = self._cond(e, sc)
        return pure if pure is not None else make(None)

    def _cond(self, e: A.Expr, sc: Scope):
        """-> (search maker or None, pure test or None); exactly one is set. A condition
        that binds nothing is a pure test. One that binds (a belief query, an ``and`` or
        ``or`` of them) gives a maker: ``make(then)`` is env -> bool, the search for the
        first solution for which ``then(env)`` also holds (``then`` None: any solution),
        which leaves that solution bound, or unbinds what it bound and is False. A
        conjunction's left side searches with its right side as ``then``: backtracking
        is a loop over the candidates that calls the rest, with no generator, and every
        search is put together once, when the plan is compiled."""
        if isinstance(e, A.Lit) and not (e.state is None and e.name in RESERVED):
            return self._query(e, sc)
        if isinstance(e, A.Unary) and e.op == "not":
            inner = self.condition(e.operand, sc.fork())
            return None, (lambda env: not inner(env))
        if isinstance(e, A.Binary) and e.op in ("and", "or"):
            first, rights = _chain(e, (e.op,))
            if len(rights) > SHORT_CHAIN:
                operands = [first] + [r for _, r in reversed(rights)]
                return (self._all(operands, sc) if e.op == "and" else
                        self._any(operands, sc))
        if isinstance(e, A.Binary) and e.op == "and":
            lm, lp = self._left(e.left, e.right, sc)
            rm, rp = self._cond(e.right, sc)
            if lm is None and rm is None:
                return None, (lambda env: lp(env) and rp(env))

            def conj(then):
                right = rm(then) if rm is not None else _then(rp, then)
                return lm(right) if lm is not None else _then(lp, right)
            return conj, None
        if isinstance(e, A.Binary) and e.op == "or":
            left, right = sc.fork(), sc.fork()
            lm, lp = self._cond(e.left, left)
            rm, rp = self._cond(e.right, right)
            sc.bound |= left.bound & right.bound  # bound after only if both sides bind it
            if lm is None and rm is None:
                return None, (lambda env: lp(env) or rp(env))

            def disj(then):
                lf = lm(then) if lm is not None else _then(lp, then)
                rf = rm(then) if rm is not None else _then(rp, then)
                return lambda env: lf(env) or rf(env)
            return disj, None
        f = self.value(e, sc)
        if isinstance(e, A.Binary) and e.op in _COMPARE or isinstance(e, A.Bool):
            return None, f  # already a bool
        return None, (lambda env: bool(f(env)))

    def _left(self, e: A.Expr, after, sc: Scope):
        """``_cond`` of a conjunction's operand ``e`` followed by ``after``: a belief
        query followed by an equality on a variable it binds (``q(K, W) and K == c``)
        looks its candidates up by that equality (Queries.fold_equality)."""
        if after is not None and isinstance(e, A.Lit) and \
                not (e.state is None and e.name in RESERVED):
            equal = self.fold_equality(e, after, sc)
            if equal is not None:
                return self._query(e, sc, equal)
        return self._cond(e, sc)

    def _all(self, operands: list, sc: Scope):
        """A long conjunction, as _cond gives one: its pure tests in runs, each run one
        loop; the searches (queries that bind) each call the rest of it."""
        parts: list = []  # ("test", [tests]) and ("search", make), in order
        searches = 0  # queries that bind a variable: known from the text, checked or run
        for k, o in enumerate(operands):
            searches += isinstance(o, A.Lit) and any(
                isinstance(a, A.Var) and not a.anonymous and a.name not in sc.bound
                for a in o.args or ())
            m, p = self._left(o, operands[k + 1] if k + 1 < len(operands) else None, sc)
            if m is None:
                if parts and parts[-1][0] == "test":
                    parts[-1][1].append(p)
                else:
                    parts.append(("test", [p]))
            else:
                parts.append(("search", m))
        if searches > MAX_SEARCHES:
            self.error(f"this condition chains {searches} belief queries that bind variables; "
                       f"one condition may chain at most {MAX_SEARCHES}", operands[0].pos,
                       "split it over a guard and a sub-goal, or test fewer beliefs at once")
        tests = [_all_of(ps) if kind == "test" else ps for kind, ps in parts]
        if all(kind == "test" for kind, _ in parts):
            return None, tests[0]

        def conj(then):
            f = then
            for (kind, _), t in zip(reversed(parts), reversed(tests)):
                f = t(f) if kind == "search" else _then(t, f)
            return f
        return conj, None

    def _any(self, operands: list, sc: Scope):
        """A long disjunction: each side in a scope of its own (what all of them bind is
        bound after), tried in order in one loop."""
        forks = [sc.fork() for _ in operands]
        compiled = [self._cond(o, f) for o, f in zip(operands, forks)]
        bound = forks[0].bound
        for f in forks[1:]:
            bound = bound & f.bound
        sc.bound |= bound
        if all(m is None for m, _ in compiled):
            return None, _any_of([p for _, p in compiled])

        def disj(then):
            return _any_of([m(then) if m is not None else _then(p, then)
                            for m, p in compiled])
        return disj, None


# A chain of more operators than this (``V + V + ...``, ``a and b and ...``) is compiled
# into one loop over its operands rather than a closure per operator, so that its length
# is not bounded by the stack; shorter ones keep the specialised closures.
SHORT_CHAIN = 8
# Searches one condition may chain: each query that binds calls the rest of the
# condition for each candidate, so they nest at run time.
MAX_SEARCHES = 128


def _chain(e, ops) -> tuple:
    """(the leftmost operand, [(op, right), ...] from the last back) of the left spine of
    operators in ``ops`` under ``e``."""
    rights = []
    while e.__class__ is A.Binary and e.op in ops:
        rights.append((e.op, e.right))
        e = e.left
    return e, rights


def _all_of(tests: list) -> Callable:
    if len(tests) == 1:
        return tests[0]
    tests = tuple(tests)

    def all_of(env):
        for t in tests:
            if not t(env):
                return False
        return True
    return all_of


def _any_of(tests: list) -> Callable:
    tests = tuple(tests)

    def any_of(env):
        for t in tests:
            if t(env):
                return True
        return False
    return any_of


def _then(test: Callable, then: Optional[Callable]) -> Callable:
    """A pure test followed by the rest of a search (``then``; None: nothing)."""
    if then is None:
        return test
    return lambda env: test(env) and then(env)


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
        first, rights = _chain(e, _ARITH)  # folded left to right, in a loop
        acc = _constant(first)
        for op, right in reversed(rights):
            rv = _constant(right)
            if _NOT_CONST in (acc, rv):
                return _NOT_CONST
            try:
                acc = _ARITH[op](acc, rv)
            except (ArithmeticError, TypeError, ValueError):
                return _NOT_CONST
        return acc
    return _NOT_CONST


def belief_keys(expr) -> tuple:
    """(the belief keys (state, name, arity) of every literal in an expression, whether
    it draws a random number). Builtin calls are not belief keys."""
    keys, todo, random = set(), [expr], False
    while todo:
        e = todo.pop()
        if isinstance(e, A.Lit):
            if e.state is None and e.name in RANDOM_BUILTINS:
                random = True
            elif not (e.state is None and e.name in BUILTINS):
                keys.add((e.state or CURRENT, e.name, e.arity))
            todo.extend(e.args or ())
        elif isinstance(e, A.Unary):
            todo.append(e.operand)
        elif isinstance(e, A.Binary):
            todo += (e.left, e.right)
    return keys, random


def reads(expr) -> Optional[frozenset]:
    """The belief keys a condition reads, or None when its value can change with no
    belief changing (it draws a random number)."""
    keys, random = belief_keys(expr)
    return None if random else frozenset(keys)


_KEYED = frozenset({int, float, str, bool, Atom})  # constants whose equality is their hash's


def keyed_constants(args) -> tuple:
    """(position, value) of each argument of a trigger or plan head that is a constant
    an index can hold: a number, string, boolean or atom written out (or folded)."""
    out = []
    for i, a in enumerate(args or ()):
        if isinstance(a, A.Var):
            continue
        v = _constant(a)
        if v is not _NOT_CONST and type(v) in _KEYED and v == v:
            out.append((i, v))
    return tuple(out)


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


# Subtraction, division and comparisons of two variables, written out per operator.
_VAR_VAR = {
    _sub: lambda i, j: lambda env: _sub(env[i], env[j]),
    operator.truediv: lambda i, j: lambda env: env[i] / env[j],
    operator.gt: lambda i, j: lambda env: env[i] > env[j],
    operator.ge: lambda i, j: lambda env: env[i] >= env[j],
    operator.lt: lambda i, j: lambda env: env[i] < env[j],
    operator.le: lambda i, j: lambda env: env[i] <= env[j],
    operator.eq: lambda i, j: lambda env: env[i] == env[j],
    operator.ne: lambda i, j: lambda env: env[i] != env[j],
}


def _plus(i, lf, j, rf):
    """``+`` with the addition inline: ``i``/``j`` the operands' slots when they are
    variables (else None, and ``lf``/``rf`` compute them). A float, the hot case, pays
    two class tests for the whole-number and string limits."""
    if i is not None and j is not None:
        def plus(env):
            out = env[i] + env[j]
            cls = out.__class__
            return out if cls is float else _whole(out) if cls is int else _long(out)
    elif i is not None:
        def plus(env):
            out = env[i] + rf(env)
            cls = out.__class__
            return out if cls is float else _whole(out) if cls is int else _long(out)
    elif j is not None:
        def plus(env):
            out = lf(env) + env[j]
            cls = out.__class__
            return out if cls is float else _whole(out) if cls is int else _long(out)
    else:
        def plus(env):
            out = lf(env) + rf(env)
            cls = out.__class__
            return out if cls is float else _whole(out) if cls is int else _long(out)
    return plus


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
        if op in _VAR_VAR:
            return _VAR_VAR[op](i, j)
        if op is _add:
            return _plus(i, lf, j, rf)
        return lambda env: op(env[i], env[j])
    if op is _add and (lc is _NOT_CONST or rc is _NOT_CONST):
        return _plus(getattr(lf, "slot", None), lf, getattr(rf, "slot", None), rf)
    if lc is not _NOT_CONST and rc is not _NOT_CONST:
        return lambda env: op(lc, rc)
    if isinstance(le, A.Var) and le.name in sc.slots:
        i = sc.slots[le.name]
        return lambda env: op(env[i], rf(env))
    if isinstance(re_, A.Var) and re_.name in sc.slots:
        j = sc.slots[re_.name]
        return lambda env: op(lf(env), env[j])
    return lambda env: op(lf(env), rf(env))
