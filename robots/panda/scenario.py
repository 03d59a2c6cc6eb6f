"""The Panda's scenarios (protocol.Environment): a person pushes its hand so that the
elbow folds towards its faulty region (``hand-push``), folds it a little way and stops
well short of it (``benign-push``), or leaves the arm alone (``rest``)."""

from __future__ import annotations

import math
import random
from dataclasses import asdict
from typing import Optional

from asaf_bdi.asaf.regions import FaultyRegion, Thresholds
from asaf_bdi.asaf.special import SensorLimits
from asaf_bdi.core.values import Atom
from asaf_bdi.plugins.series import Series
from asaf_bdi.plugins import protocol
from asaf_bdi.plugins.simulation import Encoder, Push

from . import load_config
from .sim import Person, urdf_limits

SCENARIOS = ("hand-push", "benign-push", "rest")
MIN_PERIOD_S, MAX_PERIOD_S = 0.001, 10.0
CHAIN = "panda_arm"  # the chain whose stiffness the robot reports
STIFF = 0.9  # a stiffness command at least this high on the arm holds it


def faulty_regions(cfg: dict, limits: Optional[dict] = None) -> dict:
    """Joint -> FaultyRegion, derived from the URDF's limits: on each side the region
    names, medium is the stop, low ``inside_rad`` inside it, high ``beyond_rad`` past it."""
    limits = limits or urdf_limits()
    out = {}
    for joint, spec in cfg["faulty_regions"].items():
        lower, upper = limits[joint][:2]
        inside, beyond = float(spec["inside_rad"]), float(spec["beyond_rad"])
        sides = {}
        for side, stop in (("positive", upper), ("negative", lower)):
            if spec["side"] in (side, "both"):
                if (stop > 0) != (side == "positive") or abs(stop) <= inside:
                    raise ValueError(f"{joint}: its {side} stop, {stop:g} rad, is not far "
                                     f"enough from 0 rad for a faulty region on that side")
                sides[side] = Thresholds(abs(stop) - inside, abs(stop), abs(stop) + beyond)
        out[joint] = FaultyRegion(joint, sides.get("positive"), sides.get("negative"))
    return out


class PandaEnvironment(protocol.Environment):
    """One episode of a Panda scenario. Options: ``noise_std`` (rad), ``joints`` (the
    monitored joints, the elbow first), ``push_speed_m_s``, ``settle_s`` (how long a
    push goes on after the person lets go), ``rest_s`` (how long a rest lasts), ``gui``
    and ``speech_dir`` (unused: the Panda has no speaker; the mind's alerts are in its
    records)."""

    robot = "panda"
    stiffening = {"body.set_stiffness": STIFF}

    def __init__(self, plugin, scenario: str, seed: int, period_s: float, *,
                 noise_std: Optional[float] = None, joints: Optional[tuple] = None,
                 push_speed_m_s: Optional[float] = None, settle_s: float = 0.5,
                 rest_s: float = 3.0, gui: bool = False, speech_dir=None):
        cfg = self.cfg = load_config()
        if scenario not in SCENARIOS:
            raise ValueError(f"unknown scenario {scenario!r}; choose {', '.join(SCENARIOS)}")
        self.plugin, self.scenario, self.seed = plugin, scenario, int(seed)
        self.source = f"panda:{scenario}"
        self.joint = cfg["elbow"]
        self.regions = faulty_regions(cfg)
        joints = tuple(joints) if joints else (self.joint,)
        for j in joints:
            if j not in self.regions:
                raise ValueError(f"the Panda's mind can monitor {', '.join(self.regions)} "
                                 f"(the joints with a faulty region), not {j!r}")
        if self.joint not in joints:
            raise ValueError(f"--joints must include {self.joint}: the person's push folds it")
        if len(set(joints)) != len(joints):
            raise ValueError("--joints names a joint twice")
        self.joints = (self.joint,) + tuple(j for j in joints if j != self.joint)
        period = float(period_s)
        if not (MIN_PERIOD_S <= period <= MAX_PERIOD_S):
            raise ValueError(f"the sensing period must be from {MIN_PERIOD_S:g} to "
                             f"{MAX_PERIOD_S:g} s, not {period:g}")
        noise = float(noise_std if noise_std is not None else cfg["sensor"]["noise_std"])
        if not (noise >= 0 and math.isfinite(noise)):
            raise ValueError(f"the sensor noise must be a number of radians of 0 or more, "
                             f"not {noise:g}")
        if push_speed_m_s is not None and not push_speed_m_s > 0:
            raise ValueError(f"the push's speed must be more than 0 m/s, not {push_speed_m_s}")
        for name, v in (("settle_s", settle_s), ("rest_s", rest_s)):
            if not (v >= 0 and math.isfinite(v)):
                raise ValueError(f"{name} must be a number of seconds of 0 or more, not {v}")
        self.period_s, self.noise_std = period, noise
        self.push_speed = push_speed_m_s
        self.settle_s, self.rest_s = float(settle_s), float(rest_s)
        self.gui = gui
        self.sim = None
        self.agent = None

    def describe(self) -> dict:
        return {"robot": "Franka Panda"}

    def configure(self, config, mind=None) -> None:
        cfg = self.cfg
        for joint, region in self.regions.items():
            config.regions[joint] = region
        tol = float(cfg["sensor"]["range_tolerance"])
        fast = 1.0 + float(cfg["sensor"]["speed_tolerance"])
        config.limits = {j: SensorLimits(lo, hi, tol, vel * fast)
                         for j, (lo, hi, _, vel) in urdf_limits().items()
                         if j in cfg["chains"][CHAIN]}
        config.eps = max(config.eps, float(cfg["sensor"]["similarity_sigmas"]) * self.noise_std)

    def reset(self) -> None:
        cfg = self.cfg
        rng = random.Random(f"push-{self.seed}")
        self.push = None
        if self.scenario != "rest":
            self.push = Push.draw(cfg["human"], rng)
            if self.push_speed is not None:
                self.push.speed_m_s = float(self.push_speed)
            if self.scenario == "benign-push":
                lo, hi = cfg["human"]["benign"]["target_rad"]
                self.push.target_rad = rng.uniform(lo, hi)
        if self.sim is None:
            self.sim = self.plugin.sim(gui=self.gui)
        sim = self.sim
        sim.reset(cfg["initial_pose"], cfg["collaborative_stiffness"])
        self.person = Person(self.push, cfg["human"], rng, sim.angle(self.joint))
        s = cfg["sensor"]
        self.encoders = {j: Encoder(sim, j, float(s["quantum_rad"]), self.noise_std,
                                    random.Random(f"sensor-{j}-{self.seed}"))
                         for j in self.joints}
        region = self.regions[self.joint]
        self.side = "negative" if region.negative is not None else "positive"
        th = region.negative if self.side == "negative" else region.positive
        self.entry_threshold = -th.low if self.side == "negative" else th.low
        self.window = float(s["moving_window_s"])
        self.moving_speed, self.moving_rad = float(s["moving_speed"]), float(s["moving_rad"])
        push = self.push
        self.horizon = (push.onset_s + push.duration_s + self.person.release + self.settle_s
                        if push else self.rest_s)
        self.angles, self.path = Series(), Series()  # for the plots (series.py)
        # a run without the mind that is stored keeps every (time, reading) for its trial
        self.recorded: Optional[list] = [] if self.keep_readings else None
        self.history: dict = {j: [] for j in self.joints}  # (time, true angle) a sample
        self.peak, self.entry_s = (math.inf if self.side == "negative" else -math.inf), None
        self.next_sample, self.seq = 0.0, 0

    def attach(self, agent) -> None:
        self.agent = agent
        sim = self.sim
        agent.clock = lambda: round(sim.time, 6)
        self.plugin.attach(self)
        self.report_stiffness(agent, CHAIN)
        agent.push_percept("link", (Atom("up"),))  # a simulated link never fails

    def detach(self) -> None:
        self.plugin.attach(None)
        self.agent = None

    def report_stiffness(self, agent, chain: str) -> None:
        """The stiffness the motors hold on ``chain``: the least of its joints'."""
        sim = self.sim
        agent.push_percept("stiffness", (chain, min(sim.stiffness[j]
                                                     for j in sim.joints_of(chain))))

    def progress(self) -> float:
        return min(1.0, self.sim.time / self.horizon) if self.horizon else 1.0

    def step(self):
        sim, person = self.sim, self.person
        if sim.time >= self.horizon - 1e-9 or (
                person.released_at is not None and
                sim.time > person.released_at + person.release + self.settle_s):
            return None
        force = at = None
        if self.push is not None and sim.time >= self.push.onset_s:
            at, vel, direction, lever = sim.push_frame(self.joint)
            force = person.force(sim.time, sim.angle(self.joint), direction, vel, lever,
                                 sim.dt)
        sim.step(force, at)
        if self.agent is not None:
            self.plugin.tick(sim.time)
        angle = sim.angle(self.joint)
        self.path.append((sim.time, angle))
        if self.side == "negative":
            self.peak = min(self.peak, angle)
            entered = angle < self.entry_threshold
        else:
            self.peak = max(self.peak, angle)
            entered = angle > self.entry_threshold
        if self.entry_s is None and entered:
            self.entry_s = sim.time
        if sim.time + 1e-9 < self.next_sample:
            return ()
        self.next_sample += self.period_s
        self.seq += 1
        readings = {j: e.read() for j, e in self.encoders.items()}
        self.angles.append((sim.time, angle, readings[self.joint]))
        if self.recorded is not None:
            self.recorded.append((sim.time, readings[self.joint]))
        if self.agent is None:
            return ()
        now = round(sim.time, 6)
        out = []
        for j in self.joints:
            seen = self.history[j]
            seen.append((sim.time, sim.angle(j)))
            while len(seen) > 2 and sim.time - seen[1][0] >= self.window:
                del seen[0]  # keep the samples of the last window, and one before it
            moved = abs(seen[-1][1] - seen[0][1]) > max(
                self.moving_speed * (seen[-1][0] - seen[0][0]), self.moving_rad)
            out.append(protocol.Reading(j, self.seq, now, readings[j], moved))
        return tuple(out)

    def summary(self) -> dict:
        push, person = self.push, self.person
        return {
            "push": asdict(push) if push else None,
            "push_start_s": push.onset_s if push else None,
            "entered_faulty_region": self.entry_s is not None,
            "faulty_region_entry_s": self.entry_s,
            "faulty_region_low_rad": self.entry_threshold,
            "faulty_region_side": self.side,
            "person_let_go_s": person.released_at,
            "peak_elbow_rad": self.peak,
            "sim_time_s": self.sim.time,
            "readings": self.seq,
        }

    def recording(self) -> dict:
        """A run without the mind stores the elbow's readings as a trial, ``run-N``, that
        ``asaf-bdi replay run-N`` feeds into the mind."""
        return dict(
            source=self.source, joint=self.joint, seed=self.seed,
            interaction="rest" if self.scenario == "rest" else "push",
            described=f"asaf-bdi run --robot panda --no-mind --scenario {self.scenario} "
                      f"--seed {self.seed} (every {self.period_s:g} s)",
            rows=[(seq, round(t, 6), reading)
                  for seq, (t, reading) in enumerate(self.recorded or (), 1)])

    def close(self) -> None:
        if self.gui and self.sim is not None:
            self.sim.close()
            self.sim = None
