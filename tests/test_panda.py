"""The Franka Panda plugin (robots/panda/): written only against the robot protocol, run by
the framework's one episode loop through run, bench safety, sweep and the API."""

from __future__ import annotations

import json

import pytest

pytest.importorskip("pybullet")

from asaf_bdi.plugins import episode  # noqa: E402
from conftest import cli, write  # noqa: E402


def test_the_faulty_regions_come_from_the_urdf_limits():
    from asaf_panda import load_config
    from asaf_panda.scenario import faulty_regions
    from asaf_panda.sim import urdf_limits
    limits = urdf_limits()
    assert limits["panda_joint4"][:2] == (-3.1416, 0.0)  # pybullet_data's panda.urdf
    regions = faulty_regions(load_config())
    elbow = regions["panda_joint4"]
    assert elbow.positive is None  # a region is a distance from 0 rad: none at the 0 stop
    assert (elbow.negative.low, elbow.negative.medium, elbow.negative.high) == \
        pytest.approx((3.0718, 3.1416, 3.2416))
    shoulder = regions["panda_joint2"]
    assert shoulder.positive == shoulder.negative
    assert shoulder.positive.medium == pytest.approx(1.8326)
    with pytest.raises(ValueError, match="not far enough from 0 rad"):
        faulty_regions({"faulty_regions": {"panda_joint4": {
            "side": "positive", "inside_rad": 0.07, "beyond_rad": 0.1}}}, limits)


def test_the_manifest_declares_the_urdfs_joints_and_the_derived_regions():
    from asaf_bdi.plugins.manifest import faulty_region
    from asaf_panda import load_config
    from asaf_panda.scenario import faulty_regions
    from asaf_panda.sim import urdf_limits
    manifest = episode.robot("panda").manifest
    limits = urdf_limits()
    assert set(manifest["joints"]) == set(limits)
    for joint, (lower, upper, _effort, velocity) in limits.items():
        declared = manifest["joints"][joint]
        assert declared["range"] == [lower, upper] and declared["velocity"] == velocity
    derived = faulty_regions(load_config())
    assert {j for j, spec in manifest["joints"].items() if "faulty_region" in spec} == \
        set(derived)
    for joint, region in derived.items():
        mine = faulty_region(manifest, joint)
        for side in ("positive", "negative"):
            a, b = getattr(region, side), getattr(mine, side)
            assert (a is None) == (b is None)
            if a is not None:
                assert (b.low, b.medium, b.high) == pytest.approx((a.low, a.medium, a.high))


@pytest.mark.parametrize("period", [0.001, 0.01])
@pytest.mark.parametrize("model", ["spd", "pain_matrix"])
def test_the_mind_protects_the_panda_and_the_control_shows_what_it_protects(period, model):
    control = episode.simulate("panda", "hand-push", 1, mind=False, period_s=period)
    assert control.summary["entered_faulty_region"]
    run = episode.simulate("panda", "hand-push", 1, model=model, period_s=period,
                           noise_std=0.002)
    s = run.summary
    assert s["robot"] == "panda" and s["joint"] == "panda_joint4" and s["sampling_s"] == period
    assert s["stiffened_s"] is not None and s["stop_s"] <= s["stiffened_s"]
    assert s["first_warning_s"] is not None and s["first_warning_s"] < s["stop_s"]
    assert not s["entered_faulty_region"] and s["faulty_region_side"] == "negative"
    assert s["peak_elbow_rad"] > s["faulty_region_low_rad"]  # it folded, and stopped short
    assert control.summary["faulty_region_entry_s"] > s["stiffened_s"]
    assert s["special_readings"] == 0 and s["unhandled_failures"] == 0 and s["alerts"] <= 2


def test_a_benign_push_and_a_rest_are_let_be():
    benign = episode.simulate("panda", "benign-push", 0, noise_std=0.002).summary
    assert benign["stop_s"] is None and not benign["entered_faulty_region"]
    assert benign["push"]["target_rad"] is not None
    rest = episode.simulate("panda", "rest", 0, noise_std=0.002).summary
    assert rest["first_warning_s"] is None and rest["stop_s"] is None and rest["alerts"] == 0
    assert rest["push"] is None


def test_an_episode_is_reproducible_from_its_seed():
    import asaf_bdi
    a = asaf_bdi.simulate("hand-push", 3, robot="panda", noise_std=0.002, period_s=0.01)
    b = asaf_bdi.simulate("hand-push", 3, robot="panda", noise_std=0.002, period_s=0.01)
    assert a.records == b.records and a.angles == b.angles
    c = asaf_bdi.simulate("hand-push", 4, robot="panda", noise_std=0.002, period_s=0.01)
    assert c.angles != a.angles


def test_run_robot_panda_on_the_command_line(tmp_path, capsys):
    code, out, err = cli(capsys, "run", "--robot", "panda", "--seed", "2", "--no-db",
                         "--out", tmp_path)
    assert code == 0, err
    head = out.splitlines()[0]
    assert head.startswith("asaf-bdi run: hand-push on Franka Panda, profile protective (")
    assert head.endswith("protective_spd.plan), model spd, predictor asaf, seed 2, "
                         "sampling 0.001 s")
    assert "stayed out of the faulty region" in out and "ENTERED" not in out
    report = tmp_path / "hand-push-seed2"
    assert (report / "panda_joint4.png").exists() and (report / "summary.json").exists()
    code, out, _ = cli(capsys, "run", "--robot", "panda", "--seed", "2", "--no-db", "--json",
                       "--model", "pain-matrix", "--period", "0.01", "--out", tmp_path)
    summary = json.loads(out.splitlines()[-1])
    assert code == 0 and summary["robot"] == "panda" and summary["model"] == "pain_matrix"
    assert summary["entered_faulty_region"] is False and "nao_model" not in summary


def test_the_panda_refuses_what_is_the_naos(tmp_path, capsys):
    code, _, err = cli(capsys, "run", "--robot", "panda", "--nao-model", "v3.3", "--no-db",
                       "--out", tmp_path)
    assert code == 1 and "the panda robot takes no option 'nao_model'; it takes noise_std" in err
    code, _, err = cli(capsys, "run", "--robot", "panda", "--scenario", "empathy", "--no-db")
    assert code == 1 and "the empathy scenario is the nao robot's: it needs --robot nao" in err
    code, _, err = cli(capsys, "run", "--robot", "panda", "--scenario", "wave", "--no-db")
    assert code == 1 and "unknown scenario 'wave' for the panda robot" in err
    code, _, err = cli(capsys, "run", "--robot", "panda", "--joints", "panda_joint7",
                       "--no-db")
    assert code == 1 and "not 'panda_joint7'" in err


def test_the_stiffening_action_refuses_and_reports(tmp_path):
    from asaf_panda import plugin
    from asaf_bdi.plugins.registry import ActionError

    class Ctx:
        agent = None
    with pytest.raises(ActionError, match="no Panda simulation is running"):
        plugin.set_stiffness(Ctx, "panda_arm", 1.0)
    env = plugin.environment("rest", 0, period_s=0.01)
    env.reset()
    plugin.attach(env)
    try:
        with pytest.raises(ActionError, match="from 0 to 1"):
            plugin.set_stiffness(Ctx, "panda_arm", 1.5)
        with pytest.raises(ActionError, match="no joint or chain 'RArm'"):
            plugin.set_stiffness(Ctx, "RArm", 1.0)
    finally:
        plugin.attach(None)


def test_bench_safety_and_a_sweep_run_the_panda(tmp_path, capsys):
    code, out, err = cli(capsys, "bench", "safety", "--robot", "panda", "--episodes", "2",
                         "--profile", "protective", "--period", "0.01", "--margins", "none",
                         "--json", "--out", tmp_path / "bench")
    assert code == 0, err
    rows = [json.loads(line) for line in out.splitlines() if line.startswith("{")]
    assert [r["mind"] for r in rows] == [False, True, True]
    assert all(r["entered"] == 0 and r["false_alarms"] == 0 for r in rows[1:])
    saved = json.loads((tmp_path / "bench" / "safety.json").read_text())
    assert saved["robot"] == "panda" and saved["samplings_s"] == [0.01]
    config = write(tmp_path, "panda.yaml", "name: panda-pushes\nrobot: panda\nepisodes: 1\n"
                   "scenarios: [hand-push, rest]\ngrid:\n  period_s: [0.01]\n")
    code, out, err = cli(capsys, "sweep", config, "--db", tmp_path / "s.sqlite", "--out",
                         tmp_path / "sweep", "--json")
    assert code == 0, err
    rows = [json.loads(line) for line in out.splitlines()]
    assert len(rows) == 1
    bad = write(tmp_path, "bad.yaml", "name: x\nrobot: panda\nscenarios: [wave]\n")
    code, _, err = cli(capsys, "sweep", bad, "--db", tmp_path / "s.sqlite")
    assert code == 1 and "bad.yaml:3:" in err and "unknown scenario 'wave' for the panda" in err


def test_the_pandas_plans_check_clean(capsys):
    from pathlib import Path
    plans = sorted((Path(__file__).resolve().parents[1] / "robots" / "panda" / "plans")
                   .glob("*.plan"))
    assert len(plans) == 7
    code, out, _ = cli(capsys, "check", "--robot", "panda", *[p for p in plans
                                                                if "protective" in p.name
                                                                or p.name in ("spd.plan",
                                                                              "pain_matrix.plan")])
    assert code == 0 and out.startswith("ok:")
