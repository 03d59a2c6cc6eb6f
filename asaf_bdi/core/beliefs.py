"""The belief base: beliefs indexed by (state, name, arity) and by their first argument.

A ground lookup is one dict probe; a lookup with a ground first argument goes through the
first-argument index; only a query with a free first argument scans the beliefs of that
name and arity. Nothing scans the beliefs of other names.
"""

from __future__ import annotations

from typing import Iterator, Optional

Key = tuple  # (state, name, arity)

CURRENT, PREDICTION, SPECIAL = "current", "prediction", "special"
STATES = (CURRENT, PREDICTION, SPECIAL)


class BeliefBase:
    __slots__ = ("_groups", "_first", "on_change")

    def __init__(self) -> None:
        self._groups: dict[Key, dict[tuple, float]] = {}
        self._first: dict[Key, dict[object, dict[tuple, None]]] = {}
        # on_change(op, key, args): op is "+" or "-"; set by the agent to raise events.
        self.on_change = None

    # ---- queries
    def holds(self, key: Key, args: tuple) -> bool:
        group = self._groups.get(key)
        return group is not None and args in group

    def group(self, key: Key) -> dict:
        return self._groups.get(key) or {}

    def with_first(self, key: Key, first) -> dict:
        index = self._first.get(key)
        if not index:
            return {}
        return index.get(first) or {}

    def candidates(self, key: Key, first=None, has_first: bool = False):
        """Argument tuples that may match, narrowed by the first argument when known."""
        if has_first and key[2] > 0:
            return self.with_first(key, first)
        return self.group(key)

    def all(self) -> Iterator[tuple[Key, tuple]]:
        for key, group in self._groups.items():
            for args in group:
                yield key, args

    def __len__(self) -> int:
        return sum(len(g) for g in self._groups.values())

    # ---- changes
    def add(self, key: Key, args: tuple, time: float = 0.0) -> bool:
        group = self._groups.get(key)
        if group is None:
            group = self._groups[key] = {}
        if args in group:
            return False
        group[args] = time
        if args:
            index = self._first.get(key)
            if index is None:
                index = self._first[key] = {}
            bucket = index.get(args[0])
            if bucket is None:
                index[args[0]] = {args: None}
            else:
                bucket[args] = None
        if self.on_change is not None:
            self.on_change("+", key, args)
        return True

    def remove(self, key: Key, args: tuple) -> bool:
        group = self._groups.get(key)
        if group is None or args not in group:
            return False
        del group[args]
        if args:
            bucket = self._first[key][args[0]]
            del bucket[args]
            if not bucket:
                del self._first[key][args[0]]
        if self.on_change is not None:
            self.on_change("-", key, args)
        return True

    def replace(self, key: Key, args: tuple, time: float = 0.0, key_args: int = 0) -> Optional[tuple]:
        """Remove the beliefs of this name that share the first ``key_args`` arguments
        (all of them when 0), then add ``args``. Returns the last removed tuple, if any."""
        group = self._groups.get(key)
        old = None
        if group:
            if key_args == 0:
                stale = [a for a in group if a != args]
            elif key_args == 1:
                stale = [a for a in self.with_first(key, args[0]) if a != args]
            else:
                prefix = args[:key_args]
                stale = [a for a in self.with_first(key, args[0])
                         if a[:key_args] == prefix and a != args]
            for a in stale:
                self.remove(key, a)
                old = a
        self.add(key, args, time)
        return old
