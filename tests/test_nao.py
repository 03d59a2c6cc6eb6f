"""The NAO plugin: its URDF, stiffness as a torque limit, the encoder, the push model,
and short end-to-end runs (headless, seconds)."""

from __future__ import annotations

import json
import math
import random
import xml.etree.ElementTree as ET

import pytest

pytest.importorskip("pybullet")

from asaf_nao import load_config, plugin  # noqa: E402
from asaf_nao.scenario import Context, Episode, run_episode  # noqa: E402
from asaf_nao.sim import ArmSim, JointSensor, PushProfile  # noqa: E402
from asaf_nao.urdf import ARM, right_arm  # noqa: E402

from asaf_bdi.cli import main  # noqa: E402

CFG = load_config()


@pytest.fixture(scope="module")
def sim():
    s = ArmSim(CFG, "v3.2")
    yield s
    s.close()


@pytest.mark.parametrize("model", ["v3.2", "v3.3"])
def test_urdf_has_the_arm_of_appendix_b(model):
    root = ET.fromstring(right_arm(CFG, model))
    joints = {j.get("name"): j for j in root.iter("joint")}
    assert set(ARM) <= set(joints)
    limits = CFG["models"][model]["limits"]
    for name in ARM:
        lim = joints[name].find("limit")
        assert (float(lim.get("lower")), float(lim.get("upper"))) == tuple(limits[name])
        assert float(lim.get("effort")) == CFG["joints"][name]["effort"]
    yaw = joints["RElbowYaw"].find("origin").get("xyz").split()
    assert float(yaw[0]) == CFG["models"][model]["arm"]["upper_arm_length"]
    masses = {link.get("name"): float(link.find("inertial/mass").get("value"))
              for link in root.iter("link")}
    assert masses["r_wrist"] == CFG["links"]["r_wrist"]["mass"]
    colors = [c.get("rgba") for c in root.iter("color")]
    assert any(c.startswith("0.9 0.05 0.05") for c in colors), "the red hand marker"
    s = ArmSim(CFG, model)  # loads in PyBullet
    assert set(s.joint_index) == set(ARM)
    s.close()


def test_the_faulty_region_lies_where_the_elbow_can_go():
    for model, m in CFG["models"].items():
        assert m["faulty_regions"]["RElbowRoll"]["low"] < m["limits"]["RElbowRoll"][1], model


def _push(sim, force_n, seconds=1.0):
    sim.reset(CFG["initial_pose"], CFG["collaborative_stiffness"])
    start = sim.angle("RElbowRoll")
    for _ in range(int(seconds / sim.dt)):
        pos, _ = sim.marker_state(velocity=False)
        d = sim.arc_tangent(pos)
        sim.step(tuple(force_n * x for x in d))
    return start, sim.angle("RElbowRoll")


def test_stiffness_is_a_torque_limit(sim):
    # the elbow's limit at the hand: stiffness * effort over the forearm's lever (~0.11 m)
    s = CFG["collaborative_stiffness"]["RElbowRoll"]
    lever = CFG["models"]["v3.2"]["arm"]["lower_arm_length"] + \
        CFG["models"]["v3.2"]["arm"]["hand_offset_x"]
    limit = s * CFG["joints"]["RElbowRoll"]["effort"] / lever
    start, end = _push(sim, 0.7 * limit)
    assert abs(end - start) < 1e-3, "a push below the limit holds"
    start, end = _push(sim, 1.5 * limit)
    assert end - start > 0.3, "a push above it moves the arm"
    sim.reset(CFG["initial_pose"], {j: 1.0 for j in ARM})  # full stiffness resists it
    start = sim.angle("RElbowRoll")
    for _ in range(int(1.0 / sim.dt)):
        pos, _ = sim.marker_state(velocity=False)
        sim.step(tuple(1.5 * limit * x for x in sim.arc_tangent(pos)))
    assert abs(sim.angle("RElbowRoll") - start) < 1e-2


def _raise_then_stiffen(cfg):
    """The empathy scene's Mediator: its arm raised by a push at the hand, then stiffened
    (Arm Resist) as the person lets go. The shoulder's path from then on."""
    sim = ArmSim(cfg, "v3.2")
    try:
        emp = cfg["empathy"]
        sim.reset(emp["mediator_pose"], emp["mediator_stiffness"])
        for _ in range(int(1.5 / sim.dt)):
            pos, _ = sim.marker_state(velocity=False)
            sim.step(tuple(-8.0 * x for x in sim.arc_tangent(pos, "RShoulderPitch")))
        raised = sim.angle("RShoulderPitch")
        sim.set_stiffness({j: 1.0 for j in ARM})
        path = []
        for _ in range(int(2.0 / sim.dt)):
            sim.step()
            path.append(sim.angle("RShoulderPitch"))
        return emp["mediator_pose"]["RShoulderPitch"], raised, path
    finally:
        sim.close()


def test_a_stiffened_arm_returns_to_its_posture_without_overshoot():
    posture, raised, path = _raise_then_stiffen(CFG)
    assert raised < posture - 0.5
    assert max(path) < posture + 0.02 and abs(path[-1] - posture) < 0.02
    # PyBullet's default gain swings the heavy arm past its posture: why robot.yaml sets one
    default = {**CFG, "physics": {**CFG["physics"], "position_gain": 0.1}}
    posture, _, path = _raise_then_stiffen(default)
    assert max(path) > posture + 0.3


def test_the_encoder_quantises_to_12_bits(sim):
    sim.reset(CFG["initial_pose"], CFG["collaborative_stiffness"])
    q = 2 * math.pi / 4096
    sensor = JointSensor(sim, "RElbowRoll", 12, 0.0, random.Random(0))
    v = sensor.read()
    assert abs(v / q - round(v / q)) < 1e-9 and abs(v - sim.angle("RElbowRoll")) <= q / 2
    noisy = JointSensor(sim, "RElbowRoll", 12, 0.01, random.Random(0))
    readings = {noisy.read() for _ in range(50)}
    assert len(readings) > 5 and all(abs(r / q - round(r / q)) < 1e-9 for r in readings)


def test_the_push_model_is_seeded():
    a = PushProfile.draw(CFG["human"], random.Random("push-5"))
    b = PushProfile.draw(CFG["human"], random.Random("push-5"))
    c = PushProfile.draw(CFG["human"], random.Random("push-6"))
    assert a == b != c
    lo, hi = CFG["human"]["peak_force_n"]
    assert lo <= a.peak_force_n <= hi


def test_same_seed_same_episode():
    ctx = Context()
    try:
        runs = [run_episode(Episode(seed=4, period_s=0.05), ctx) for _ in range(2)]
    finally:
        ctx.close()
    keep = lambda s: {k: v for k, v in s.items() if k not in ("wall_time_s", "real_time_factor")}  # noqa: E731
    assert keep(runs[0].summary) == keep(runs[1].summary)
    assert runs[0].records == runs[1].records


def test_the_mind_keeps_the_elbow_out_and_the_control_does_not():
    ctx = Context()
    try:
        mind = run_episode(Episode(seed=0), ctx).summary
        control = run_episode(Episode(seed=0, mind=False), ctx).summary
        rest = run_episode(Episode(scenario="rest", seed=0, noise_std=0.002, period_s=0.05),
                           ctx).summary
    finally:
        ctx.close()
    assert mind["stop_s"] is not None and mind["stiffened_s"] is not None
    assert not mind["entered_faulty_region"] and mind["peak_elbow_rad"] < 1.5521
    assert control["entered_faulty_region"] and control["faulty_region_entry_s"] > control["push_start_s"]
    assert rest["first_warning_s"] is None and rest["stop_s"] is None


def test_nao_actions_are_asynchronous_and_checked(sim):
    from asaf_bdi.plugins.registry import ActionError

    reported = []

    class Ctx:
        class agent:
            @staticmethod
            def push_percept(name, args, *rest):
                reported.append((name, args, h.done))

    plugin.attach(sim)
    try:
        sim.reset(CFG["initial_pose"], CFG["collaborative_stiffness"])
        h = plugin.set_stiffness(Ctx, "RArm", 1.0)
        assert not h.done and sim.stiffness["RElbowRoll"] == 1.0
        assert reported == []  # the robot reports what its motors hold once it has acted
        sim.step()
        plugin.tick(sim.time)
        assert h.done and h.status == "succeeded"
        assert reported == [("stiffness", ("RArm", 1.0), False)]  # before the handle's success
        with pytest.raises(ActionError, match="no joint or chain"):
            plugin.set_stiffness(Ctx, "LLeg", 1.0)
        with pytest.raises(ActionError, match="from 0 to 1"):
            plugin.set_stiffness(Ctx, "RArm", 2.0)
    finally:
        plugin.attach(None)


def test_run_json_ends_with_the_summary(tmp_path, capsys):
    code = main(["run", "--seed", "0", "--json", "--out", str(tmp_path),
                 "--db", str(tmp_path / "r.sqlite")])
    lines = capsys.readouterr().out.splitlines()
    assert code == 0
    summary = json.loads(lines[-1])
    for key in ("scenario", "seed", "model", "entered_faulty_region", "faulty_region_entry_s",
                "first_warning_s", "stop_s", "peak_elbow_rad", "real_time_factor"):
        assert key in summary
    assert summary["entered_faulty_region"] is False
    assert all("seq" in json.loads(line) for line in lines[:-1])
    report = tmp_path / f"run-{summary['run_id']}"
    assert (report / "RElbowRoll.png").exists() and (report / "report.md").exists()


def test_run_no_mind_shows_the_elbow_entering(tmp_path, capsys):
    assert main(["run", "--no-mind", "--out", str(tmp_path)]) == 0
    assert "ENTERED the faulty region" in capsys.readouterr().out


def test_say_prints_and_completes_when_spoken(sim, tmp_path, capsys):
    import shutil

    class Ctx:
        agent = None

    plugin.attach(sim, speech_dir=tmp_path)
    try:
        sim.reset(CFG["initial_pose"], CFG["collaborative_stiffness"])
        h = plugin.say(Ctx, "Stop now")
        assert "NAO says: Stop now" in capsys.readouterr().out
        plugin.tick(sim.time + 0.1)
        assert not h.done  # eight characters take longer than 0.1 s to say
        plugin.tick(sim.time + 1.0)
        assert h.done and plugin.said[-1][1] == "Stop now"
        if shutil.which("espeak-ng"):
            assert list(tmp_path.glob("say-*.wav"))
    finally:
        plugin.attach(None)


@pytest.mark.parametrize("scenario", ["hand-push", "empathy"])
def test_gui_without_a_display_is_a_clear_error(scenario, monkeypatch, tmp_path, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr("sys.platform", "linux")
    code = main(["run", "--scenario", scenario, "--gui", "--no-db", "--out", str(tmp_path)])
    assert code == 1 and "--gui needs a display" in capsys.readouterr().err


def test_a_two_joint_run_shows_attention_moving(tmp_path, capsys):
    """Both joints monitored: the mind explores before the push, focuses and constrains
    on the elbow's danger, releases itself after it and explores again; the report's
    plot has the attention panel."""
    ctx = Context()
    try:
        out = run_episode(Episode(seed=0, joints=("RElbowRoll", "RShoulderPitch"),
                                  settle_s=3.0), ctx)
    finally:
        ctx.close()
    assert {r["joint"] for r in out.others} == {"RShoulderPitch"}
    assert len(out.others) == len(out.records)  # one shoulder reading per elbow reading
    records = sorted(out.records + out.others, key=lambda r: r["time"])
    acts = [(a["name"], a["time"]) for r in records for a in r["actions"]
            if a["name"].startswith("mind.") and a["name"] != "mind.alert"]
    names = [n for n, _ in acts]
    stop = out.summary["stop_s"]
    assert stop is not None and not out.summary["entered_faulty_region"]
    assert "mind.explore" in names[:names.index("mind.constrain")]  # explored first
    released = next(t for n, t in acts if n == "mind.release")
    assert released >= stop + 2.0  # release_after_s after the last danger
    assert "mind.explore" in names[names.index("mind.release"):]  # and explores again
    assert all(r["region"] == 1 for r in records
               if r["mind_state"] == "constrained")
    from asaf_bdi.episode_report import plot_episode
    assert plot_episode(out, tmp_path / "elbow.png").stat().st_size > 10_000
    code = main(["run", "--no-db", "--joints", "RElbowRoll,RBicep", "--out", str(tmp_path)])
    assert code == 1 and "unknown joint 'RBicep'" in capsys.readouterr().err


def test_a_two_joint_run_is_stored_and_reported(tmp_path, capsys):
    db = tmp_path / "two.sqlite"
    assert main(["run", "--joints", "RElbowRoll,RShoulderPitch", "--db", str(db),
                 "--out", str(tmp_path)]) == 0
    capsys.readouterr()
    from asaf_bdi.database import Database
    store = Database(db)
    run = store.run("last")
    assert store.joints(run["id"]) == ["RElbowRoll", "RShoulderPitch"]
    assert store.readings(run["id"], "RElbowRoll") == store.readings(run["id"], "RShoulderPitch")
    report = (tmp_path / f"run-{run['id']}" / "report.md").read_text()
    assert "The run also monitored RShoulderPitch; these tables show RElbowRoll." in report
    store.close()


def test_the_manifest_joints_are_the_arm_the_simulation_builds_and_the_mind_protects():
    """The NAO's joints live in its manifest once: the simulated arm's stops and speed
    limits, the sensor's limits and the elbow's faulty region are read from there."""
    from asaf_bdi.plugins import episode
    from asaf_nao import load_config, sensor_limits
    declared = episode.robot("nao").manifest["joints"]
    cfg = load_config()
    limits = sensor_limits(cfg, "v3.2", 0.0)
    for joint, spec in declared.items():
        assert (limits[joint].lower, limits[joint].upper) == tuple(spec["range"])
        assert limits[joint].max_speed == spec["velocity"]
    s = episode.simulate("nao", "hand-push", 0).summary
    assert s["faulty_region_low_rad"] == declared["RElbowRoll"]["faulty_region"]["low"]
    assert cfg["models"]["v3.3"]["limits"]["RElbowRoll"] != declared["RElbowRoll"]["range"]
