"""The Franka Emika Panda robot plugin: the arm in PyBullet, a person pushing its hand.

Registered through the ``asaf_bdi.robots`` entry point as ``panda``, and written only
against the framework's robot protocol (asaf_bdi/plugins/protocol.py, docs/plugins.md):
its manifest (``robot.yaml``), its plans (``plans/``), the binding of its one action,
and a scenario factory (``environment``) the framework's episode loop steps.
"""

from __future__ import annotations

if __name__ != "asaf_panda":  # e.g. robots.panda from a checkout: a second copy
    raise ImportError(f"the Panda plugin is the package asaf_panda, not {__name__}: a "
                      f"second copy would have its own actions and simulation (import "
                      f"asaf_panda)")

from pathlib import Path
from typing import Optional

from asaf_bdi.plugins.manifest import declare, load_manifest
from asaf_bdi.plugins.registry import ActionError, ActionHandle

MANIFEST = Path(__file__).with_name("robot.yaml")
# the options of a Panda episode (scenario.PandaEnvironment)
TAKES = ("noise_std", "joints", "push_speed_m_s", "settle_s", "rest_s", "gui", "speech_dir")


def load_config() -> dict:
    return load_manifest(MANIFEST)["config"]


class PandaPlugin:
    name = "panda"
    manifest_path = MANIFEST

    def __init__(self):
        self.env = None  # the environment whose arm the actions drive; set by attach
        self.pending: list = []  # (due time, handle, the robot's report when it is done)
        self._sims: dict = {}  # the simulators this process's episodes share

    def declare(self, registry) -> None:
        declare(registry, load_manifest(self.manifest_path))

    def bind(self, registry) -> None:
        registry.bind("body.set_stiffness", self.set_stiffness)

    # ---- the protocol's scenario factory
    def environment(self, scenario: str, seed: int, *, period_s: float, **options):
        """A seeded Panda environment; ``options``: the world's (TAKES)."""
        from .scenario import PandaEnvironment
        unknown = sorted(set(options) - set(TAKES))
        if unknown:
            raise ValueError(f"the panda robot takes no option {unknown[0]!r}; it takes "
                             f"{', '.join(TAKES)}")
        return PandaEnvironment(self, scenario, seed, period_s, **options)

    def sim(self, gui: bool = False):
        """This process's shared simulator (reset between episodes), or with ``gui`` a
        window of its own that its episode closes."""
        from .sim import PandaSim
        if gui:
            return PandaSim(load_config(), gui=True)
        if "headless" not in self._sims:
            self._sims["headless"] = PandaSim(load_config())
        return self._sims["headless"]

    def close(self) -> None:
        for sim in self._sims.values():
            sim.close()
        self._sims.clear()

    # ---- calibration (asaf-bdi calibrate)
    def sweep(self, joint: str, end: str, *, speed_rad_s: float, seed: int = 0):
        """The simulated arm's ``joint`` driven slowly past the ``end`` of its URDF range
        from the ready pose, every motor at full stiffness, read by its encoder
        (protocol.Sweep). No noise: ``seed`` changes nothing."""
        from asaf_bdi.plugins.simulation import calibration_sweep
        from .sim import PandaSim, urdf_limits
        cfg = load_config()
        limits = urdf_limits()
        if joint not in limits:
            raise ValueError(f"the simulated Panda has no joint {joint!r}")
        declared = tuple(float(v) for v in limits[joint][:2])
        sim = PandaSim(cfg)
        return calibration_sweep(sim, joint, end, declared, float(cfg["sensor"]["quantum_rad"]),
                                 speed_rad_s, cfg["initial_pose"], sim.joints, seed)

    # ---- what the environment attaches
    def attach(self, env) -> None:
        self.env, self.pending = env, []

    def tick(self, now: float) -> None:
        """Complete the actions whose time has come (called every physics step)."""
        if self.pending:
            due = [(h, report) for t, h, report in self.pending if t <= now]
            self.pending = [entry for entry in self.pending if entry[0] > now]
            for h, report in due:
                report()  # what the robot did, read back, before the action is done
                h.succeed()

    # ---- the action
    def set_stiffness(self, ctx, names, stiffness):
        """A torque limit per joint, applied at once; reported done, with the stiffness
        the motors hold read back, after the next physics step."""
        env: Optional[object] = self.env
        if env is None:
            raise ActionError("no Panda simulation is running")
        if not 0.0 <= stiffness <= 1.0:
            raise ActionError(f"stiffness must be from 0 to 1, not {stiffness}")
        sim = env.sim
        try:
            joints = sim.joints_of(str(names))
        except ValueError as err:
            raise ActionError(str(err)) from None
        sim.set_stiffness({j: stiffness for j in joints})
        handle = ActionHandle()
        agent, chain = ctx.agent, str(names)
        self.pending.append((sim.time + sim.dt, handle,
                             lambda: env.report_stiffness(agent, chain)))
        return handle


plugin = PandaPlugin()
