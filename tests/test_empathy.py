"""The empathy scenario: the marker under three lights, back-projection against known
poses, the Observer's message to the Mediator, and a short end-to-end run."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("pybullet")

from asaf_nao import load_config  # noqa: E402
from asaf_nao.empathy import EmpathyRun, World, run  # noqa: E402
from asaf_nao.perception import find_marker  # noqa: E402

from asaf_bdi.core.values import Atom  # noqa: E402
from asaf_bdi.database import Database  # noqa: E402

CFG = load_config()
EMP = CFG["empathy"]


@pytest.fixture(scope="module")
def world():
    w = World(CFG)
    yield w
    w.close()


def test_the_marker_is_found_in_three_lights(world):
    world.pose(0.4)
    centres, brightness = [], []
    for light in ("default", "dim", "shadow"):
        rgb, centre = world.look(light)
        assert centre is not None, light
        centres.append(centre)
        u, v = int(centre[0]), int(centre[1])
        brightness.append(float(rgb[v - 3:v + 4, u - 3:u + 4, 0].mean()))  # the marker's red
    assert brightness[1] < 0.7 * brightness[0], "dim light is dimmer on the marker"
    assert max(abs(a[0] - b[0]) + abs(a[1] - b[1]) for a in centres for b in centres) < 1.5
    # a fixed RGB threshold (R > 150, G < 80, B < 80) loses the marker in dim light
    rgb, _ = world.look("dim")
    fixed = (rgb[:, :, 0] > 150) & (rgb[:, :, 1] < 80) & (rgb[:, :, 2] < 80)
    assert fixed.sum() < EMP["marker_rule"]["min_pixels"]


def test_no_marker_no_centre():
    assert find_marker(np.full((240, 320, 3), 90, dtype=np.uint8), EMP["marker_rule"]) is None


def test_back_projection_against_known_poses(world):
    cal = world.calibrate()
    assert cal.rms_rad < 0.005 and cal.poses == len(EMP["calibration_poses"])
    errors = []
    for pitch in np.linspace(-2.0, 2.0, 17):
        world.pose(float(pitch))
        _, centre = world.look("shadow")
        point = world.camera.on_plane_y(centre[0], centre[1], world.plane_y)
        errors.append(cal.angle(point) - pitch)
    assert max(abs(e) for e in errors) < 0.01


def test_the_observer_tells_the_mediator_to_resist(world):
    from asaf_bdi.core.agent import Agent
    from asaf_bdi.plugins.agents import Society
    from asaf_bdi.plugins.discovery import build_registry
    from asaf_bdi.program import load
    from asaf_bdi.resources import shipped
    from asaf_nao import plugin
    registry = build_registry(["nao"])
    society = Society()
    observer, mediator = (Agent(load(shipped("plans", plan), registry).raise_on_errors(),
                                registry, name=name)
                          for plan, name in (("observer_empathy.plan", "observer"),
                                             ("mediator.plan", "mediator")))
    society.join(observer)
    society.join(mediator)
    world.pose(0.0)
    plugin.attach(world.mediator, bodies={"mediator": world.mediator,
                                          "observer": world.observer})
    try:
        observer.push_percept("warning", ("RShoulderPitch", Atom("next_pain"), 1))
        observer.run_until_idle()
        assert mediator.inbox, "the message reached the Mediator"
        mediator.run_until_idle()
        assert world.mediator.stiffness["RShoulderPitch"] == 1.0
        assert [o["text"] for o in observer.outputs] == ["Stop now"]
    finally:
        plugin.attach(None)


def test_a_wild_frame_is_special_and_triggers_nothing():
    from asaf_bdi.asaf.config import from_program
    from asaf_bdi.asaf.mind import RobotMind
    from asaf_bdi.asaf.special import SensorLimits
    from asaf_bdi.core.agent import Agent
    from asaf_bdi.plugins.discovery import build_registry
    from asaf_bdi.program import load
    from asaf_bdi.resources import shipped
    registry = build_registry(["nao"])
    agent = Agent(load(shipped("plans", "observer.plan"), registry).raise_on_errors(), registry)
    config = from_program(agent.program, "spd")
    config.limits = {"RShoulderPitch": SensorLimits(-2.0857, 2.0857, 0.05, 8.27)}
    mind = RobotMind(agent, config, exteroceptive=True, sampling_s=0.0333)
    first = mind.perceive("RShoulderPitch", 1, 0.0, 0.01)
    wild = mind.perceive("RShoulderPitch", 2, 0.0333, -1.2)  # 36 rad/s: no shoulder moves so
    lost = mind.perceive("RShoulderPitch", 3, 0.0666, None)  # the marker was not seen
    assert first["belief"] == "current"
    assert wild["belief"] == "special" and "faster" in wild["special"]
    assert lost["belief"] == "special" and wild["actions"] == lost["actions"] == []
    assert all(r["warning"] == "none" for r in (first, wild, lost))


def test_an_empathy_run_end_to_end(tmp_path):
    db = Database(tmp_path / "e.sqlite")
    out = run(EmpathyRun(direction="down", model="spd", seed=1, frames_dir=tmp_path / "frames"),
              db=db)
    s = out.summary
    assert s["observer_stop_s"] is not None and s["mediator_resisted_s"] is not None
    assert s["mediator_faulty_entry_s"] is None or s["observer_stop_s"] < s["mediator_faulty_entry_s"]
    assert s["projection_rms_rad"] < 0.02 and s["projection_max_rad"] < 0.05
    assert s["wrong_region_frames"] == 0
    assert all(r.get("exteroceptive") for r in out.observer)
    assert list((tmp_path / "frames").glob("frame-*.png"))
    assert math.isclose(db.calibration("observer-camera")["rms_rad"], out.calibration["rms_rad"])
    # the initiation stage: the Observer's awareness (the thesis's CDV 2 for SPD) and the
    # faulty regions of both robots, Table 6.66
    init = db.calibration("empathy-initiation")
    assert (init["observer_cdv"], init["observer_region"]) == (2, 1) == (
        s["observer_initial_cdv"], s["observer_initial_region"])
    for robot in ("observer", "mediator"):
        th = init["faulty_regions"][robot]
        assert th["negative"] == {"low": 1.38313, "medium": 1.58313, "high": 2.08313}
        assert th["positive"] == {"low": 1.385669, "medium": 1.585669, "high": 2.085669}
    # Tables 6.69-6.70: both robots' data cycles by the decision, and the empathy delay
    assert s["observer_data_cycles"] > 0 and s["mediator_data_cycles"] > 0
    assert s["empathy_delay_ms"] == pytest.approx(
        (s["mediator_resisted_s"] - s["observer_stop_s"]) * 1e3)
    # with the Observer's computation: its decision frame's cost, one of the frame costs
    assert 0 < s["observer_decision_ms"] < 10_000
    assert s["empathy_response_ms"] == pytest.approx(
        s["observer_decision_ms"] + s["empathy_delay_ms"])
    from asaf_nao.empathy import data_cycles
    table = data_cycles(out).splitlines()
    assert table[0].split() == ["N", "|", "Mediator:", "data", "cycle", "data", "|",
                                "Observer:", "data", "cycle", "data", "prediction"]
    assert len(table) == 1 + 8 + 2  # the 8 frames up to the decision, the totals, the thesis
    assert f"the Mediator {s['mediator_data_cycles']} data cycles" in table[-2]
    assert "with the Observer's computation of its decision frame" in table[-2]
    assert table[-1].startswith("the thesis (Table 6.70): the Mediator's data cycles 75, 227")


def test_the_pain_matrix_observer_decides_before_the_arm_is_hurt(world):
    # its Booster is the advance it predicts: it decides while the other arm is still out
    # of its faulty region, where the thesis's constant Booster waits until it is inside
    ahead = run(EmpathyRun(direction="up", model="pain_matrix", seed=3), world=world).summary
    thesis = run(EmpathyRun(direction="up", model="pain_matrix", seed=3, booster="0.000787"),
                 world=world).summary
    assert ahead["booster"] == "predicted_advance" and thesis["booster"] == "0.000787"
    assert ahead["unattended_entry_s"] == thesis["unattended_entry_s"] is not None
    assert ahead["mediator_faulty_entry_s"] is None and ahead["lead_s"] > 0
    assert abs(ahead["mediator_angle_at_stop_rad"]) < abs(ahead["faulty_region_rad"])
    assert thesis["observer_stop_s"] > thesis["mediator_faulty_entry_s"]
    assert abs(thesis["mediator_angle_at_stop_rad"]) > abs(thesis["faulty_region_rad"])


def test_the_observers_exteroceptive_terms_come_from_its_camera(world):
    """Eq. 3.2-3.3 in empathy: the Pain Originator counts the projection less the camera's
    calibrated error, and the Signal Distributor takes it back (docs/rules.md, 8)."""
    out = run(EmpathyRun(direction="up", model="pain_matrix", seed=3), world=world)
    rms = out.summary["calibration_rms_rad"]
    assert 0 < rms < 0.01
    assert out.summary["observer_exteroceptive_rad"] == [-rms, rms]
    assessed = [r for r in out.observer if r.get("pain_matrix")
                and r["pain_matrix"]["painorg"] is not None]
    assert assessed
    for r in assessed:
        pm = r["pain_matrix"]
        assert pm["painorg"] == pytest.approx(abs(r["value"]) + pm["booster"] - rms)
        assert pm["sigdist"] == pytest.approx(pm["painorg"] + pm["booster"] + rms)


def test_without_a_camera_the_camera_terms_are_zero():
    """A replay of the Observer's plan has no camera: nothing vouches, nothing is taken."""
    from asaf_bdi.plugins.replay_episode import replay
    from asaf_bdi.resources import shipped
    res = replay("empathy-pm-up", plan=str(shipped("plans", "observer.plan")),
                 exteroceptive=True, joint="RShoulderPitch")
    assessed = [r["pain_matrix"] for r in res.records if r.get("pain_matrix")
                and r["pain_matrix"]["painorg"] is not None]
    assert assessed
    for r, pm in zip([r for r in res.records if r.get("pain_matrix")
                      and r["pain_matrix"]["painorg"] is not None], assessed):
        assert pm["painorg"] == pytest.approx(abs(r["value"]) + pm["booster"])


def test_the_observer_s_initial_awareness_is_set_at_the_initiation_stage(world):
    from asaf_nao.empathy import initial_cdv
    assert initial_cdv(EmpathyRun(direction="up", model="pain_matrix")) == 95  # the thesis's
    assert initial_cdv(EmpathyRun(direction="down", model="pain_matrix")) == 119
    assert initial_cdv(EmpathyRun(model="pain_matrix", cdv=130)) == 130
    out = run(EmpathyRun(direction="down", model="spd", seed=5, cdv=130), world=world)
    assert (out.summary["observer_initial_cdv"], out.summary["observer_initial_region"]) == (130, 6)
    first = out.observer[0]
    assert (first["cdv"], first["region"]) == (130, 6)


def test_unattended_entry_is_the_same_push_with_nobody_responding(world):
    from asaf_nao.empathy import unattended_entry
    er = EmpathyRun(direction="down", model="spd", seed=4)
    first = unattended_entry(er, world, 1.385669)
    assert first is not None and unattended_entry(er, world, 1.385669) == first
    assert unattended_entry(er, world, 3.0) is None  # past the joint's range: never


def test_run_empathy_json_ends_with_its_summary(tmp_path, capsys):
    import json
    from asaf_bdi.cli import main
    code = main(["run", "--scenario", "empathy", "--direction", "down", "--seed", "2", "--json",
                 "--out", str(tmp_path), "--no-db"])
    lines = capsys.readouterr().out.splitlines()
    assert code == 0
    summary = json.loads(lines[-1])
    for key in ("direction", "model", "seed", "projection_rms_rad", "projection_max_rad",
                "wrong_region_frames", "observer_stop_s", "mediator_faulty_entry_s",
                "frame_cost_ms_median"):
        assert key in summary
    records = [json.loads(line) for line in lines[:-1]]
    assert records and all(r["exteroceptive"] for r in records)
    assert list((tmp_path / "empathy-down-spd-seed2" / "frames").glob("*.png"))
    assert (tmp_path / "empathy-down-spd-seed2" / "shoulder.png").stat().st_size > 0


@pytest.mark.parametrize("argv, needle", [
    (["--noise", "0.1"], "--noise cannot be used with --scenario empathy"),
    (["--booster", "0.001"], "a Booster belongs to the Pain Matrix model"),
    (["--model", "pain-matrix", "--booster", "some"], "a number, predicted_advance or attended"),
])
def test_run_empathy_refuses_options_it_cannot_honour(argv, needle, capsys):
    from asaf_bdi.cli import main
    code = main(["run", "--scenario", "empathy", "--no-db", *argv])
    assert code == 1 and needle in capsys.readouterr().err


def test_bench_empathy_writes_its_table(tmp_path, capsys):
    from asaf_bdi.cli import main
    code = main(["bench", "empathy", "--episodes", "1", "--seed", "3", "--model", "pain-matrix",
                 "--out", str(tmp_path)])
    assert code == 0
    import json
    rows = json.loads((tmp_path / "empathy.json").read_text())
    assert [(r["booster"], r["direction"]) for r in rows] == [
        ("predicted_advance", "up"), ("predicted_advance", "down"),
        ("0.000787", "up"), ("0.000787", "down")]
    for r in rows:
        assert r["runs"] == 1 and r["decided"] <= r["runs"]
        assert r["stop_before_entry"] + r["stop_after_entry_or_never"] == r["runs"]
    table = (tmp_path / "empathy.md").read_text()
    assert table.count("\n") == 6 and "| pain_matrix | 0.000787 | down |" in table
    assert table in capsys.readouterr().out
