"""Belief queries and patterns: how a literal in a condition finds beliefs, and how a
trigger or a plan head matches an event's arguments.

Binding is decided statically: at every point of a clause the compiler knows which
variables are bound, so a query compiles to a dict probe (all arguments ground), an
index lookup (at its first ground argument, or at a variable an equality right after it
fixes), or a scan of one name's beliefs, and binds only the slots that are still free.
"""

from __future__ import annotations

from typing import Callable

from ..lang import ast as A
from .beliefs import CURRENT
from .expressions import UNBOUND, Scope, tuple_of


# A query with a ground argument at any place looks its candidates up by it; False keeps
# to the plain path, where only a ground first argument does (the tests compare the two).
INDEX_ANY = True


class Queries:
    """The part of the compiler that compiles belief queries and patterns (a mixin of
    ``Compiler``)."""

    def _query(self, e: A.Lit, sc: Scope, equal=None):
        """A belief query: probe, index lookup or scan, binding free slots.

        The candidates come from the index at the first ground argument. ``equal``:
        (variable, expression) of an equality that follows the query in a conjunction
        (``q(K, W) and K == c``, see fold_equality): where the query has no ground
        argument, the beliefs whose argument at the variable's place equals the
        expression are the candidates; the variable is still bound to the belief's
        argument and the equality still tested after, so nothing else changes."""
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
        at = None  # (position, value fn) the candidates are looked up by
        if ground and (INDEX_ANY or ground[0][0] == 0):
            at = ground[0]
        elif INDEX_ANY and equal is not None and equal[0] in first_pos:
            at = (first_pos[equal[0]], self.value(equal[1], sc))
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
        ipos, ifn = at if at is not None else (0, None)
        if ifn is not None:
            bb.index(key, ipos)
        checks = tuple((i, f) for i, f in ground if at is None or i != ipos)
        groups = bb._groups
        # A search reads the belief base's dicts as they are: nothing changes a belief
        # while a condition is evaluated.
        if len(binds) == 1 and not checks and not same:
            (bpos, bslot), = binds
            return _search1(bb, groups, key, ipos, ifn, bpos, bslot), None
        return _search(bb, groups, key, ipos, ifn, checks, tuple(same), tuple(binds)), None

    def fold_equality(self, query, test, sc: Scope):
        """(variable, expression) when ``test`` is ``V == X`` or ``X == V`` for a variable V
        that ``query`` (a belief literal) binds and an expression X of constants and
        variables bound before it; None otherwise (Queries._query's ``equal``)."""
        if not (isinstance(query, A.Lit) and isinstance(test, A.Binary) and test.op == "=="):
            return None
        binds = {a.name for a in query.args or () if isinstance(a, A.Var)
                 and not a.anonymous and a.name not in sc.bound}
        for var, other in ((test.left, test.right), (test.right, test.left)):
            if isinstance(var, A.Var) and var.name in binds and _bound_only(other, sc.bound):
                return var.name, other
        return None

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


def _bound_only(e, bound) -> bool:
    """Whether expression ``e`` is made of constants, operators and variables in
    ``bound`` only (no belief query, no random builtin, nothing it would bind)."""
    if isinstance(e, (A.Num, A.Str, A.Bool)):
        return True
    if isinstance(e, A.Var):
        return not e.anonymous and e.name in bound
    if isinstance(e, A.Unary):
        return e.op == "-" and _bound_only(e.operand, bound)
    if isinstance(e, A.Binary):
        return e.op in ("+", "-", "*", "/", "%") and _bound_only(e.left, bound) and \
            _bound_only(e.right, bound)
    return isinstance(e, A.Lit) and e.args is None and e.state is None  # an atom


def _search1(bb, groups, key, ipos, first_fn, bpos, bslot) -> Callable:
    """The maker of a query that binds one slot and checks nothing else: the first
    belief (of those whose argument at ``ipos`` is what ``first_fn`` gives, when it is
    set) for which the rest of the condition holds (Expressions._cond)."""
    def make(then):
        # nothing after it (then None): the first belief is the solution
        if then is None and first_fn is not None:
            def first1(env):
                for args in (bb.with_first(key, first_fn(env)) if ipos == 0 else
                             bb.with_at(key, ipos, first_fn(env))):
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
                candidates = bb.with_first(key, first_fn(env)) if ipos == 0 else \
                    bb.with_at(key, ipos, first_fn(env))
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


def _search(bb, groups, key, ipos, first_fn, checks, same, binds) -> Callable:
    """The maker of any other query: candidates by the argument at ``ipos`` when
    ``first_fn`` gives it (else all of the name's beliefs), each checked against the
    other ground arguments (computed once a search) and the repeated variables, then its
    free slots bound."""
    def make(then):
        def search(env):
            if first_fn is not None:
                candidates = bb.with_first(key, first_fn(env)) if ipos == 0 else \
                    bb.with_at(key, ipos, first_fn(env))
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
