"""A run's series for its plots, in bounded memory whatever the run's length.

A :class:`Series` keeps every point it is given until it holds ``capacity`` of them; then it
drops every second one it holds and from then on keeps every second point it is given,
and so on, each time the stride doubling. What it holds is always evenly spread over the
whole run (the points whose index is a multiple of the stride), plus the last point
given, so a plot of an hour-long run draws the same shape as the run, from at most
``capacity`` + 1 points. A run shorter than ``capacity`` keeps every point: its plots are
the same as those drawn from every reading.
"""

from __future__ import annotations

from typing import Iterator

CAPACITY = 4096  # points a plot needs at most: more than a figure's pixels across


class Series:
    """At most ``capacity`` + 1 points, evenly spread over all that were appended."""

    __slots__ = ("capacity", "kept", "stride", "given", "last")

    def __init__(self, capacity: int = CAPACITY):
        if capacity < 2:
            raise ValueError("a series keeps at least 2 points")
        self.capacity = capacity
        self.kept: list = []
        self.stride = 1  # every stride-th point given is kept
        self.given = 0
        self.last = None  # the last point given, kept or not

    def append(self, point) -> None:
        if self.given % self.stride == 0:
            kept = self.kept
            kept.append(point)
            if len(kept) > self.capacity:
                del kept[1::2]  # the points at odd multiples of the stride
                self.stride *= 2
        self.given += 1
        self.last = point

    def points(self) -> list:
        """The points held, in order, the last one given at the end."""
        if self.given and (self.given - 1) % self.stride != 0:
            return self.kept + [self.last]
        return list(self.kept)

    @property
    def complete(self) -> bool:
        """Whether it holds every point it was given."""
        return self.stride == 1

    def __iter__(self) -> Iterator:
        return iter(self.points())

    def __len__(self) -> int:
        return len(self.kept) + (1 if self.given and (self.given - 1) % self.stride else 0)

    def __bool__(self) -> bool:
        return self.given > 0

    def __getitem__(self, i):
        return self.points()[i]

    def __eq__(self, other) -> bool:
        if isinstance(other, Series):
            return self.points() == other.points()
        if isinstance(other, (list, tuple)):
            return self.points() == list(other)
        return NotImplemented

    __hash__ = None  # it changes as points come

    def __repr__(self) -> str:
        return f"Series({len(self)} of {self.given} points, every {self.stride})"
