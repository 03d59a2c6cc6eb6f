"""Plugins: manifests, discovery through entry points, the replay sensor."""

from __future__ import annotations

import math

import pytest

from asaf_bdi.core.agent import Agent
from asaf_bdi.plugins import discovery, replay
from asaf_bdi.plugins.manifest import ManifestError, declare, load_manifest
from asaf_bdi.plugins.registry import Registry
from asaf_bdi.program import load_string


def write(tmp_path, text, name="robot.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return p


@pytest.mark.parametrize("text, where, needle", [
    ("robot: x\nactions:\n  - name: y.move\n    doc: d\n", "3:11", "must be named x.<action>"),
    ("robot: x\nactions:\n  - name: x.move\n    params: [{name: a, type: vector}]\n    doc: d\n",
     "4:14", "an action parameter is"),
    ("robot: x\nsensors:\n  - name: cam\n    percepts: [image]\n", "4:16", "no percept declares"),
    ("robot: x\nwheels: 4\n", "2:1", "unknown key 'wheels'"),
    ("robot: x\nactions:\n  - name: x.say\n    params: [{name: t, type: string, range: [0, 1]}]"
     "\n    doc: d\n", "4:45", "range is [least, greatest]"),
    ("robot: x\nactions:\n  - name: x.move\n    params: [{name: v, type: number, range: [1, 0]}]"
     "\n    doc: d\n", "4:45", "least first"),
    ("robot: x\njoints:\n  j1: {range: [1.0, -1.0]}\n", "3:15", "least first"),
    ("robot: x\njoints:\n  j1: {range: [-1, 1], velocity: 0}\n", "3:34", "above 0"),
    ("robot: x\njoints:\n  j1: {range: [-1, 1], faulty_region: {side: up, low: 1, medium: 2, "
     "high: 3}}\n", "3:46", "side is one of positive, negative, both"),
    ("robot: x\njoints:\n  j1: {range: [-1, 1], faulty_region: {side: both, low: 2, medium: 1, "
     "high: 3}}\n", "3:39", "low <= medium <= high"),
    ("robot: [x\n", "2:1", "not valid YAML"),
])
def test_manifest_errors_are_located(tmp_path, text, where, needle):
    with pytest.raises(ManifestError) as err:
        load_manifest(write(tmp_path, text))
    assert f"robot.yaml:{where}:" in str(err.value) and needle in str(err.value)


def test_manifest_declares_percepts_sensors_and_actions(tmp_path):
    m = load_manifest(write(tmp_path, """
robot: arm
percepts:
  - {name: angle, params: [joint, value], key: 1, doc: a joint angle}
sensors:
  - {name: encoder, percepts: [angle]}
actions:
  - name: arm.stiffen
    params: [{name: chain, type: text}, {name: level, type: number}]
    doc: Stiffen a chain.
"""))
    reg = Registry()
    declare(reg, m)
    assert reg.actions["arm.stiffen"].signature() == "arm.stiffen(chain: text, level: number)"
    assert reg.percepts[("angle", 2)].key == 1 and "arm.encoder" in reg.sensors
    assert reg.unbound_actions() == ["arm.stiffen"]


class _FakeEntryPoint:
    def __init__(self, name, obj):
        self.name, self.value, self._obj = name, f"thirdparty:{name}", obj

    def load(self):
        return self._obj


def test_a_third_party_robot_registers_through_its_entry_point(tmp_path, monkeypatch):
    manifest = write(tmp_path, "robot: gripper\nactions:\n  - name: gripper.close\n"
                               "    doc: Close the fingers.\n")
    closed = []

    class Gripper:
        name = "gripper"
        manifest_path = manifest

        def declare(self, registry):
            declare(registry, load_manifest(self.manifest_path))

        def bind(self, registry):
            registry.bind("gripper.close", lambda ctx: closed.append(ctx.intention))

    real = discovery.entry_points
    monkeypatch.setattr(discovery, "entry_points", lambda group: list(real(group=group)) +
                        [_FakeEntryPoint("gripper", Gripper())])
    assert {"replay", "gripper"} <= set(discovery.discover())
    reg = discovery.build_registry(["gripper"])
    prog = load_string("goal g; on +last_alert(L, T) => g; plan g { gripper.close(); }\n"
                       "goal say; on +mind_state(S) => say; plan say { mind.alert(hi, \"hi\"); }",
                       reg).raise_on_errors()
    agent = Agent(prog, reg)
    agent.run_until_idle()
    assert closed == [2]


def test_unknown_robot_is_a_clear_error():
    with pytest.raises(discovery.PluginError, match="no robot plugin named 'nao9'"):
        discovery.build_registry(["nao9"])


def test_replay_reads_the_shipped_trial():
    rs = replay.load_readings(replay.default_data())
    assert [r.seq for r in rs] == list(range(1, 9))
    assert rs[0].value == pytest.approx(0.22247) and rs[-1].time == pytest.approx(44.37)


def test_replay_fills_empty_times_and_marks_impossible_readings_special(tmp_path):
    f = write(tmp_path, "trial,seq,time_s,value_rad,joint\nt1,1,,0.1,RElbowRoll\n"
                        "t1,2,,nan,RElbowRoll\nt1,4,,,RElbowRoll\nt2,1,5,0.3,RElbowRoll\n", "r.csv")
    with pytest.raises(replay.ReplayError, match="holds 2 trials"):
        replay.load_readings(f)
    rs = replay.load_readings(f, trial="t1")
    assert [round(r.time, 2) for r in rs] == [0.0, 0.52, 1.56]
    assert [r.special for r in rs] == [False, True, True] and math.isnan(rs[2].value)
    assert rs[0].joint == "RElbowRoll"


def test_special_readings_become_special_beliefs(tmp_path):
    reg = discovery.build_registry(["replay"])
    prog = load_string("goal seen(V); on +special joint(N, V, T) => seen(V);\n"
                       "plan seen(V) { mind.alert(sensor, \"sensor fault\"); }", reg)
    agent = Agent(prog.raise_on_errors(), reg)
    f = write(tmp_path, "seq,time_s,value_rad\n1,0,0.1\n2,0.5,\n", "s.csv")
    replay.feed(agent, replay.load_readings(f))
    assert [o["text"] for o in agent.outputs] == ["sensor fault"]
    assert agent.believes("joint", ("RElbowRoll", 0.1, 0.0))  # a CSV naming no joint


def _plugin_packages():
    """(installed name, folder) of every robot plugin shipped in robots/."""
    import importlib
    from pathlib import Path
    root = Path(__file__).resolve().parents[1] / "robots"
    found = []
    for ep in discovery.entry_points(group=discovery.GROUP):
        module = ep.value.split(":")[0]
        if module.startswith("asaf_bdi"):
            continue
        spec = importlib.util.find_spec(module)
        folder = Path(spec.origin).parent
        if folder.parent == root:
            found.append((module, folder))
    return found


def test_every_shipped_robot_plugin_is_found():
    from pathlib import Path
    root = Path(__file__).resolve().parents[1] / "robots"
    shipped = {p.name for p in root.iterdir() if (p / "__init__.py").exists()}
    assert {folder.name for _, folder in _plugin_packages()} == shipped and "nao" in shipped


@pytest.mark.parametrize("module, folder", _plugin_packages(), ids=lambda v: str(v))
def test_a_plugin_module_loads_under_one_name_only(module, folder):
    """A second copy of a plugin (robots.nao beside asaf_nao) has its own module-level
    plugin and simulation: bound actions in one would act on nothing in the other."""
    import subprocess
    import sys
    repo = folder.parents[1]
    other = f"{folder.parent.name}.{folder.name}"
    code = (f"import sys; sys.path.insert(0, {str(repo)!r})\n"
            f"import {module}\n"
            f"try:\n    import {other}\nexcept ImportError as e:\n    print('refused:', e)\n"
            f"else:\n    print('loaded twice')\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith("refused:") and module in out.stdout, out.stdout


def _broken_plugin_env(tmp_path):
    """An environment in which a third party's robot plugin is installed whose import
    raises: a distribution's metadata naming an entry point, and the module it names."""
    import os
    site = tmp_path / "site"
    (site / "brokenbot-1.0.dist-info").mkdir(parents=True)
    (site / "brokenbot-1.0.dist-info" / "METADATA").write_text(
        "Metadata-Version: 2.1\nName: brokenbot\nVersion: 1.0\n")
    (site / "brokenbot-1.0.dist-info" / "entry_points.txt").write_text(
        f"[{discovery.GROUP}]\nbrokenbot = brokenbot:plugin\n")
    (site / "brokenbot.py").write_text("raise RuntimeError('the arm driver is missing')\n")
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(site)] + [p for p in
                                         [env.get("PYTHONPATH")] if p])
    return env


def _asaf(env, *argv):
    import subprocess
    import sys
    return subprocess.run([sys.executable, "-m", "asaf_bdi", *map(str, argv)], env=env,
                          capture_output=True, text=True, timeout=300)


def test_a_plugin_whose_import_raises_stops_only_what_needs_it(tmp_path):
    from pathlib import Path
    env = _broken_plugin_env(tmp_path)
    plan = Path(__file__).resolve().parents[1] / "plans" / "examples" / "elbow_guard.plan"
    named = "robot plugin 'brokenbot' (brokenbot:plugin) failed to load: RuntimeError: " \
            "the arm driver is missing"
    only_replay = _asaf(env, "check", "--robot", "replay", plan)
    assert only_replay.returncode == 0 and only_replay.stdout.startswith("ok:"), only_replay
    assert "brokenbot" not in only_replay.stderr
    every = _asaf(env, "check", plan)  # every installed robot: the broken one is left out
    assert every.returncode == 0 and every.stdout.startswith("ok:"), every
    assert [line for line in every.stderr.splitlines() if "brokenbot" in line] == \
        [f"asaf-bdi: {named}; skipped"]
    asked = _asaf(env, "check", "--robot", "brokenbot", plan)
    assert asked.returncode != 0 and named in asked.stderr and "Traceback" not in asked.stderr


def test_an_action_two_robots_bind_fails_naming_both():
    from asaf_bdi.plugins.registry import ActionError
    reg = discovery.build_registry(["nao", "panda"])
    with pytest.raises(ActionError, match="body.set_stiffness is provided by both the nao "
                                          "and the panda robot"):
        reg.impls["body.set_stiffness"](None, "RArm", 1.0)
    assert reg.impls["nao.say"].__self__.name == "nao"  # one robot's own stays its own


RANGED = """
robot: arm
joints:
  elbow: {range: [-0.5, 2.0], velocity: 3.0,
          faulty_region: {side: positive, low: 1.9, medium: 2.0, high: 2.1}}
actions:
  - name: arm.stiffen
    params: [{name: chain, type: text}, {name: level, type: number, range: [0, 1]}]
    doc: Stiffen a chain.
"""


def _ranged(tmp_path):
    called = []
    reg = Registry()
    declare(reg, load_manifest(write(tmp_path, RANGED)))
    reg.bind("arm.stiffen", lambda ctx, chain, level: called.append(level))
    reg.declare_percept("poke", ("value",), "a number to stiffen with", "arm")
    return reg, called


def test_a_manifest_declares_joints_and_argument_ranges(tmp_path):
    from asaf_bdi.plugins.manifest import faulty_region, joints
    m = load_manifest(write(tmp_path, RANGED))
    assert joints(m)["elbow"]["range"] == [-0.5, 2.0]
    region = faulty_region(m, "elbow")
    assert region.positive.low == 1.9 and region.negative is None
    assert faulty_region(m, "wrist") is None
    reg, _ = _ranged(tmp_path)
    assert reg.actions["arm.stiffen"].signature() == "arm.stiffen(chain: text, level: number 0..1)"


def test_a_constant_argument_out_of_its_range_is_a_located_check_error(tmp_path):
    reg, _ = _ranged(tmp_path)
    prog = load_string("goal g;\non +poke(V) => g;\nplan g {\n"
                       "        arm.stiffen(\"arm\", 1.5);\n}\n", reg)
    [d] = [d for d in prog.diagnostics if d.severity == "error"]
    assert (d.line, d.column) == (4, 28) and "argument level of arm.stiffen must be from 0 to 1, " \
        "not 1.5" in d.message


def test_an_argument_out_of_its_range_fails_the_action_before_the_robot_is_called(tmp_path):
    reg, called = _ranged(tmp_path)
    prog = load_string("goal g(V);\non +poke(V) => g(V);\n"
                       "plan g(V) { arm.stiffen(\"arm\", V); }\n", reg).raise_on_errors()
    agent = Agent(prog, reg)
    agent.push_percept("poke", (2.5,))
    agent.run_until_idle()
    agent.push_percept("poke", (0.5,))
    agent.run_until_idle()
    assert called == [0.5]  # 2.5 never reached the robot
    [failure] = list(agent.unhandled_failures)
    assert "argument level must be from 0 to 1, got 2.5" in failure["message"]


def test_an_episode_refuses_a_joint_its_robot_does_not_declare():
    pytest.importorskip("pybullet")
    from asaf_bdi.plugins import episode
    nao = episode.robot("nao")
    assert set(nao.manifest["joints"]) == {"RShoulderPitch", "RShoulderRoll", "RElbowYaw",
                                            "RElbowRoll", "RWristYaw"}

    class Stray(episode.protocol.Environment):
        joints = ("RElbowRoll", "LElbowRoll")

        def close(self):
            pass
        describe = configure = reset = attach = detach = step = progress = summary = None
    with pytest.raises(ValueError, match="declares no joint 'LElbowRoll'"):
        nao._declared(Stray())


def test_the_loop_takes_a_steps_readings_one_at_a_time_and_none_after_stop_now():
    """A step may give an iterator (protocol.Environment.step): each reading is
    perceived before the next is taken, so a replay that halts on Stop Now takes not one
    reading more from its source; without halting it gives them all."""
    from asaf_bdi.plugins import episode
    from asaf_bdi.plugins import replay_episode as rep
    src = rep.resolve("offline-push-1", None)  # Stop Now at the 8th of 20 readings
    taken: list = []  # (seq taken, records made by then)
    seen: list = []

    class Watched(list):
        def __iter__(self):
            for r in list.__iter__(self):
                taken.append((r.seq, len(seen)))
                yield r

    robot = episode.robot("replay")
    for halt in (True, False):
        env = rep.ReplayEnvironment(rep.Source(src.name, Watched(src.readings), src.trial),
                                    halt=halt)
        taken.clear(), seen.clear()  # the environment read its source once as it was made
        mind = episode.Mind(profile="thesis", name="robot-mind",
                            cdv=src.trial["initial_cdv"])
        out = episode.run(robot, env, mind, on_record=seen.append)
        assert [n for _, n in taken] == list(range(len(taken)))  # one made, one taken
        assert [r["seq"] for r in seen] == [s for s, _ in taken]
        assert out.summary["readings"] == len(taken)
        stop = out.summary["stop_seq"]
        assert stop is not None and seen[-1 if halt else 0]["seq"] <= stop
        if halt:
            assert taken[-1][0] == stop and len(taken) < len(src.readings)
        else:
            assert len(taken) == len(src.readings)


def _hook_env(tmp_path):
    """A third party's package announcing a subcommand (``hello``), a broken one
    (``oops``) and a broken scenario of `run` (``dance``); importing it leaves a mark."""
    import os
    site = tmp_path / "site"
    info = site / "hellobot-1.0.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: hellobot\nVersion: 1.0\n")
    (info / "entry_points.txt").write_text(
        f"[{discovery.COMMANDS_GROUP}]\nhello = hellobot:hello\noops = brokencmd:oops\n"
        f"[{discovery.SCENARIOS_GROUP}]\ndance = brokencmd:dance\n")
    mark = tmp_path / "imported"
    (site / "hellobot.py").write_text(
        f"open({str(mark)!r}, 'a').write('hellobot\\n')\n"
        "class Hello:\n"
        "    help = 'say hello'\n"
        "    def add(self, sub):\n"
        "        p = sub.add_parser('hello', help=self.help)\n"
        "        p.add_argument('--to', default='world')\n"
        "        p.set_defaults(func=lambda args: print(f'hello, {args.to}') or 0)\n"
        "hello = Hello()\n")
    (site / "brokencmd.py").write_text("raise RuntimeError('no such driver')\n")
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(site)] + [p for p in
                                         [env.get("PYTHONPATH")] if p])
    return env, mark


def test_a_plugin_adds_its_own_subcommand_imported_only_when_asked_for(tmp_path):
    from pathlib import Path
    env, mark = _hook_env(tmp_path)
    plan = Path(__file__).resolve().parents[1] / "plans" / "examples" / "elbow_guard.plan"
    listed = _asaf(env, "--help")
    assert listed.returncode == 0 and "hello" in listed.stdout and "oops" in listed.stdout
    checked = _asaf(env, "check", "--robot", "replay", plan)
    assert checked.returncode == 0 and checked.stderr == "" and not mark.exists()
    said = _asaf(env, "hello", "--to", "Panda")
    assert said.returncode == 0 and said.stdout == "hello, Panda\n"
    assert mark.read_text() == "hellobot\n"
    broken = _asaf(env, "oops")
    assert broken.returncode == 1 and "Traceback" not in broken.stderr
    assert "the command 'oops' of a robot plugin (brokencmd:oops) failed to load: " \
        "RuntimeError: no such driver" in broken.stderr


def test_a_broken_scenario_of_run_is_said_once_and_the_others_run(tmp_path):
    env, _ = _hook_env(tmp_path)
    out = _asaf(env, "run", "--scenario", "rest", "--no-db", "--json", "--out", tmp_path)
    assert out.returncode == 0, out.stderr
    assert [line for line in out.stderr.splitlines() if "dance" in line] == [
        "asaf-bdi: the scenario 'dance' of a robot plugin (brokencmd:dance) failed to load: "
        "RuntimeError: no such driver; skipped"]
    asked = _asaf(env, "run", "--scenario", "dance", "--no-db", "--out", tmp_path)
    assert asked.returncode == 1 and "Traceback" not in asked.stderr
