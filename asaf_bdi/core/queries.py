"""Belief queries and patterns: how a literal in a condition finds beliefs, and how a
trigger or a plan head matches an event's arguments.

Binding is decided statically: at every point of a clause the compiler knows which
variables are bound, so a query compiles to a dict probe (all arguments ground), a
first-argument index lookup, or a scan of one name's beliefs, and binds only the slots
that are still free.
"""

from __future__ import annotations

from typing import Callable

from ..lang import ast as A
from .beliefs import CURRENT
from .expressions import UNBOUND, Scope, tuple_of


class Queries:
    """The part of the compiler that compiles belief queries and patterns (a mixin of
    ``Compiler``)."""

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
            args_of = tuple_of(fns)
            return None, (lambda env: bb.holds(key, args_of(env)))
        has_first = bool(ground) and ground[0][0] == 0
        first_fn = ground[0][1] if has_first else None
        if has_first:
            bb.index(key)
        checks = tuple((i, f) for i, f in ground if not (has_first and i == 0))
        groups = bb._groups
        # A search reads the belief base's dicts as they are: nothing changes a belief
        # while a condition is evaluated.
        if len(binds) == 1 and not checks and not same:
            (bpos, bslot), = binds
            return _search1(bb, groups, key, first_fn, bpos, bslot), None
        return _search(bb, groups, key, first_fn, checks, tuple(same), tuple(binds)), None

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


def _search1(bb, groups, key, first_fn, bpos, bslot) -> Callable:
    """The maker of a query that binds one slot and checks nothing else: the first
    belief (of those with the first argument ``first_fn`` gives, when it is set) for
    which the rest of the condition holds (Expressions._cond)."""
    def make(then):
        # nothing after it (then None): the first belief is the solution
        if then is None and first_fn is not None:
            def first1(env):
                for args in bb.with_first(key, first_fn(env)):
                    env[bslot] = args[bpos]
                    return True
                return False
            return first1
        if then is None:
            def first1(env):
                group = groups.get(key)
                if group:
                    for args in group:
                        env[bslot] = args[bpos]
                        return True
                return False
            return first1

        def search1(env):
            if first_fn is not None:
                candidates = bb.with_first(key, first_fn(env))
            else:
                candidates = groups.get(key) or ()
            for args in candidates:
                env[bslot] = args[bpos]
                if then(env):
                    return True
            env[bslot] = UNBOUND
            return False
        return search1
    return make


def _search(bb, groups, key, first_fn, checks, same, binds) -> Callable:
    """The maker of any other query: candidates by the first argument when it is ground
    (else all of the name's beliefs), each checked against the other ground arguments
    (computed once a search) and the repeated variables, then its free slots bound."""
    def make(then):
        def search(env):
            if first_fn is not None:
                candidates = bb.with_first(key, first_fn(env))
            else:
                candidates = groups.get(key) or ()
            want = [(i, f(env)) for i, f in checks]
            for args in candidates:
                for i, v in want:
                    if args[i] != v:
                        break
                else:
                    for i, j in same:
                        if args[i] != args[j]:
                            break
                    else:
                        for i, s in binds:
                            env[s] = args[i]
                        if then is None or then(env):
                            return True
            for _, s in binds:
                env[s] = UNBOUND
            return False
        return search
    return make
