"""The online scenarios: a person pushes the NAO's hand (``hand-push``), pushes it a
little way and stops well inside its safe range (``benign-push``), or leaves it alone
(``rest``), with the Robot Mind in the loop on the live elbow sensor, or without it
(``mind=False``, the control). A fault (``fault``) corrupts the elbow sensor from
``fault_at_s`` on (robots/nao/faults.py); a link fault (``link_fault``) breaks the link
between the mind and the robot from ``link_fault_at_s`` for ``link_fault_s``, as the
NAOqi backend would meet it (faults.LinkFault)."""

from __future__ import annotations

import math
import random
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Callable, Optional

from asaf_bdi.asaf.regions import FaultyRegion, Thresholds
from asaf_bdi.core.values import Atom
from asaf_bdi.plugins import episode, protocol
from asaf_bdi.plugins.series import Series

from . import load_config, plugin, sensor_limits
from .faults import FAULTS, LINK_FAULTS, MISSING, OK, SKIPPED, FaultySensor, LinkFault
from .sim import ArmSim, Human, JointSensor, PushProfile

SCENARIOS = ("hand-push", "benign-push", "rest")
MIN_PERIOD_S, MAX_PERIOD_S = 0.001, 10.0  # the sensing periods an episode takes
JOINT = "RElbowRoll"
STIFF = 0.9  # a stiffness command at least this high on the elbow's chain stiffens the arm
# the NAO's stiffening actions -> the least level that holds the arm (protocol.Environment)
STIFFENING = {name: STIFF for name in ("body.set_stiffness", "nao.set_stiffness")}


@dataclass
class Episode:
    scenario: str = "hand-push"
    seed: int = 0
    mind: bool = True
    model: str = "spd"
    plan: Optional[str] = None  # replaces the profile's plan
    profile: str = "protective"  # asaf_bdi/profiles.py: thesis or protective
    predictor: str = "asaf"
    period_s: Optional[float] = None  # None: the profile's (thesis 0.52 s), else robot.yaml's
    noise_std: Optional[float] = None  # None: robot.yaml's sensor noise
    nao_model: Optional[str] = None  # None: robot.yaml's default model (v3.2)
    cdv: Optional[int] = None  # the initial consciousness direction; None: seeded random
    booster: Optional[str] = None  # the Pain Matrix's Booster; None: the plan's
    rest_s: float = 3.0  # how long a rest episode lasts
    settle_s: float = 0.5  # how long a push episode goes on after the person lets go
    fault: Optional[str] = None  # faults.FAULTS: nan, stuck, spike, dropout, noise
    fault_at_s: Optional[float] = None  # None: robot.yaml's faults.at_s
    # the joints the mind monitors, each through its own encoder; the elbow, which the
    # person pushes and the faults corrupt, always among them
    joints: tuple = (JOINT,)
    # the person's hand speed (m/s) instead of the one drawn from robot.yaml's range; the
    # push's other features are drawn from the seed as without it
    push_speed_m_s: Optional[float] = None
    link_fault: Optional[str] = None  # faults.LINK_FAULTS: freeze, drop, reboot
    link_fault_at_s: Optional[float] = None  # None: robot.yaml's faults.link_at_s
    link_fault_s: Optional[float] = None  # how long it lasts; None: faults.link_s


Outcome = episode.Outcome


def _faulty_region(cfg: dict, nao_model: str) -> FaultyRegion:
    r = cfg["models"][nao_model]["faulty_regions"][JOINT]
    th = Thresholds(abs(r["low"]), abs(r["medium"]), abs(r["high"]))
    side = r.get("side", "positive")
    return FaultyRegion(JOINT, th if side in ("positive", "both") else None,
                        th if side in ("negative", "both") else None)


class Context:
    """What episodes can share: the configuration, the robot (its registry and parsed
    plans, episode.Robot) and one simulator per NAO model (reset between episodes)."""

    def __init__(self, gui: bool = False):
        self.cfg = load_config()
        self.gui = gui
        self._robot = None
        self.sims: dict = {}

    @property
    def robot(self) -> episode.Robot:
        if self._robot is None:
            self._robot = episode.Robot("nao")
        return self._robot

    @property
    def registry(self):
        return self.robot.registry

    def program(self, path: Path):
        return self.robot.program(path)

    def sim(self, nao_model: str) -> ArmSim:
        if nao_model not in self.sims:
            self.sims[nao_model] = ArmSim(self.cfg, nao_model, gui=self.gui)
        return self.sims[nao_model]

    def close(self) -> None:
        for sim in self.sims.values():
            sim.close()
        self.sims.clear()


def run_episode(ep: Episode, ctx: Optional[Context] = None, db=None,
                speech_dir: Optional[Path] = None, on_record: Optional[Callable] = None,
                on_progress: Optional[Callable[[float], None]] = None,
                on_cycle: Optional[Callable[[dict], None]] = None) -> Outcome:
    """One episode through the framework's episode loop; ``on_cycle`` sees every
    reasoning cycle's trace record."""
    own = ctx is None
    ctx = ctx or Context()
    try:
        mind = mind_of(ep)
        env = NaoEnvironment(ctx, ep, ctx.robot.period(mind, ep.period_s), speech_dir)
        return episode.run(ctx.robot, env, mind, db=db, on_record=on_record,
                           on_progress=on_progress, on_cycle=on_cycle)
    finally:
        if own:
            ctx.close()


def mind_of(ep: Episode) -> episode.Mind:
    return episode.Mind(on=ep.mind, model=ep.model, plan=ep.plan, profile=ep.profile,
                        predictor=ep.predictor, cdv=ep.cdv, booster=ep.booster)


def describe(ep: Episode, cfg: dict) -> dict:
    """The world of an episode whose sensing period is set (the mind's profile, plan and
    model are the episode loop's, plugins/episode.py): its sampling, noise, NAO model,
    joints and fault times; a ValueError for what it could not run."""
    if ep.scenario not in SCENARIOS:
        raise ValueError(f"unknown scenario {ep.scenario!r}; choose {', '.join(SCENARIOS)}")
    nao_model = ep.nao_model or cfg["default_model"]
    if nao_model not in cfg["models"]:
        raise ValueError(f"unknown NAO model {nao_model!r}; choose {', '.join(cfg['models'])}")
    if ep.fault is not None and ep.fault not in FAULTS:
        raise ValueError(f"unknown fault {ep.fault!r}; choose {', '.join(FAULTS)}")
    if ep.link_fault is not None and ep.link_fault not in LINK_FAULTS:
        raise ValueError(f"unknown link fault {ep.link_fault!r}; choose {', '.join(LINK_FAULTS)}")
    period = float(ep.period_s)
    joints = check_joints(cfg, nao_model, ep.joints)
    noise = float(ep.noise_std if ep.noise_std is not None else cfg["sensor"]["noise_std"])
    if not (MIN_PERIOD_S <= period <= MAX_PERIOD_S):
        raise ValueError(f"the sensing period must be from {MIN_PERIOD_S:g} to "
                         f"{MAX_PERIOD_S:g} s, not {period:g}")
    if not (noise >= 0 and math.isfinite(noise)):
        raise ValueError(f"the sensor noise must be a number of radians of 0 or more, not "
                         f"{noise:g}")
    link = None
    if ep.link_fault is not None:
        faults = cfg["faults"]
        link = LinkFault(ep.link_fault, float(ep.link_fault_at_s if ep.link_fault_at_s is not None
                                              else faults["link_at_s"]),
                         float(ep.link_fault_s if ep.link_fault_s is not None
                               else faults["link_s"]))  # a ValueError for a bad time
    return {"sampling_s": period, "noise_std": noise, "nao_model": nao_model, "joints": joints,
            "fault_at_s": (float(ep.fault_at_s if ep.fault_at_s is not None
                                 else cfg["faults"]["at_s"]) if ep.fault else None),
            "link_fault": link.describe() if link else None}


def check_joints(cfg: dict, nao_model: str, joints) -> tuple:
    """The monitored joints, refused (ValueError) unless the arm has each, once, the elbow
    among them."""
    joints = tuple(joints)
    known = cfg["models"][nao_model]["limits"]
    for joint in joints:
        if joint not in known:
            raise ValueError(f"unknown joint {joint!r}; the NAO's arm has "
                             f"{', '.join(known)}")
    if JOINT not in joints:
        raise ValueError(f"--joints must include {JOINT}: the person pushes the elbow")
    if len(set(joints)) != len(joints):
        raise ValueError("--joints names a joint twice")
    return joints


def draw_push(ep: Episode, cfg: dict):
    """The episode's push (None for a rest), drawn from its seed, and the generator the
    person goes on drawing from (their tremor)."""
    rng = random.Random(f"push-{ep.seed}")
    if ep.scenario == "rest":
        return None, rng
    profile = PushProfile.draw(cfg["human"], rng)
    if ep.push_speed_m_s is not None:
        profile.speed_m_s = float(ep.push_speed_m_s)
    if ep.scenario == "benign-push":
        lo, hi = cfg["human"]["benign"]["target_rad"]
        profile.target_rad = rng.uniform(lo, hi)
    return profile, rng


class NaoEnvironment(protocol.Environment):
    """One episode of a NAO scenario (protocol.Environment): the arm in PyBullet, the
    person pushing its hand, the encoders, and the faults an episode injects."""

    robot = "nao"
    stiffening = STIFFENING

    def __init__(self, ctx: Context, ep: Episode, period_s: float,
                 speech_dir: Optional[Path] = None, own_context: bool = False):
        self.ctx, self.cfg, self.own_context = ctx, ctx.cfg, own_context
        self.ep = replace(ep, period_s=period_s)
        self.setup = describe(self.ep, self.cfg)  # a ValueError for what it cannot run
        self.scenario, self.seed, self.joint = ep.scenario, ep.seed, JOINT
        self.joints = tuple(self.setup["joints"])
        self.period_s, self.noise_std = self.setup["sampling_s"], self.setup["noise_std"]
        self.source = f"sim:{ep.scenario}"
        self.speech_dir = speech_dir
        self.agent = None
        self.sim = None

    def describe(self) -> dict:
        return {"robot": f"NAO {self.setup['nao_model']}", "nao_model": self.setup["nao_model"],
                "fault_at_s": self.setup["fault_at_s"], "link_fault": self.setup["link_fault"]}

    def configure(self, config, mind=None) -> None:
        cfg = self.cfg
        # The robot's own faulty region and sensor limits replace the replay defaults.
        config.regions[JOINT] = _faulty_region(cfg, self.setup["nao_model"])
        config.limits = sensor_limits(cfg, self.setup["nao_model"],
                                      cfg["sensor"]["range_tolerance"])
        config.eps = max(config.eps, float(cfg["sensor"]["similarity_sigmas"]) * self.noise_std)

    def reset(self) -> None:
        cfg, ep, setup = self.cfg, self.ep, self.setup
        sensor_cfg = cfg["sensor"]
        period, noise = self.period_s, self.noise_std
        self.profile, push_rng = draw_push(ep, cfg)
        sense_rng = random.Random(f"sensor-{ep.seed}")
        sim = self.sim = self.ctx.sim(setup["nao_model"])
        pose = dict(cfg["initial_pose"])
        if self.profile is not None and self.profile.direction == "vertical":
            pose["RElbowYaw"] = float(cfg["human"]["vertical_elbow_yaw"])
        sim.reset(pose, cfg["collaborative_stiffness"])
        self.human = Human(self.profile, cfg["human"], push_rng, reach_m=sim.lever(JOINT),
                           start_rad=sim.angle(JOINT))
        sensor = JointSensor(sim, JOINT, int(sensor_cfg["bits"]), noise, sense_rng)
        if ep.fault is not None:
            sensor = FaultySensor(sensor, ep.fault, setup["fault_at_s"], cfg["faults"], period,
                                  random.Random(f"fault-{ep.seed}"))
        self.sensor = sensor
        # the other monitored joints, each with an encoder and a noise of its own
        self.others = {j: JointSensor(sim, j, int(sensor_cfg["bits"]), noise,
                                      random.Random(f"sensor-{j}-{ep.seed}"))
                       for j in self.joints if j != JOINT}
        self.other_angles: dict = {j: [] for j in self.others}  # (time, true angle) a sample
        region = _faulty_region(cfg, setup["nao_model"])
        self.entry_threshold = region.positive.low if region.positive else math.inf
        self.moving_speed = float(sensor_cfg["moving_speed"])
        self.moving_rad = float(sensor_cfg["moving_rad"])
        self.link = None
        if setup["link_fault"] is not None:
            spec = setup["link_fault"]
            self.link = LinkFault(spec["kind"], spec["at_s"], spec["duration_s"])
        self.rebooted = False
        profile = self.profile
        self.horizon = (profile.onset_s + profile.duration_s + self.human.release + ep.settle_s
                        if profile else ep.rest_s)
        # for the plots, however long the run: (time, true angle, sensor reading) at the
        # samples and (time, true angle) at the physics steps, evenly thinned (series.py)
        self.angles, self.path = Series(), Series()
        self.recent: list = []  # (time, true angle) of the last 6 samples
        # a run without the mind that is stored keeps every (time, reading) for its trial
        self.recorded: Optional[list] = [] if self.keep_readings else None
        self.peak, self.entry_s = -math.inf, None
        self.link_down = False  # the backend has found the link broken, and it is not back
        self.skipped = 0  # sample slots that passed while a read of a frozen robot waited
        self.next_sample, self.seq = 0.0, 0

    def attach(self, agent) -> None:
        self.agent = agent
        sim = self.sim
        agent.clock = lambda: round(sim.time, 6)
        plugin.attach(sim, self.speech_dir, link=self.link)
        report_robot(agent, sim, link_up=True)  # what the robot holds as the mind starts

    def detach(self) -> None:
        plugin.attach(None)
        self.agent = None

    def progress(self) -> float:
        return min(1.0, self.sim.time / self.horizon)

    def advance(self) -> float:
        """One physics step of the world: the person's push (they have let go of the arm
        by the scenario's horizon), the motors, a reboot the link fault brings, the
        actions whose time has come; the peak and the entry measured. Returns the
        scenario joint's true angle. (The virtual NAO of ``sim serve`` steps its world
        with this too.)"""
        sim, link = self.sim, self.link
        profile = self.profile
        force = pos = None
        if profile is not None and sim.time >= profile.onset_s:
            pos, vel, tangent = sim.push_frame(JOINT)
            force = self.human.force(sim.time, tangent, vel, sim.dt)
        sim.step(force, at=pos)
        if link is not None and not self.rebooted and link.kind == "reboot" and \
                sim.time + 1e-9 >= link.at_s:
            self.rebooted = True  # the motors restart with the stiffness they boot with
            sim.set_stiffness(self.cfg["collaborative_stiffness"])
        if self.agent is not None:
            plugin.tick(sim.time)
        angle = sim.angle(JOINT)
        self.path.append((sim.time, angle))
        if angle > self.peak:
            self.peak = angle
        if self.entry_s is None and angle > self.entry_threshold:
            self.entry_s = sim.time
        return angle

    def over(self) -> bool:
        """The scenario is over: its horizon passed, or the person let go and the arm
        settled."""
        sim, human = self.sim, self.human
        return sim.time >= self.horizon - 1e-9 or (
            human.released_at is not None and
            sim.time > human.released_at + human.release + self.ep.settle_s)

    def step(self):
        sim, human = self.sim, self.human
        if sim.time >= self.horizon - 1e-9 or (  # over(), written out: every physics step
                human.released_at is not None and
                sim.time > human.released_at + human.release + self.ep.settle_s):
            return None
        link, agent = self.link, self.agent
        angle = self.advance()
        due = sim.time + 1e-9 >= self.next_sample
        if due:
            self.next_sample += self.period_s
            self.seq += 1
            got = link.sample(sim.time) if link is not None else OK
            if got == SKIPPED:  # the backend still waits for a frozen robot's answer
                self.skipped += 1
                due = False
        if not due:
            return protocol.WAIT if link is not None and link.waiting(sim.time) else ()
        reading = self.sensor.read()
        if got == MISSING:
            reading = None
            if not self.link_down and agent is not None:
                self.link_down = True
                report_link(agent, False)
        elif self.link_down:  # the reconnection succeeded: the robot's state read back
            self.link_down = False
            report_robot(agent, sim, link_up=True)
        self.angles.append((sim.time, angle, math.nan if reading is None else reading))
        if self.recorded is not None:
            self.recorded.append((sim.time, math.nan if reading is None else reading))
        recent = self.recent
        recent.append((sim.time, angle))
        if len(recent) > 6:
            del recent[0]
        if agent is None:
            return ()
        now = round(sim.time, 6)
        # the motor's own measurement says whether the joint moves (the kernel's "stuck
        # while it moves" check, docs/asaf.md): its net motion over the last readings, so
        # that a joint shaking in place is not moving
        back = recent[0]  # 5 samples before, or the first
        moving = abs(angle - back[1]) > max(self.moving_speed * (sim.time - back[0]),
                                            self.moving_rad)
        out = [protocol.Reading(JOINT, self.seq, now, reading, moving)]
        for joint, other in self.others.items():
            seen = self.other_angles[joint]
            seen.append((sim.time, sim.angle(joint)))
            del seen[:-6]
            moved = abs(seen[-1][1] - seen[0][1]) > max(
                self.moving_speed * (sim.time - seen[0][0]), self.moving_rad)
            out.append(protocol.Reading(joint, self.seq, now,
                                        None if got == MISSING else other.read(), moved))
        return tuple(out)

    def summary(self) -> dict:
        profile, human, setup = self.profile, self.human, self.setup
        return {
            "nao_model": setup["nao_model"],
            "push": asdict(profile) if profile else None,
            "push_start_s": profile.onset_s if profile else None,
            "entered_faulty_region": self.entry_s is not None,
            "faulty_region_entry_s": self.entry_s,
            "faulty_region_low_rad": self.entry_threshold,
            "faulty_region_side": "positive",
            "person_let_go_s": human.released_at,
            "peak_elbow_rad": self.peak,
            "fault": self.ep.fault, "fault_at_s": setup["fault_at_s"],
            "link_fault": self.link.describe() if self.link is not None else None,
            "skipped_samples": self.skipped,
            "sim_time_s": self.sim.time,
            "readings": self.seq,
        }

    def close(self) -> None:
        if self.own_context:  # a window of its own (--gui)
            self.ctx.close()

    def recording(self) -> dict:
        """A run without the mind stores the elbow's readings as a trial, ``run-N``, that
        ``asaf-bdi replay run-N`` feeds into the mind (Sec. 5.2.1: record first, then
        replay)."""
        ep, setup = self.ep, self.setup
        return dict(
            source=f"sim:{ep.scenario}", joint=JOINT, seed=ep.seed,
            interaction="rest" if ep.scenario == "rest" else "push",
            described=f"asaf-bdi run --no-mind --scenario {ep.scenario} --seed {ep.seed} (NAO "
                      f"{setup['nao_model']}, every {setup['sampling_s']:g} s)",
            rows=[(seq, round(t, 6), reading)
                  for seq, (t, reading) in enumerate(self.recorded or (), 1)])


CHAIN = "RArm"  # the chain whose stiffness the robot reports


def report_robot(agent, sim, link_up: Optional[bool] = None, chain: str = CHAIN) -> None:
    """The robot's report to the mind: the stiffness its motors hold on ``chain`` (the
    least of its joints': the arm is held only as well as its weakest motor), read back
    from the simulation, and the link's state when ``link_up`` is given."""
    agent.push_percept("stiffness", (chain, min(sim.stiffness[j] for j in sim.joints_of(chain))))
    if link_up is not None:
        report_link(agent, link_up)


def report_link(agent, up: bool) -> None:
    agent.push_percept("link", (Atom("up" if up else "down"),))
