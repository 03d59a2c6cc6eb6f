"""The garbage collector during a run (core/collector.py): the setup's objects frozen out
of its walks, fewer young collections, and everything as it was once the run is over,
however the runs nest and however they end."""

from __future__ import annotations

import gc

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from asaf_bdi.core import collector


@pytest.fixture(autouse=True)
def _as_found():
    before = gc.get_threshold()
    yield
    gc.set_threshold(*before)
    gc.unfreeze()


def test_a_run_freezes_the_setup_and_gives_everything_back():
    gc.set_threshold(700, 10, 10)
    made_before = object(), [1, 2]  # a tracked container made at setup
    with collector.steady_collector():
        assert gc.get_freeze_count() > 0
        assert gc.get_threshold() == (collector.YOUNG_THRESHOLD, 10, 10)
        # garbage made during the run is still collected
        cycle: list = []
        cycle.append(cycle)
        del cycle
        assert gc.collect() >= 1
    assert gc.get_freeze_count() == 0 and gc.get_threshold() == (700, 10, 10)
    assert made_before


def test_a_user_who_turned_collection_off_keeps_it_off():
    gc.set_threshold(0)
    with collector.steady_collector():
        assert gc.get_threshold()[0] == 0
    assert gc.get_threshold()[0] == 0


def test_objects_the_program_froze_itself_stay_frozen():
    gc.freeze()  # as a server does before it forks its workers
    theirs = gc.get_freeze_count()
    with collector.steady_collector():
        assert gc.get_threshold()[0] == collector.YOUNG_THRESHOLD
    assert theirs > 0 and gc.get_freeze_count() > 0  # not unfrozen (some may have died)


def test_a_run_that_raises_gives_everything_back():
    gc.set_threshold(900, 11, 12)
    with pytest.raises(KeyboardInterrupt):
        with collector.steady_collector():
            raise KeyboardInterrupt
    assert gc.get_freeze_count() == 0 and gc.get_threshold() == (900, 11, 12)


@settings(max_examples=50, deadline=None)
@given(st.lists(st.booleans(), max_size=12), st.integers(1, 9000))
def test_nested_runs_restore_what_the_first_found(steps, young):
    """Any sequence of begins and ends (an end with no run open does nothing): the
    collector is steady exactly while a run is open, and as found once none is."""
    gc.set_threshold(young, 10, 10)
    gc.unfreeze()
    open_runs = 0
    for begin in steps:
        if begin:
            collector.begin()
            open_runs += 1
        else:
            collector.end()
            open_runs = max(0, open_runs - 1)
        if open_runs:
            assert gc.get_threshold()[0] == max(young, collector.YOUNG_THRESHOLD)
            assert gc.get_freeze_count() > 0
        else:
            assert gc.get_threshold() == (young, 10, 10) and gc.get_freeze_count() == 0
    for _ in range(open_runs):
        collector.end()
    assert gc.get_threshold() == (young, 10, 10) and gc.get_freeze_count() == 0


def test_a_replay_leaves_the_collector_as_it_found_it():
    from asaf_bdi.plugins.replay_episode import replay
    gc.set_threshold(700, 10, 10)
    seen = []
    replay("online-push-1", on_record=lambda rec: seen.append(gc.get_threshold()[0]))
    assert seen and set(seen) == {collector.YOUNG_THRESHOLD}
    assert gc.get_freeze_count() == 0 and gc.get_threshold() == (700, 10, 10)
