"""The NAO robot plugin: its right arm in PyBullet, for the online hand-push scenario.

Registered through the ``asaf_bdi.robots`` entry point as ``nao``. Everything plans can
see and do is declared in ``robot.yaml``; every number the arm is built from is there too.
"""

from __future__ import annotations

if __name__ != "asaf_nao":  # e.g. robots.nao from a checkout: a second copy of the plugin
    raise ImportError(f"the NAO plugin is the package asaf_nao, not {__name__}: a second copy "
                      f"would have its own actions and simulation, and a run through one "
                      f"would stiffen nothing in the other (import asaf_nao)")

import shutil
from pathlib import Path
from typing import Optional

from asaf_bdi.asaf.special import SensorLimits
from asaf_bdi.plugins.manifest import declare, load_manifest
from asaf_bdi.plugins.registry import ActionError, ActionHandle

MANIFEST = Path(__file__).with_name("robot.yaml")
# the fields of scenario.Episode that choose the mind, not the world
MIND_FIELDS = ("scenario", "seed", "period_s", "mind", "model", "plan", "profile", "predictor",
               "cdv", "booster")
SPEECH_S_PER_CHAR = 0.07  # how long speaking takes, for the completion of nao.say


def load_config() -> dict:
    """robot.yaml's config, with the manifest's joints in it: the default model's joint
    ranges and faulty regions, and every motor's speed limit."""
    manifest = load_manifest(MANIFEST)
    cfg, declared = manifest["config"], manifest["joints"]
    model = cfg["models"][cfg["default_model"]]
    model.setdefault("limits", {j: list(spec["range"]) for j, spec in declared.items()})
    model.setdefault("faulty_regions", {j: dict(spec["faulty_region"])
                                        for j, spec in declared.items()
                                        if "faulty_region" in spec})
    for joint, spec in declared.items():
        cfg["joints"][joint].setdefault("velocity", spec["velocity"])
    return cfg


def sensing_period() -> float:
    """The robot's sensing period (robot.yaml's period_s): NAO's DCM, 10 ms."""
    return float(load_manifest(MANIFEST)["period_s"])


def sensor_limits(cfg: dict, model: str, tolerance: float) -> dict:
    """Joint -> what its sensor can report: the model's range (Table B.8), ``tolerance``
    beyond it, and the motor's speed limit."""
    return {j: SensorLimits(lo, hi, float(tolerance), cfg["joints"][j]["velocity"])
            for j, (lo, hi) in cfg["models"][model]["limits"].items()}


class NaoPlugin:
    name = "nao"
    manifest_path = MANIFEST

    def __init__(self):
        self.sim = None  # the ArmSim the actions drive; set by the scenario
        self.bodies: dict = {}  # agent name -> ArmSim, when several robots share a world
        self.walkers: dict = {}  # agent name -> walk(start time, handle) for nao.approach
        self.pending: list = []  # (due time, handle, the robot's report when it is done)
        self.link = None  # faults.LinkFault: when the robot's link fails
        self.speech_dir: Optional[Path] = None
        self.said: list = []
        self._context = None  # scenario.Context: the simulators episodes share
        # the actions of a robot reached over its middleware (naoqi.Actions), in place of
        # the simulation's while such a run is attached
        self.remote = None

    def declare(self, registry) -> None:
        declare(registry, load_manifest(self.manifest_path))

    def bind(self, registry) -> None:
        registry.bind("body.set_stiffness", self.set_stiffness)
        registry.bind("nao.set_stiffness", self.set_stiffness)
        registry.bind("nao.say", self.say)
        registry.bind("nao.approach", self.approach)

    # ---- the protocol's scenario factory (asaf_bdi/plugins/protocol.py)
    def environment(self, scenario: str, seed: int, *, period_s: float, gui: bool = False,
                    speech_dir=None, **options):
        """A seeded NAO environment; ``options``: scenario.Episode's fields for the
        world (noise_std, nao_model, joints, fault, link_fault, ...)."""
        from dataclasses import fields

        from . import scenario as sc
        takes = sorted({f.name for f in fields(sc.Episode)} - set(MIND_FIELDS))
        unknown = sorted(set(options) - set(takes))
        if unknown:
            raise ValueError(f"the nao robot takes no option {unknown[0]!r}; it takes "
                             f"{', '.join(takes)}")
        if gui:
            ctx, own = sc.Context(gui=True), True
        else:
            if self._context is None:
                self._context = sc.Context()
            ctx, own = self._context, False
        env = sc.NaoEnvironment(ctx, sc.Episode(scenario=scenario, seed=seed, **options),
                                period_s, speech_dir, own_context=own)
        return env

    def connect(self, url: str, seed: int = 0, *, period_s: float, **options):
        """The NAO at a NAOqi URL as an environment (naoqi.NaoqiEnvironment);
        ``options``: duration_s, joints, nao_model, say, until_done, gone_after_s."""
        from .naoqi import NaoqiEnvironment
        takes = ("duration_s", "joints", "nao_model", "say", "until_done", "gone_after_s")
        unknown = sorted(set(options) - set(takes))
        if unknown:
            raise ValueError(f"the nao robot over NAOqi takes no option {unknown[0]!r}; it "
                             f"takes {', '.join(takes)}")
        return NaoqiEnvironment(url, seed, period_s=period_s, **options)

    def close(self) -> None:
        """Close the simulators this process's episodes shared."""
        if self._context is not None:
            self._context.close()
            self._context = None

    # ---- calibration (asaf-bdi calibrate)
    def sweep(self, joint: str, end: str, *, speed_rad_s: float, seed: int = 0,
              nao_model: str = "v3.2"):
        """The simulated arm's ``joint`` driven slowly past the ``end`` of its range from
        the initial pose, every motor at full stiffness, read by its 12-bit encoder
        (protocol.Sweep). The sweep has no noise: ``seed`` changes nothing."""
        import math

        from asaf_bdi.plugins.simulation import calibration_sweep
        from .sim import ArmSim
        cfg = load_config()
        if joint not in cfg["models"][nao_model]["limits"]:
            raise ValueError(f"the simulated NAO arm has no joint {joint!r}")
        declared = tuple(float(v) for v in cfg["models"][nao_model]["limits"][joint])
        quantum = 2 * math.pi / 2 ** int(cfg["sensor"]["bits"])
        sim = ArmSim(cfg, nao_model)
        return calibration_sweep(sim, joint, end, declared, quantum, speed_rad_s,
                                 cfg["initial_pose"], sim.joint_index, seed)

    # ---- its own benchmarks (asaf-bdi bench NAME; bench safety is the framework's)
    bench_names = ("empathy", "faults", "naoqi")

    def bench(self, which: str, *, seconds, episodes, seed, model, booster, as_json, out,
              runner):
        if which == "empathy":
            from .empathy import bench
            return bench(runs=episodes or 50, seed=seed, as_json=as_json, model=model,
                         booster=booster, out=out, runner=runner)
        if which == "faults":
            from .bench import faults
            return faults(episodes=episodes or 20, seed=seed, as_json=as_json, model=model,
                          out=out, runner=runner)
        if which == "naoqi":
            return self._bench_naoqi(seconds, as_json, out)
        raise ValueError(f"the nao robot has no benchmark {which!r}")

    @staticmethod
    def _bench_naoqi(seconds, as_json, out):
        import json

        from . import naoqi_bench
        from .naoqi import NaoqiError
        try:
            report = naoqi_bench.bench(seconds=seconds, as_json=as_json)
        except NaoqiError as err:
            raise ValueError(str(err)) from None
        if out is not None:
            out.mkdir(parents=True, exist_ok=True)
            (out / "naoqi.json").write_text(json.dumps(report, indent=2))
            (out / "naoqi.md").write_text(naoqi_bench.table(report) + "\n")
        return report

    # ---- the scenario attaches a simulation
    def attach(self, sim, speech_dir: Optional[Path] = None, bodies: Optional[dict] = None,
               link=None) -> None:
        """The simulation the actions act on; ``bodies`` maps agent names to their arm
        when two robots share a world (the empathy scenario); ``link`` (faults.LinkFault)
        fails the actions while the robot's link is down."""
        self.sim, self.pending, self.said = sim, [], []
        self.link = link
        self.speech_dir = speech_dir
        self.bodies = bodies or {}
        self.walkers = {}

    def attach_remote(self, actions) -> None:
        """The actions of a robot over its middleware (naoqi.Actions) run in place of
        the simulation's until detached (None)."""
        self.remote = actions

    def _body(self, ctx):
        return self.bodies.get(getattr(ctx.agent, "name", None), self.sim)

    def tick(self, now: float) -> None:
        """Complete the actions whose time has come (called every physics step)."""
        if self.walkers:
            self._walk(now)
        if self.pending:
            due = [(h, report) for t, h, report in self.pending if t <= now]
            self.pending = [entry for entry in self.pending if entry[0] > now]
            for h, report in due:
                if report is not None:
                    report()  # what the robot did, read back, before the action is done
                h.succeed()

    # ---- actions
    def set_stiffness(self, ctx, names, stiffness):
        """NAOqi's setStiffnesses: a torque limit per joint. Applied at once; reported done
        after the next physics step."""
        if self.remote is not None:
            return self.remote.set_stiffness(ctx, names, stiffness)
        sim = self._body(ctx)
        if sim is None:
            raise ActionError("no NAO simulation is running")
        if not 0.0 <= stiffness <= 1.0:
            raise ActionError(f"stiffness must be from 0 to 1, not {stiffness}")
        try:
            joints = sim.joints_of(str(names))
        except ValueError as err:
            raise ActionError(str(err)) from None
        self._link_up()
        sim.set_stiffness({j: stiffness for j in joints})
        handle = ActionHandle()
        agent, chain = ctx.agent, str(names)

        def report() -> None:  # the stiffness the motors hold, as the robot reports it
            from .scenario import report_robot
            report_robot(agent, sim, chain=chain)
        self.pending.append((self.sim.time + self.sim.dt, handle, report))
        return handle

    def _link_up(self) -> None:
        """An action fails at once while the robot's link is down, as over NAOqi."""
        if self.link is not None and not self.link.link_up(self.sim.time):
            raise ActionError("the link to the NAO is down")

    def approach(self, ctx, target):
        """The Observer walks towards the scene: its base slides ``distance_m`` towards
        the Mediator over ``duration_s`` (robot.yaml, empathy.approach); done on arrival."""
        if self.remote is not None:
            return self.remote.approach(ctx, target)
        sim = self._body(ctx)
        if sim is None or self.sim is None:
            raise ActionError("no NAO simulation is running")
        walk = load_config()["empathy"]["approach"]
        self._link_up()
        handle = ActionHandle()
        self.walkers[ctx.agent.name] = (sim, self.sim.time, walk, handle)
        return handle

    def _walk(self, now: float) -> None:
        import pybullet as p
        for name, (sim, start, walk, handle) in list(self.walkers.items()):
            frac = min(1.0, (now - start) / float(walk["duration_s"]))
            pos, orn = p.getBasePositionAndOrientation(sim.body, physicsClientId=sim.client)
            base = sim.base
            heading = p.getMatrixFromQuaternion(orn)[0:9:3]  # the torso's x axis
            p.resetBasePositionAndOrientation(
                sim.body, [base[i] + heading[i] * walk["distance_m"] * frac for i in range(3)],
                orn, physicsClientId=sim.client)
            if frac >= 1.0:
                del self.walkers[name]
                handle.succeed()

    def say(self, ctx, text):
        """Print the text; write a WAV with espeak-ng when it is installed. Done when the
        words would have been spoken."""
        if self.remote is not None:
            return self.remote.say(ctx, text)
        now = self.sim.time if self.sim is not None else 0.0
        self.said.append((now, text))
        print(f"  NAO says: {text}")
        if self.speech_dir is not None and shutil.which("espeak-ng"):
            self.speech_dir.mkdir(parents=True, exist_ok=True)
            wav = self.speech_dir / f"say-{len(self.said):03d}.wav"
            # the words go on standard input: a plan's text is never read as an option
            import subprocess  # only to speak: a command's start does without it
            subprocess.run(["espeak-ng", "-w", str(wav), "--stdin"], input=text.encode("utf-8"),
                           check=False, capture_output=True)
        handle = ActionHandle()
        self.pending.append((now + SPEECH_S_PER_CHAR * len(text), handle, None))
        return handle


plugin = NaoPlugin()

