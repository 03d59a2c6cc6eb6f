"""The Pain Matrix of Table 3.3, row by row, as docs/rules.md §8 and docs/asaf.md read it:
how the data is initiated, which modules run, where the Signal Distributor routes the
signal, which pain is activated and which response the Response Modifier chooses."""

from __future__ import annotations

import pytest

from asaf_bdi.asaf import pain_matrix as pm
from asaf_bdi.asaf.regions import FaultyRegion, PainDictionary, PainKind, Thresholds
from asaf_bdi.plugins.replay_episode import replay

TH = Thresholds(1.385669, 1.585669, 2.085669)  # Table 6.66's magnitudes
REGION = FaultyRegion("RShoulderPitch", TH, TH)
PAINS = PainDictionary([PainKind("1.0", "PP", ("none", "slight"), ""),
                        PainKind("2.2", "IP", ("moderate", "severe"), ""),
                        PainKind("3.1", "SMP", ("none", "slight"), ""),
                        PainKind("3.2", "SMP", ("moderate", "severe"), "")])
BO = 0.000856642


def assess(current, preds=(), warned=False, **kw):
    return pm.assess(current, list(preds), REGION, PAINS, BO, warned, **kw)


@pytest.fixture(scope="module")
def shoulder():  # the thesis's Pain Matrix trial of the shoulder, every reading
    return {r["seq"]: r for r in replay("pm-push-up", halt=False).records}


@pytest.fixture(scope="module")
def observer():  # the thesis's empathy Pain Matrix trial, the Observer's projections
    return {r["seq"]: r for r in replay("empathy-pm-up", halt=False,
                                         exteroceptive=True).records}


# ---- initiation (the columns)

def test_internal_initiation_leaves_every_module_idle_and_activates_no_pain(shoulder):
    """Before prediction starts the framework initiates internally: Booster, PO, SD, CM
    and RM are idle (Table 3.3: Ignored; the text: 'the Booster will not be activated')."""
    for seq in (1, 2, 3):
        r = shoulder[seq]
        assert r["pain_matrix"]["initiation"] == "internal"
        assert all(r["pain_matrix"][k] is None for k in
                   ("painorg", "sigdist", "booster", "consciousness_modifier", "response"))
        assert r["pain"] == [] and r["pain_matrix"]["routes"] == []
        assert r["cdv"] == 119  # the awareness framework runs: its CDV is set (Table 6.62)


def test_external_initiation_is_the_sensor_the_data_came_from(shoulder, observer):
    assert {shoulder[s]["pain_matrix"]["initiation"] for s in range(4, 14)} == {"proprioceptive"}
    assert {observer[s]["pain_matrix"]["initiation"] for s in (4, 5)} == {"exteroceptive"}
    with pytest.raises(ValueError):
        assess(1.0, initiation="internal")  # the kernel assesses external data only


# ---- the modules (the rows)

def test_the_booster_boosts_external_data_of_either_sensor():
    for source in ("proprioceptive", "exteroceptive"):
        res = assess(1.4772, initiation=source)
        assert res.boost == BO and res.feedback == "boost"
        assert res.painorg == pytest.approx(1.4780566)  # Table 6.63


def test_the_boosters_counter_feedback_takes_back_false_information():
    """A reading far from what the mind's own first prediction expected (a spike) is
    false information: with param booster_false_rad set, the Booster takes back the
    unexpected part, and the Matrix does not activate (Sec. 3.4.2)."""
    plain = assess(1.70, [1.72], expected=0.60)  # off, as in the thesis
    assert plain.cm == "standard"
    countered = assess(1.70, [1.72], expected=0.60, false_rad=0.2)
    assert countered.feedback == "counter" and countered.boost == pytest.approx(-1.10)
    assert countered.painorg == pytest.approx(0.60) and countered.cm is None
    assert countered.pain == () or all(p["class"] != "IP" for p in countered.pain)
    near = assess(1.70, [1.72], expected=1.60, false_rad=0.2)  # as expected: boosted
    assert near.feedback == "boost" and near.cm == "standard"


def test_the_pain_originator_primes_the_signal_distributor_only_above_low():
    below = assess(1.30)
    assert below.painorg == pytest.approx(1.30 + BO) and below.cm is None
    assert below.routes == ()


def test_the_signal_distributor_routes_internally_first_and_externally_once_confirmed(observer):
    first = assess(1.60)  # CM active, no earlier warning: possibly noise
    assert first.cm == "standard" and first.routes == ("consciousness_modifier",)
    assert not first.acts and first.response_kind is None and first.warning != "next_pain"
    confirmed = assess(1.60, warned=True)
    assert confirmed.routes == ("consciousness_modifier", "response_modifier")
    assert confirmed.acts and confirmed.warning == "next_pain"
    # the thesis's empathy Observer: detected at 4, let it pass, acted at 5 (Sec. 6.3.2)
    assert observer[4]["pain_matrix"]["routes"] == ["consciousness_modifier"]
    assert observer[5]["pain_matrix"]["routes"] == ["consciousness_modifier",
                                                    "response_modifier"]


def test_the_consciousness_modifier_is_standard_above_medium_and_critical_above_high():
    assert assess(1.60).cm == "standard" and assess(2.10).cm == "critical"


def test_the_response_modifier_chooses_self_or_empathic_by_source_and_its_level_by_pain():
    own = assess(1.60, warned=True)
    assert (own.response_kind, own.response) == ("self", "medium")
    severe = assess(2.10, warned=True)
    assert (severe.response_kind, severe.response) == ("self", "high")
    seen = assess(1.60, warned=True, initiation="exteroceptive")
    assert (seen.response_kind, seen.response) == ("empathic", "medium")


# ---- activated pain (the rows under "Activated Pain")

def test_proprioceptive_pain_comes_from_predictions_in_a_danger_zone():
    """Predictions in danger "low" (medium, high] activate Proprioceptive Pain and give no
    recommendation; one in danger "medium" (above high) warns Future Pain, at its step
    (Table 6.64, cycle 12). ``warn_low`` (param pm_warn_from = low) warns from "low"."""
    low = assess(1.0, [1.7, 1.8, 1.9, 2.0])
    assert [p["code"] for p in low.pain] == ["1.0"] and low.warning == "none"
    assert low.danger == ("low",) * 4 and low.warned  # the next reading may act on it
    medium = assess(1.0, [1.7, 1.9, 2.1, 2.3])
    assert medium.danger == ("low", "low", "medium", "medium")
    assert [p["code"] for p in medium.pain] == ["1.0"] and medium.warning == "future_pain"
    assert assess(1.0, [1.7, 1.8, 1.9, 2.0], warn_low=True).warning == "future_pain"


def test_inflammatory_pain_comes_with_an_active_consciousness_modifier():
    assert [(p["code"], p["level"]) for p in assess(1.60).pain] == [("2.2", "moderate")]
    assert [(p["code"], p["level"]) for p in assess(2.10).pain] == [("2.2", "severe")]


def test_sensory_malfunction_pain_comes_from_special_readings_with_the_matrix_idle(tmp_path):
    data = tmp_path / "spike.csv"
    data.write_text("seq,time_s,value_rad\n1,0.0,0.5\n2,0.52,0.5\n3,1.04,0.5\n4,1.56,0.5\n"
                    "5,2.08,nan\n6,2.60,0.5\n")
    [special] = [r for r in replay(str(data), model="pain_matrix", halt=False).records
                 if r["belief"] == "special"]
    assert [p["class"] for p in special["pain"]] == ["SMP"]
    assert special["pain_matrix"]["initiation"] == "proprioceptive"
    assert special["pain_matrix"]["painorg"] is None and special["pain_matrix"]["routes"] == []


# ---- responses

def test_a_self_response_and_an_empathy_response_reach_the_plans(shoulder, observer):
    assert shoulder[13]["pain_matrix"]["response_kind"] == "self"
    assert "mind.constrain" in [a["name"] for a in shoulder[13]["actions"]]
    assert observer[5]["pain_matrix"]["response_kind"] == "empathic"
    assert "mind.constrain" in [a["name"] for a in observer[5]["actions"]]


def test_the_signal_distributors_internal_route_reaches_the_plans(tmp_path):
    """The internal route (Sec. 3.4.2: the Consciousness Modifier's reaction on attention)
    is the percept pm_internal(J, Level), raised on the reading CM is first active,
    whether or not the Matrix acts: in the thesis's empathy Pain Matrix trial the
    Observer's CM is active at 4, a first detection it does not act on, and the Matrix
    acts at 5. The thesis profile leaves it unanswered; a plan that answers it does."""
    plan = tmp_path / "route.plan"
    plan.write_text('include "asaf:pain_matrix.plan";\ngoal say_route(Joint);\n'
                    'on +pm_internal(J, _) => say_route(J);\n'
                    'plan say_route(J) { mind.alert(route, "attention to the arm"); }\n')
    def alerts(**kw):
        recs = replay("empathy-pm-up", halt=False, exteroceptive=True, **kw).records
        return {r["seq"]: [a["level"] for a in r["alerts"]] for r in recs}
    own, answered = alerts(), alerts(plan=plan)
    assert all("route" not in levels for levels in own.values())
    assert "route" in answered[4] and "stop_now" not in answered[4]
    assert all("route" not in answered[s] for s in answered if s < 4)
    assert "stop_now" in answered[5]
    first_cm = min(s for s, r in observer_records().items()
                   if r["pain_matrix"]["consciousness_modifier"])
    assert first_cm == 4


def observer_records():
    return {r["seq"]: r for r in replay("empathy-pm-up", halt=False,
                                         exteroceptive=True).records}


def test_the_counter_feedback_is_a_param_of_the_plan(tmp_path):
    data = tmp_path / "jump.csv"
    rows = [0.50, 0.52, 0.54, 0.56, 0.58, 0.60, 1.70, 1.70]
    data.write_text("seq,time_s,value_rad\n" + "".join(
        f"{i},{(i - 1) * 0.52:.2f},{v}\n" for i, v in enumerate(rows, 1)))
    plan = tmp_path / "counter.plan"
    plan.write_text('include "asaf:pain_matrix.plan";\nparam booster_false_rad = 0.2;\n')
    shoulder = dict(model="pain_matrix", halt=False, joint="RShoulderPitch")  # 1.7 rad is in range
    off = {r["seq"]: r for r in replay(str(data), **shoulder).records}
    on = {r["seq"]: r for r in replay(str(data), plan=plan, **shoulder).records}
    assert off[7]["pain_matrix"]["consciousness_modifier"] == "standard"
    assert on[7]["pain_matrix"]["booster_feedback"] == "counter"
    assert on[7]["pain_matrix"]["consciousness_modifier"] is None
    assert on[8]["pain_matrix"]["booster_feedback"] != "counter"  # 1.70 again: expected now


@pytest.mark.parametrize("confirm, acts_at", [(0, 13), (1, 13), (4, 13), (5, None)])
def test_how_many_warned_readings_the_matrix_waits_for_is_a_param(tmp_path, confirm, acts_at):
    """param pm_confirm: the readings in a row whose predictions must have warned before
    the Signal Distributor routes to the Response Modifier (1, the thesis's). In the
    shoulder trial CM is first active at 13, after predictions in danger zones at 9-12:
    up to 4 it acts there, at 5 never (the trial ends)."""
    plan = tmp_path / "confirm.plan"
    plan.write_text(f'include "asaf:pain_matrix.plan";\nparam pm_confirm = {confirm};\n')
    recs = replay("pm-push-up", plan=plan, halt=False).records
    first = next((r["seq"] for r in recs if "response_modifier" in r["pain_matrix"]["routes"]),
                 None)
    assert first == acts_at


def test_without_confirmation_the_matrix_acts_on_its_first_detection(tmp_path):
    plan = tmp_path / "at-once.plan"
    plan.write_text('include "asaf:pain_matrix.plan";\nparam pm_confirm = 0;\n')
    def acting(**kw):
        recs = replay("empathy-pm-up", halt=False, exteroceptive=True, **kw).records
        return next(r["seq"] for r in recs if "response_modifier" in r["pain_matrix"]["routes"])
    assert acting() == 5 and acting(plan=plan) == 4
    bad = tmp_path / "bad.plan"
    bad.write_text('include "asaf:pain_matrix.plan";\nparam pm_confirm = -1;\n')
    from asaf_bdi.cli import main
    assert main(["check", str(bad)]) == 1


def test_the_protective_pain_matrix_counters_a_blip_it_cannot_tell_from_a_reading():
    """bench faults' blip: one reading 0.045 rad above the truth during a push at 10 ms,
    within what the joint could do (not special), is false information the protective
    Pain Matrix's Booster takes back (param booster_false_rad); the same push without
    the fault has nothing countered."""
    from asaf_bdi.plugins import episode
    push = dict(model="pain_matrix", noise_std=0.002)
    clean = episode.simulate("nao", "hand-push", 4, **push)
    assert clean.summary["countered_readings"] == 0
    at = clean.summary["push"]["onset_s"] + 0.3
    blip = episode.simulate("nao", "hand-push", 4, fault="blip", fault_at_s=at, **push)
    assert blip.summary["special_readings"] == 0
    assert blip.summary["countered_readings"] == 1
    (countered,) = [r for r in blip.records if r.get("pain_matrix")
                    and r["pain_matrix"]["booster_feedback"] == "counter"]
    assert countered["time"] >= at and countered["pain_matrix"]["booster"] < 0
    # it takes back the unexpected part: what the Pain Originator counts is about where
    # the readings before led the mind to expect the joint, not where the blip put it
    assert countered["pain_matrix"]["painorg"] < abs(countered["value"]) - 0.03
    assert blip.summary["stop_s"] is not None and not blip.summary["entered_faulty_region"]
