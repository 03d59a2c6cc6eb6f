"""Python's garbage collector while a run's readings are handled.

Before the first reading, everything the run was set up with (the modules, the plan's
parse tables and compiled program, the simulator's bindings) is already in the
collector's oldest generation, and every full collection walks it again, though none of it
will become garbage during the run. ``steady_collector`` freezes it out of the collector's
view for the run (``gc.freeze``) and collects the young generation every
``YOUNG_THRESHOLD`` new container objects instead of CPython's 700, so that the
collector runs less often and walks only what the run made. Garbage keeps being
collected during the run; the frozen objects are handed back to the collector when the
run ends, and the thresholds are put back as they were.

Measured over 2,000 replayed readings (callgrind, bench/asaf_cycle.py's trial, no
database): the collector cost 12,400 instructions a reading, 5.5% of the loop; with this,
about 900 (docs/asaf.md, "The garbage collector during a run").
"""

from __future__ import annotations

import gc
import threading
from contextlib import contextmanager

YOUNG_THRESHOLD = 5000  # new container objects between two young collections in a run

_lock = threading.Lock()
_depth = 0  # runs inside steady_collector now (in any thread)
_saved: tuple = ()  # the thresholds before the first of them
_froze = False  # whether the first one froze: not when someone had frozen objects before


def begin() -> None:
    """A run's first reading is next: the collector as a run wants it. Nested and
    concurrent runs share it: each ``begin`` is matched by an ``end``, and the last one
    out restores what the first one found."""
    global _depth, _saved, _froze
    with _lock:
        if _depth == 0:
            _saved = gc.get_threshold()
            # a program that froze its own objects (before forking workers, say) keeps
            # them frozen: unfreezing cannot tell ours from theirs, so then none is added
            _froze = gc.get_freeze_count() == 0
            if _froze:
                gc.freeze()
            if 0 < _saved[0] < YOUNG_THRESHOLD:  # 0: the user turned collection off
                gc.set_threshold(YOUNG_THRESHOLD, *_saved[1:])
        _depth += 1


def end() -> None:
    """The run that called ``begin`` is over (however it ended)."""
    global _depth
    with _lock:
        if _depth == 0:
            return
        _depth -= 1
        if _depth == 0:
            gc.set_threshold(*_saved)
            if _froze:
                gc.unfreeze()


@contextmanager
def steady_collector():
    """``begin`` and ``end`` around a ``with`` block."""
    begin()
    try:
        yield
    finally:
        end()
