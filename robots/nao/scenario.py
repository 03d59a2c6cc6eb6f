"""The online scenarios: a person pushes the NAO's hand (``hand-push``) or leaves it
alone (``rest``), with the Robot Mind in the loop on the live elbow sensor, or without
it (``mind=False``, the control)."""

from __future__ import annotations

import math
import random
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable, Optional

from asaf_bdi.asaf.config import apply_booster, from_program
from asaf_bdi.asaf.mind import RobotMind
from asaf_bdi.asaf.regions import FaultyRegion, Thresholds
from asaf_bdi.core.agent import Agent
from asaf_bdi.plugins.discovery import build_registry
from asaf_bdi.program import load
from asaf_bdi.resources import shipped

from . import load_config, plugin, sensor_limits
from .sim import ArmSim, Human, JointSensor, PushProfile

SCENARIOS = ("hand-push", "rest")
JOINT = "RElbowRoll"
PLANS = {"spd": "spd.plan", "pain_matrix": "pain_matrix.plan"}


@dataclass
class Episode:
    scenario: str = "hand-push"
    seed: int = 0
    mind: bool = True
    model: str = "spd"
    plan: Optional[str] = None
    predictor: str = "asaf"
    period_s: Optional[float] = None  # None: robot.yaml's sensor period (0.52 s)
    noise_std: Optional[float] = None  # None: robot.yaml's sensor noise
    nao_model: Optional[str] = None  # None: robot.yaml's default model (v3.2)
    cdv: Optional[int] = None  # the initial consciousness direction; None: seeded random
    booster: Optional[str] = None  # the Pain Matrix's Booster; None: the plan's
    rest_s: float = 3.0  # how long a rest episode lasts
    settle_s: float = 0.5  # how long a push episode goes on after the person lets go


@dataclass
class Outcome:
    summary: dict
    records: list = field(default_factory=list)
    angles: list = field(default_factory=list)  # (time, true angle, reading) per sample
    path: list = field(default_factory=list)  # (time, true angle) per physics step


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
    plan = Path(ep.plan) if ep.plan else shipped("plans", PLANS[ep.model])
    agent = Agent(ctx.program(plan), ctx.registry, seed=ep.seed, name="nao-mind")
    config = apply_booster(from_program(agent.program, ep.model), ep.booster)
    # The robot's own faulty region and sensor limits replace the replay defaults.
    config.regions[JOINT] = _faulty_region(cfg, nao_model)
    config.limits = sensor_limits(cfg, nao_model, cfg["sensor"]["range_tolerance"])
    noise = float(ep.noise_std if ep.noise_std is not None else cfg["sensor"]["noise_std"])
    config.eps = max(config.eps, float(cfg["sensor"]["similarity_sigmas"]) * noise)
    return agent, RobotMind(agent, config, predictor=ep.predictor, sampling_s=period,
                            cdv=ep.cdv), str(plan)


def run_episode(ep: Episode, ctx: Optional[Context] = None, db=None,
                speech_dir: Optional[Path] = None, on_record: Optional[Callable] = None,
                on_progress: Optional[Callable[[float], None]] = None) -> Outcome:
    own = ctx is None
    ctx = ctx or Context()
    try:
        return _run(ctx, ep, db, speech_dir, on_record, on_progress)
    finally:
        if own:
            ctx.close()


def _run(ctx: Context, ep: Episode, db, speech_dir, on_record, on_progress) -> Outcome:
    cfg = ctx.cfg
    if ep.scenario not in SCENARIOS:
        raise ValueError(f"unknown scenario {ep.scenario!r}; choose {', '.join(SCENARIOS)}")
    nao_model = ep.nao_model or cfg["default_model"]
    if nao_model not in cfg["models"]:
        raise ValueError(f"unknown NAO model {nao_model!r}; choose {', '.join(cfg['models'])}")
    sensor_cfg = cfg["sensor"]
    period = float(ep.period_s if ep.period_s is not None else sensor_cfg["period_s"])
    noise = float(ep.noise_std if ep.noise_std is not None else sensor_cfg["noise_std"])
    push_rng = random.Random(f"push-{ep.seed}")
    sense_rng = random.Random(f"sensor-{ep.seed}")
    profile = PushProfile.draw(cfg["human"], push_rng) if ep.scenario == "hand-push" else None

    sim = ctx.sim(nao_model)
    pose = dict(cfg["initial_pose"])
    if profile is not None and profile.direction == "vertical":
        pose["RElbowYaw"] = float(cfg["human"]["vertical_elbow_yaw"])
    sim.reset(pose, cfg["collaborative_stiffness"])
    human = Human(profile, cfg["human"], push_rng)
    sensor = JointSensor(sim, JOINT, int(sensor_cfg["bits"]), noise, sense_rng)
    region = _faulty_region(cfg, nao_model)
    entry_threshold = region.positive.low if region.positive else math.inf

    agent = mind = plan = run_id = None
    cycles: list = []
    if ep.mind:
        agent, mind, plan = _mind(ctx, ep, nao_model, period)
        plugin.attach(sim, speech_dir)
        if db is not None:
            agent.trace, agent.trace_beliefs = cycles.append, False
            run_id = db.start_run(source=f"sim:{ep.scenario}", model=ep.model,
                                  predictor=ep.predictor, joint=JOINT, plan=plan, seed=ep.seed,
                                  initial_cdv=None, exteroceptive=False)
    horizon = (profile.onset_s + profile.duration_s + human.release + ep.settle_s
               if profile else ep.rest_s)
    records: list = []
    angles: list = []  # (time, true angle, sensor reading) at every sample
    path: list = []  # (time, true angle) at every physics step
    peak, entry_s, first_warning_s, stop_s, stiffened_s = -math.inf, None, None, None, None
    next_sample, seq = 0.0, 0
    wall = time.perf_counter()
    try:
        while sim.time < horizon - 1e-9:
            force = None
            if profile is not None and sim.time >= profile.onset_s:
                pos, vel = sim.marker_state()
                force = human.force(sim.time, sim.arc_tangent(pos, JOINT), vel, sim.dt)
            sim.step(force)
            if ep.mind:
                plugin.tick(sim.time)
            angle = sim.angle(JOINT)
            path.append((sim.time, angle))
            peak = max(peak, angle)
            if entry_s is None and angle > entry_threshold:
                entry_s = sim.time
            if sim.time + 1e-9 >= next_sample:
                next_sample += period
                seq += 1
                reading = sensor.read()
                angles.append((sim.time, angle, reading))
                if mind is not None:
                    rec = mind.perceive(JOINT, seq, round(sim.time, 6), reading)
                    records.append(rec)
                    if first_warning_s is None and rec["warning"] != "none":
                        first_warning_s = rec["time"]
                    if stop_s is None and rec["stop_now"]:
                        stop_s = rec["time"]
                    if stiffened_s is None and any(
                            a["name"] in ("body.set_stiffness", "nao.set_stiffness")
                            and a["args"][1] >= 0.9 for a in rec["actions"]):
                        stiffened_s = rec["time"]
                    if db is not None:
                        db.record(run_id, rec, cycles)
                        cycles.clear()
                    if on_record is not None:
                        on_record(rec)
            elif agent is not None and agent.feedback:
                agent.run_until_idle()  # completed actions let the plans go on
            if human.released_at is not None and \
                    sim.time > human.released_at + human.release + ep.settle_s:
                break
            if on_progress is not None:
                on_progress(min(1.0, sim.time / horizon))
    finally:
        if ep.mind:
            plugin.attach(None)
    wall = time.perf_counter() - wall
    if on_progress is not None:
        on_progress(1.0)
    if db is not None and run_id is not None:
        db.finish_run(run_id, "halted" if stop_s is not None else "completed",
                      next((r["seq"] for r in records if r["stop_now"]), None))
    summary = {
        "scenario": ep.scenario, "seed": ep.seed, "model": ep.model, "mind": ep.mind,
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
        "person_let_go_s": human.released_at,
        "peak_elbow_rad": peak,
        "sim_time_s": sim.time,
        "wall_time_s": wall,
        "real_time_factor": sim.time / wall if wall > 0 else math.inf,
        "readings": seq,
        "run_id": run_id,
    }
    return Outcome(summary, records, angles, path)
