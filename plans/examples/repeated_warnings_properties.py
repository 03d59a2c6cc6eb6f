"""Properties of plans/examples/repeated_warnings.plan, on top of the SPD model's responses.

    asaf-bdi test plans/examples/repeated_warnings.plan \
        --properties plans/examples/repeated_warnings_properties.py
"""

from asaf_bdi import testing as t

WINDOW_S = 2.0


def pp_readings(run, until):
    """The readings up to ``until`` s whose pain included proprioceptive pain."""
    return [r for r in run.records if r["time"] <= until
            and any(p["class"] == "PP" for p in r["pain"])]


@t.prop(t.readings())
def asks_to_slow_down_only_after_three_pains_within_the_window(run):
    """The request to slow down follows three readings with proprioceptive pain that fall
    within 2 s of one another."""
    for asked in run.alerts("repeated"):
        pains = pp_readings(run, asked["time"])
        recent = [r for r in pains if r["time"] >= pains[-1]["time"] - WINDOW_S] if pains \
            else []
        assert len(recent) >= 3, f"asked to slow down at {asked['time']:.2f} s after " \
                                 f"{len(recent)} pain reading(s) within {WINDOW_S} s"


@t.prop(t.rest())
def never_asks_at_rest(run):
    """At rest there is no pain to count, so no request."""
    asked = run.alerts("repeated")
    assert not asked, f"asked to slow down at {asked[0]['time']:.2f} s, at rest"
