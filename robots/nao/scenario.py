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
from collections import Counter
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable, Optional

from asaf_bdi.asaf.config import apply_booster, from_program
from asaf_bdi.asaf.mind import RobotMind
from asaf_bdi.asaf.regions import FaultyRegion, Thresholds
from asaf_bdi.core import collector
from asaf_bdi.core.agent import Agent
from asaf_bdi.core.trace import collecting
from asaf_bdi.core.values import Atom
from asaf_bdi.plugins.discovery import build_registry
from asaf_bdi.lang.loader import display_name
from asaf_bdi.profiles import profile as profile_named
from asaf_bdi.program import load

from . import load_config, plugin, sensor_limits
from .faults import FAULTS, LINK_FAULTS, MISSING, OK, SKIPPED, FaultySensor, LinkFault
from .sim import ArmSim, Human, JointSensor, PushProfile

SCENARIOS = ("hand-push", "benign-push", "rest")
MIN_PERIOD_S, MAX_PERIOD_S = 0.001, 10.0  # the sensing periods an episode takes
JOINT = "RElbowRoll"
STIFF = 0.9  # a stiffness command at least this high on the elbow's chain stiffens the arm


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


@dataclass
class Outcome:
    summary: dict
    records: list = field(default_factory=list)
    angles: list = field(default_factory=list)  # (time, true angle, reading) per sample
    path: list = field(default_factory=list)  # (time, true angle) per physics step
    failures: list = field(default_factory=list)  # unhandled failures, as reading records carry
    others: list = field(default_factory=list)  # records of the other monitored joints


def _faulty_region(cfg: dict, nao_model: str) -> FaultyRegion:
    r = cfg["models"][nao_model]["faulty_regions"][JOINT]
    th = Thresholds(abs(r["low"]), abs(r["medium"]), abs(r["high"]))
    side = r.get("side", "positive")
    return FaultyRegion(JOINT, th if side in ("positive", "both") else None,
                        th if side in ("negative", "both") else None)


class Context:
    """What episodes can share: the configuration, the registry, the parsed plans and
    one simulator per NAO model (reset between episodes)."""

    def __init__(self, gui: bool = False):
        self.cfg = load_config()
        self.gui = gui
        self.registry = build_registry(["nao"])
        self.programs: dict = {}
        self.sims: dict = {}

    def program(self, path: Path):
        key = str(path)
        if key not in self.programs:
            self.programs[key] = load(path, self.registry).raise_on_errors()
        return self.programs[key]

    def sim(self, nao_model: str) -> ArmSim:
        if nao_model not in self.sims:
            self.sims[nao_model] = ArmSim(self.cfg, nao_model, gui=self.gui)
        return self.sims[nao_model]

    def close(self) -> None:
        for sim in self.sims.values():
            sim.close()
        self.sims.clear()


def _mind(ctx: Context, ep: Episode, nao_model: str, period: float):
    cfg = ctx.cfg
    plan = Path(ep.plan) if ep.plan else profile_named(ep.profile).plan(ep.model)
    agent = Agent(ctx.program(plan), ctx.registry, seed=ep.seed, name="nao-mind")
    config = apply_booster(from_program(agent.program, ep.model), ep.booster)
    # The robot's own faulty region and sensor limits replace the replay defaults.
    config.regions[JOINT] = _faulty_region(cfg, nao_model)
    config.limits = sensor_limits(cfg, nao_model, cfg["sensor"]["range_tolerance"])
    noise = float(ep.noise_std if ep.noise_std is not None else cfg["sensor"]["noise_std"])
    config.eps = max(config.eps, float(cfg["sensor"]["similarity_sigmas"]) * noise)
    for joint in ep.joints:
        config.region(joint)  # refused before the run: no faulty region for this joint
    return agent, RobotMind(agent, config, predictor=ep.predictor, sampling_s=period,
                            cdv=ep.cdv), str(plan)


def run_episode(ep: Episode, ctx: Optional[Context] = None, db=None,
                speech_dir: Optional[Path] = None, on_record: Optional[Callable] = None,
                on_progress: Optional[Callable[[float], None]] = None,
                on_cycle: Optional[Callable[[dict], None]] = None) -> Outcome:
    """One episode; ``on_cycle`` sees every reasoning cycle's trace record."""
    own = ctx is None
    ctx = ctx or Context()
    try:
        return _run(ctx, ep, db, speech_dir, on_record, on_progress, on_cycle)
    finally:
        if own:
            ctx.close()


def describe(ep: Episode, cfg: dict) -> dict:
    """The episode's profile, plan, sampling, NAO model and fault time; a ValueError for
    what it could not run."""
    if ep.scenario not in SCENARIOS:
        raise ValueError(f"unknown scenario {ep.scenario!r}; choose {', '.join(SCENARIOS)}")
    nao_model = ep.nao_model or cfg["default_model"]
    if nao_model not in cfg["models"]:
        raise ValueError(f"unknown NAO model {nao_model!r}; choose {', '.join(cfg['models'])}")
    if ep.fault is not None and ep.fault not in FAULTS:
        raise ValueError(f"unknown fault {ep.fault!r}; choose {', '.join(FAULTS)}")
    if ep.link_fault is not None and ep.link_fault not in LINK_FAULTS:
        raise ValueError(f"unknown link fault {ep.link_fault!r}; choose {', '.join(LINK_FAULTS)}")
    if ep.model not in ("spd", "pain_matrix"):
        raise ValueError(f"unknown model {ep.model!r}; use spd or pain-matrix")
    period = sampling_of(ep, cfg)
    joints = tuple(ep.joints)
    known = cfg["models"][nao_model]["limits"]
    for joint in joints:
        if joint not in known:
            raise ValueError(f"unknown joint {joint!r}; the simulated arm has "
                             f"{', '.join(known)}")
    if JOINT not in joints:
        raise ValueError(f"--joints must include {JOINT}: the person pushes the elbow")
    if len(set(joints)) != len(joints):
        raise ValueError("--joints names a joint twice")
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
    chosen = profile_named(ep.profile)
    return {"profile": "custom" if ep.plan else chosen.name,
            "plan": display_name(Path(ep.plan) if ep.plan else chosen.plan(ep.model)),
            "sampling_s": period, "noise_std": noise, "nao_model": nao_model, "joints": joints,
            "fault_at_s": (float(ep.fault_at_s if ep.fault_at_s is not None
                                 else cfg["faults"]["at_s"]) if ep.fault else None),
            "link_fault": link.describe() if link else None}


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


def sampling_of(ep: Episode, cfg: dict) -> float:
    """The episode's sensing period: asked for, else its profile's, else the robot's."""
    if ep.period_s is not None:
        return float(ep.period_s)
    own = profile_named(ep.profile).sampling_s if ep.plan is None else None
    return float(own if own is not None else cfg["sensor"]["period_s"])


def _run(ctx: Context, ep: Episode, db, speech_dir, on_record, on_progress,
         on_cycle=None) -> Outcome:
    cfg = ctx.cfg
    setup = describe(ep, cfg)
    sensor_cfg = cfg["sensor"]
    nao_model, period, noise = setup["nao_model"], setup["sampling_s"], setup["noise_std"]
    profile_name, fault_at = setup["profile"], setup["fault_at_s"]
    profile, push_rng = draw_push(ep, cfg)
    sense_rng = random.Random(f"sensor-{ep.seed}")

    sim = ctx.sim(nao_model)
    pose = dict(cfg["initial_pose"])
    if profile is not None and profile.direction == "vertical":
        pose["RElbowYaw"] = float(cfg["human"]["vertical_elbow_yaw"])
    sim.reset(pose, cfg["collaborative_stiffness"])
    human = Human(profile, cfg["human"], push_rng, reach_m=sim.lever(JOINT),
                  start_rad=sim.angle(JOINT))
    sensor = JointSensor(sim, JOINT, int(sensor_cfg["bits"]), noise, sense_rng)
    if ep.fault is not None:
        sensor = FaultySensor(sensor, ep.fault, fault_at, cfg["faults"], period,
                              random.Random(f"fault-{ep.seed}"))
    # the other monitored joints, each with an encoder and a noise of its own
    others = {j: JointSensor(sim, j, int(sensor_cfg["bits"]), noise,
                             random.Random(f"sensor-{j}-{ep.seed}"))
              for j in setup["joints"] if j != JOINT}
    other_angles: dict = {j: [] for j in others}  # (time, true angle) of each sample
    region = _faulty_region(cfg, nao_model)
    entry_threshold = region.positive.low if region.positive else math.inf
    moving_speed = float(sensor_cfg["moving_speed"])
    moving_rad = float(sensor_cfg["moving_rad"])

    link = None
    if setup["link_fault"] is not None:
        spec = setup["link_fault"]
        link = LinkFault(spec["kind"], spec["at_s"], spec["duration_s"])
    rebooted = False

    agent = mind = plan = run_id = None
    cycles: list = []
    if ep.mind:
        agent, mind, plan = _mind(ctx, ep, nao_model, period)
        agent.clock = lambda: round(sim.time, 6)
        plugin.attach(sim, speech_dir, link=link)
        report_robot(agent, sim, link_up=True)  # what the robot holds as the mind starts
        if on_cycle is not None:
            def traced(rec) -> None:
                cycles.append(rec)
                on_cycle(rec if getattr(on_cycle, "lazy_trace", False) else rec.to_dict())
            traced.lazy_trace = True  # the records stay raw until someone reads them
            agent.trace = traced
        elif db is not None:
            agent.trace, agent.trace_beliefs = collecting(cycles), False
        if db is not None:
            run_id = db.start_run(source=f"sim:{ep.scenario}", model=ep.model,
                                  predictor=ep.predictor, joint=JOINT, plan=plan, seed=ep.seed,
                                  initial_cdv=None, exteroceptive=False, profile=profile_name)
            db.store_program(run_id, ctx.program(Path(plan)))
    horizon = (profile.onset_s + profile.duration_s + human.release + ep.settle_s
               if profile else ep.rest_s)
    records: list = []  # the elbow's
    joint_records: list = []  # the other monitored joints'
    angles: list = []  # (time, true angle, sensor reading) at every sample
    path: list = []  # (time, true angle) at every physics step
    peak, entry_s = -math.inf, None
    link_down = False  # the backend has found the link broken, and it is not back yet
    skipped = 0  # sample slots that passed while a read of a frozen robot waited
    failures: list = []
    next_sample, seq = 0.0, 0
    seen_first = {}  # first warning, Stop Now, stiffening, over every monitored joint

    def observe(rec) -> None:
        """What a reading's record says of the whole run; then it is stored and shown."""
        nonlocal failures
        first_moments(seen_first, rec)
        failures += rec.get("failures", [])
        if db is not None:
            db.record(run_id, rec, cycles)
        cycles.clear()
        if on_record is not None:
            on_record(rec)
    collector.begin()  # the setup's objects out of the collector's walks
    wall = time.perf_counter()
    try:
        while sim.time < horizon - 1e-9:
            force = pos = None
            if profile is not None and sim.time >= profile.onset_s:
                pos, vel, tangent = sim.push_frame(JOINT)
                force = human.force(sim.time, tangent, vel, sim.dt)
            sim.step(force, at=pos)
            if link is not None and not rebooted and link.kind == "reboot" and \
                    sim.time + 1e-9 >= link.at_s:
                rebooted = True  # the motors restart with the stiffness they boot with
                sim.set_stiffness(cfg["collaborative_stiffness"])
            if ep.mind:
                plugin.tick(sim.time)
            angle = sim.angle(JOINT)
            path.append((sim.time, angle))
            peak = max(peak, angle)
            if entry_s is None and angle > entry_threshold:
                entry_s = sim.time
            due = sim.time + 1e-9 >= next_sample
            if due:
                next_sample += period
                seq += 1
                got = link.sample(sim.time) if link is not None else OK
                if got == SKIPPED:  # the backend still waits for a frozen robot's answer
                    skipped += 1
                    due = False
            if due:
                reading = sensor.read()
                if got == MISSING:
                    reading = None
                    if not link_down and mind is not None:
                        link_down = True
                        report_link(agent, False)
                elif link_down:  # the reconnection succeeded: the robot's state read back
                    link_down = False
                    if mind is not None:
                        report_robot(agent, sim, link_up=True)
                angles.append((sim.time, angle, math.nan if reading is None else reading))
                if mind is not None:
                    # the motor's own measurement says whether the joint moves (the
                    # kernel's "stuck while it moves" check, docs/asaf.md): its net motion
                    # over the last readings, so that a joint shaking in place is not moving
                    back = angles[-6] if len(angles) > 5 else angles[0]
                    moving = abs(angle - back[1]) > max(moving_speed * (sim.time - back[0]),
                                                        moving_rad)
                    rec = mind.perceive(JOINT, seq, round(sim.time, 6), reading,
                                        commanded_moving=moving)
                    records.append(rec)
                    observe(rec)
                    for joint, other in others.items():
                        seen = other_angles[joint]
                        seen.append((sim.time, sim.angle(joint)))
                        del seen[:-6]
                        moved = abs(seen[-1][1] - seen[0][1]) > max(
                            moving_speed * (sim.time - seen[0][0]), moving_rad)
                        extra = mind.perceive(joint, seq, round(sim.time, 6),
                                              None if got == MISSING else other.read(),
                                              commanded_moving=moved)
                        joint_records.append(extra)
                        observe(extra)
            elif mind is not None and (link is None or not link.waiting(sim.time)):
                mind.settle()  # completed actions let the plans go on
            if human.released_at is not None and \
                    sim.time > human.released_at + human.release + ep.settle_s:
                break
            if on_progress is not None:
                on_progress(min(1.0, sim.time / horizon))
    except BaseException:  # Ctrl-C, SIGTERM (asaf-bdi unwinds on it), an error
        if db is not None and run_id is not None:
            db.finish_run(run_id, "interrupted", None)
        raise
    finally:
        collector.end()
        if ep.mind:
            plugin.attach(None)
    wall = time.perf_counter() - wall
    if on_progress is not None:
        on_progress(1.0)
    first_warning_s, stop_s = seen_first.get("warning"), seen_first.get("stop")
    stiffened_s, stiffen_error = seen_first.get("stiffened"), seen_first.get("stiffen_error")
    if db is not None and run_id is not None:
        db.finish_run(run_id, "halted" if stop_s is not None else "completed",
                      next((r["seq"] for r in records + joint_records if r["stop_now"]), None))
    recorded = None
    if db is not None and not ep.mind:  # the offline pipeline: record now, replay later
        recorded = _store_recording(db, ep, setup, angles)
    alerts = [a for r in records + joint_records for a in r["alerts"]]
    summary = {
        "scenario": ep.scenario, "seed": ep.seed, "model": ep.model, "mind": ep.mind,
        "profile": profile_name if ep.mind else None, "plan": plan,
        "predictor": ep.predictor, "nao_model": nao_model, "sampling_s": period,
        "sensor_noise_rad": noise,
        "push": asdict(profile) if profile else None,
        "push_start_s": profile.onset_s if profile else None,
        "entered_faulty_region": entry_s is not None,
        "faulty_region_entry_s": entry_s,
        "faulty_region_low_rad": entry_threshold,
        "first_warning_s": first_warning_s,
        "stop_s": stop_s,
        "stiffened_s": stiffened_s,
        "stiffen_error": stiffen_error if stiffened_s is None else None,
        "last_stiffened_s": seen_first.get("last_stiffened"),
        "stiffen_failures": seen_first.get("stiffen_failures", 0),
        "first_stiffen_error": seen_first.get("first_stiffen_error"),
        "alerts": len(alerts),
        "alerts_by_level": dict(Counter(a["level"] for a in alerts)),
        "unhandled_failures": len(failures),
        "person_let_go_s": human.released_at,
        "peak_elbow_rad": peak,
        "fault": ep.fault, "fault_at_s": fault_at,
        "link_fault": link.describe() if link is not None else None,
        "skipped_samples": skipped,
        "special_readings": sum(1 for r in records if r["belief"] == "special"),
        "smp": _smp(records),
        "sim_time_s": sim.time,
        "wall_time_s": wall,
        "real_time_factor": sim.time / wall if wall > 0 else math.inf,
        "readings": seq,
        "joints": list(setup["joints"]),
        "run_id": run_id,
        "recorded_trial": recorded,
    }
    return Outcome(summary, records, angles, path, failures, joint_records)


STIFFENING = ("body.set_stiffness", "nao.set_stiffness")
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


def first_moments(first: dict, rec: dict) -> None:
    """Note in ``first`` when a run first warned ("warning"), decided Stop Now ("stop")
    and stiffened the arm ("stiffened"; "stiffen_error" if a stiffening failed first),
    when it last stiffened it ("last_stiffened") and how many stiffenings failed
    ("stiffen_failures", the first's error "first_stiffen_error")."""
    if "warning" not in first and rec["warning"] != "none":
        first["warning"] = rec["time"]
    if "stop" not in first and rec["stop_now"]:
        first["stop"] = next(a["time"] for a in rec["alerts"] if a["level"] == "stop_now")
    for a in rec["actions"] + rec.get("completed", []):
        if a["name"] in STIFFENING and a["args"][1] >= STIFF:
            if a["status"] == "succeeded":
                first.setdefault("stiffened", a["time"])
                first["last_stiffened"] = a["time"]
            elif a["status"] == "failed":
                first["stiffen_failures"] = first.get("stiffen_failures", 0) + 1
                first.setdefault("first_stiffen_error", a.get("error", "failed"))
                if "stiffened" not in first:
                    first.setdefault("stiffen_error", a.get("error", "failed"))


def _store_recording(db, ep: Episode, setup: dict, angles: list) -> str:
    """A run without the mind stores the elbow's readings as a trial, ``run-N``, that
    ``asaf-bdi replay run-N`` feeds into the mind (Sec. 5.2.1: record first, then replay)."""
    return db.store_recording(
        f"sim:{ep.scenario}", JOINT, ep.seed, "rest" if ep.scenario == "rest" else "push",
        f"asaf-bdi run --no-mind --scenario {ep.scenario} --seed {ep.seed} (NAO "
        f"{setup['nao_model']}, every {setup['sampling_s']:g} s)",
        [(seq, round(t, 6), reading) for seq, (t, _, reading) in enumerate(angles, 1)])


def _smp(records: list) -> dict:
    """How the mind classified the special readings: the first time of each diagnosis."""
    out: dict = {}
    for r in records:
        d = r.get("diagnosis")
        if d is not None and d not in out:
            out[d] = r["time"]
    return out
