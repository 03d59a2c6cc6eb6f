"""Attention that moves (plans/attention.plan, on the NAO's arm: nao_attention.plan): the
unconstrained mind explores its regions, a Future Pain focuses it on the joint's body
part, Next Pain constrains it, and it releases itself once no joint has been in danger
for release_after_s."""

from __future__ import annotations

import pytest

from asaf_bdi.core.agent import Agent
from asaf_bdi.core.values import Atom
from asaf_bdi.plugins.discovery import build_registry
from asaf_bdi.program import load_string
from asaf_bdi.resources import shipped

ELBOW, SHOULDER = "RElbowRoll", "RShoulderPitch"


def mind(seed: int = 0, responses: bool = False) -> Agent:
    registry = build_registry(["replay"])
    text = 'include "asaf:nao_attention.plan";\n'  # attention on the NAO's arm
    if responses:  # the SPD's Stop Now, which constrains the mind
        text = 'include "asaf:spd.plan";\n' + text
    program = load_string(text, registry, file="attention-test.plan",
                          base=shipped("plans")).raise_on_errors()
    return Agent(program, registry, seed=seed, name="attention")


def feed(agent: Agent, t: float, warnings: dict, special: tuple = ()) -> None:
    """One reading of every joint at time t, with its warning ('none' if not given)."""
    for joint in (ELBOW, SHOULDER):
        if joint in special:
            agent.push_percept("joint", (joint, 9.9, t), state="special", time=t)
            agent.evoke_pain("smp", (joint, "3.2", Atom("moderate"), Atom("damaged")))
        else:
            agent.push_percept("joint", (joint, 0.5, t), time=t)
        agent.push_percept("warning", (joint, Atom(warnings.get(joint, "none")), 0), time=t)
        agent.run_until_idle()


def timeline(agent: Agent, start: float, end: float, warnings=None, step: float = 0.05,
             special: tuple = ()):
    """(time, region, mind state) after each reading from start to end."""
    out = []
    n = round((end - start) / step)
    for k in range(n + 1):
        t = round(start + k * step, 6)
        feed(agent, t, (warnings or (lambda t: {}))(t), special)
        out.append((t, agent.value_of("attention"), agent.value_of("mind_state").name))
    return out


def shifts(line):
    return [(t, region) for (t, region, _), (_, before, _) in zip(line[1:], line) if region != before]


def test_the_unconstrained_mind_explores_every_dwell_and_repeats_from_its_seed():
    line = timeline(mind(seed=1), 0.0, 3.0)
    moved = shifts(line)
    assert len(moved) == 6  # every 0.5 s (attention_dwell_s) over 3 s
    assert all(abs((b - a) - 0.5) < 1e-6 for (a, _), (b, _) in zip(moved, moved[1:]))
    assert all(state == "unconstrained" for *_, state in line)
    assert timeline(mind(seed=1), 0.0, 3.0) == line  # the same seed, the same walk
    assert shifts(timeline(mind(seed=2), 0.0, 3.0)) != moved


def test_a_future_pain_focuses_on_the_joints_body_part_without_constraining():
    def warn(t):
        return {SHOULDER: "future_pain"} if 1.0 <= t < 2.5 else {}
    line = timeline(mind(), 0.0, 4.0, warn)
    during = [(region, state) for t, region, state in line if 1.0 <= t < 2.5]
    assert set(during) == {(2, "unconstrained")}  # the shoulder's body part: region 2
    after = shifts([x for x in line if x[0] >= 2.5])
    # the warning is none at 2.5 s, the focus ends, and the next reading explores again
    assert after and after[0][0] == pytest.approx(2.55)


def test_next_pain_constrains_and_the_mind_releases_itself_after_the_danger():
    def warn(t):
        return {ELBOW: "next_pain"} if 1.0 <= t <= 1.5 else {}
    agent = mind(responses=True)
    line = timeline(agent, 0.0, 5.0, warn)
    constrained = [t for t, _, state in line if state == "constrained"]
    assert constrained[0] == pytest.approx(1.0)
    # the last danger at 1.5 s; released at the first reading 2.0 s (release_after_s) later
    assert constrained[-1] == pytest.approx(3.45)
    assert all(region == 1 for t, region, state in line if state == "constrained")
    assert shifts([x for x in line if x[0] >= 3.5])  # and it explores again
    said = [o["text"] for o in agent.outputs]
    assert said == ["Stop now"]


def test_a_damaged_sensor_keeps_the_mind_constrained():
    agent = mind(responses=True)
    timeline(agent, 0.0, 1.0, lambda t: {ELBOW: "next_pain"} if t >= 1.0 else {})
    line = timeline(agent, 1.05, 5.0, special=(ELBOW,))  # the elbow's sensor is blind
    assert {state for _, _, state in line} == {"constrained"}
