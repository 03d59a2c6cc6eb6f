"""The belief base: beliefs grouped by (state, name, arity), with argument indexes.

A ground lookup is one dict probe. A query with a ground argument goes through the index
of that name at that argument's position (the first ground one); the compiler asks for
the index of every name and position it sees queried that way (and the agent for keyed
percepts), so positions never looked up do not pay for keeping one. Only a query with no
ground argument scans, and then only the beliefs of its own name and arity.
"""

from __future__ import annotations

from typing import Iterator, Optional

Key = tuple  # (state, name, arity)

CURRENT, PREDICTION, SPECIAL = "current", "prediction", "special"
STATES = (CURRENT, PREDICTION, SPECIAL)


class BeliefBase:
    __slots__ = ("_groups", "_first", "_more", "on_change", "watch_add", "watch_remove",
                 "watch_all", "count")

    def __init__(self) -> None:
        self._groups: dict[Key, dict[tuple, float]] = {}
        self._first: dict[Key, dict[object, dict[tuple, None]]] = {}  # only indexed keys
        # key -> ((position, index), ...): the indexes on a later argument, same shape
        self._more: dict[Key, tuple] = {}
        # on_change(op, key, args), op "+" or "-", is called for the keys in ``watch_add``
        # and ``watch_remove`` (for every key while ``watch_all``): the agent raises its
        # events and traces through it.
        self.on_change = None
        self.watch_add: set = set()
        self.watch_remove: set = set()
        self.watch_all = False
        self.count = 0  # beliefs held

    def index(self, key: Key, pos: int = 0) -> None:
        """Keep an index of ``key``'s beliefs by their argument at ``pos`` from now on."""
        if pos >= key[2] or (key in self._first if pos == 0 else
                             any(p == pos for p, _ in self._more.get(key, ()))):
            return
        index: dict = {}
        for args in self._groups.get(key, ()):
            index.setdefault(args[pos], {})[args] = None
        if pos == 0:
            self._first[key] = index
        else:
            self._more[key] = self._more.get(key, ()) + ((pos, index),)

    def indexed_later(self, key: Key) -> bool:
        """Whether ``key`` has an index on an argument after the first (then the agent's
        fast path does not swap its beliefs in place: group_of)."""
        return key in self._more

    # ---- queries
    def holds(self, key: Key, args: tuple) -> bool:
        group = self._groups.get(key)
        return group is not None and args in group

    def group(self, key: Key) -> dict:
        return self._groups.get(key) or {}

    def group_of(self, key: Key) -> dict:
        """The live dict of ``key``'s beliefs (args -> time), made when missing and the
        same dict for the base's life. The agent's fast path replaces a key's one belief
        by another in it directly (the count does not change; an indexed key is never
        swapped so) and raises the events itself; anything else goes through add,
        remove and replace."""
        group = self._groups.get(key)
        if group is None:
            group = self._groups[key] = {}
        return group

    def index_of(self, key: Key) -> Optional[dict]:
        """The live first-argument index of ``key`` (first argument -> {args: None}), or
        None when it has none: the same dict for the base's life once made. The agent's
        fast path swaps one belief for another sharing its first argument in it and in
        ``group_of(key)`` (a bucket of one belief stays, with the other in it)."""
        return self._first.get(key)

    def with_first(self, key: Key, first):
        """The beliefs of ``key`` whose first argument equals ``first``."""
        index = self._first.get(key)
        if index is not None:
            return index.get(first) or {}
        return [a for a in self._groups.get(key, ()) if a[0] == first]

    def index_at(self, key: Key, pos: int) -> Optional[dict]:
        """The live index of ``key`` by its argument at ``pos`` (value -> {args: None}),
        or None when it has none."""
        if pos == 0:
            return self._first.get(key)
        for p, index in self._more.get(key, ()):
            if p == pos:
                return index
        return None

    def with_at(self, key: Key, pos: int, value):
        """The beliefs of ``key`` whose argument at ``pos`` equals ``value``."""
        index = self.index_at(key, pos)
        if index is not None:
            return index.get(value) or {}
        return [a for a in self._groups.get(key, ()) if a[pos] == value]

    def all(self) -> Iterator[tuple[Key, tuple]]:
        for key, group in self._groups.items():
            for args in group:
                yield key, args

    def __len__(self) -> int:
        return self.count

    # ---- changes
    def add(self, key: Key, args: tuple, time: float = 0.0) -> bool:
        group = self._groups.get(key)
        if group is None:
            group = self._groups[key] = {}
        elif args in group:
            return False
        group[args] = time
        self.count += 1
        index = self._first.get(key)
        if index is not None:
            bucket = index.get(args[0])
            if bucket is None:
                index[args[0]] = {args: None}
            else:
                bucket[args] = None
        more = self._more.get(key)
        if more is not None:
            for pos, index in more:
                bucket = index.get(args[pos])
                if bucket is None:
                    index[args[pos]] = {args: None}
                else:
                    bucket[args] = None
        if self.watch_all or key in self.watch_add:
            self.on_change("+", key, args)
        return True

    def remove(self, key: Key, args: tuple) -> bool:
        group = self._groups.get(key)
        if group is None or args not in group:
            return False
        del group[args]
        self.count -= 1
        index = self._first.get(key)
        if index is not None:
            bucket = index[args[0]]
            del bucket[args]
            if not bucket:
                del index[args[0]]
        more = self._more.get(key)
        if more is not None:
            for pos, index in more:
                bucket = index[args[pos]]
                del bucket[args]
                if not bucket:
                    del index[args[pos]]
        if self.watch_all or key in self.watch_remove:
            self.on_change("-", key, args)
        return True

    def replace(self, key: Key, args: tuple, time: float = 0.0, key_args: int = 0) -> Optional[tuple]:
        """Remove the beliefs of this name that share the first ``key_args`` arguments
        (all of them when 0), then add ``args``. Returns the last removed tuple, if any."""
        group = self._groups.get(key)
        if not group:
            self.add(key, args, time)
            return None
        if key_args == 0:
            stale = [a for a in group if a != args]
        else:
            prefix = args[:key_args]
            stale = [a for a in self.with_first(key, args[0])
                     if a[:key_args] == prefix and a != args]
        old = None
        for a in stale:
            self.remove(key, a)
            old = a
        self.add(key, args, time)
        return old
