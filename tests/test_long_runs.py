"""A run of any length in flat memory (issue: long runs): the plots' series are bounded and
evenly spread, and a run that keeps no record gives the same summary, alerts and plots as
one that keeps them all."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from asaf_bdi.plugins.series import Series


@settings(max_examples=200, deadline=None)
@given(st.integers(2, 64), st.integers(0, 5000))
def test_a_series_is_bounded_evenly_spread_and_ends_with_the_last_point(capacity, n):
    s = Series(capacity)
    for i in range(n):
        s.append(i)
    got = list(s)
    assert len(got) == len(s) <= capacity + 1
    if n == 0:
        assert got == [] and not s
        return
    assert got[0] == 0 and got[-1] == n - 1  # the whole run, first to last
    held = got[:-1] if (n - 1) % s.stride else got
    assert held == list(range(0, n, s.stride))  # every stride-th point, none other
    assert s.complete == (n <= capacity) and (not s.complete or got == list(range(n)))
    assert len(held) > capacity // 2 or s.complete  # never thinned more than it must


def test_a_run_that_keeps_no_record_reports_what_one_that_keeps_them_all_does():
    from asaf_bdi.plugins import episode
    runs = {}
    for keep in (True, False):
        bot, env, mind, _ = episode.prepare("nao", "hand-push", 0, joints=(
            "RElbowRoll", "RShoulderPitch"))
        try:
            runs[keep] = episode.run(bot, env, mind, keep=keep)
        finally:
            env.close()
    full, lean = runs[True], runs[False]
    assert lean.records == [] and lean.others == [] and full.records
    clock = ("wall_time_s", "real_time_factor")
    assert {k: v for k, v in lean.summary.items() if k not in clock} == \
        {k: v for k, v in full.summary.items() if k not in clock}
    joints = ("RElbowRoll", "RShoulderPitch")
    taken = sorted(full.records + full.others,  # the order the loop takes them in
                   key=lambda r: (r["seq"], joints.index(r["joint"])))
    # the alerts the summary lists, the plots' series: as every record gives them
    assert lean.said == [a for r in taken for a in r["alerts"]][:episode.SAID_KEPT]
    assert lean.said and len(lean.said) == min(full.summary["alerts"], episode.SAID_KEPT)
    assert list(lean.series["attention"]) == [
        (r["time"], r["joint"], r["cdv"], r["mind_state"] == "constrained") for r in taken]
    assert list(lean.series["marks"]) == [(a["time"], r["cdv"], a["name"]) for r in taken
                                          for a in r["actions"] if a["name"] in episode.MARKED]
    warned = [(p["time"], p["value"]) for r in full.records if r["warning"] != "none"
              for p in r["predictions"]]
    assert warned and list(lean.series["warned"]["RElbowRoll"]) == warned
    shoulder = [(r["time"], r["value"], r["belief"] == "special") for r in full.others]
    assert list(lean.series["readings"]["RShoulderPitch"]) == shoulder
    assert lean.series["attention"].complete  # a short run: every point kept
