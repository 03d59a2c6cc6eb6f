"""The empathy scenario (Sec. 3.5, 5.2.2, 6.3): a person moves the Mediator's arm up or
down by its fingertips while the Observer watches the red marker on its hand.

1. Calibration stage: the faulty regions of both robots (Table 6.66, in asaf.plan) and
   the Observer's camera against the Mediator's arm from a few known poses.
2. Interaction: every camera frame is rendered offscreen, the marker found and
   back-projected to the Mediator's shoulder angle: an exteroceptive belief of the
   Observer's own ASAF. The Mediator runs the framework on its own shoulder sensor,
   without consciousness direction. In the empathy setting the Observer's Stop Now
   tells the Mediator to resist (a message event) and walks towards the scene.
"""

from __future__ import annotations

import math
import random
import statistics
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

import pybullet as p

from asaf_bdi.asaf.config import from_program
from asaf_bdi.asaf.mind import RobotMind
from asaf_bdi.asaf.regions import pain_region
from asaf_bdi.core.agent import Agent
from asaf_bdi.plugins.agents import Society
from asaf_bdi.plugins.discovery import build_registry
from asaf_bdi.program import load
from asaf_bdi.resources import shipped

from . import load_config, plugin, sensor_limits
from .perception import Camera, calibrate, draw_marker, find_marker
from .sim import ArmSim, Human, JointSensor, PushProfile

JOINT = "RShoulderPitch"
SETTINGS = ("empathy", "self-reflection")


@dataclass
class EmpathyRun:
    direction: str = "up"  # up: the arm raised (negative pitch); down: lowered
    model: str = "spd"
    seed: int = 0
    setting: str = "empathy"
    light: str = "default"
    # The thesis's rule fixes the direction of motion when prediction starts: an Observer
    # watching an arm at rest cannot know which way it will be moved, and a shoulder can
    # be hurt both ways, so the empathy runs predict with signed steps by default.
    predictor: str = "velocity"
    frames_dir: Optional[Path] = None  # save camera frames with the marker drawn
    settle_s: float = 0.5


@dataclass
class EmpathyOutcome:
    summary: dict
    observer: list = field(default_factory=list)  # reading records
    mediator: list = field(default_factory=list)
    calibration: Optional[dict] = None


class World:
    """Two NAO arms in one PyBullet world and the Observer's camera."""

    def __init__(self, cfg: dict, gui: bool = False):
        emp = cfg["empathy"]
        self.cfg, self.emp = cfg, emp
        self.mediator = ArmSim(cfg, "v3.2", gui=gui)
        self.observer = ArmSim(cfg, "v3.2", client=self.mediator.client,
                               base=tuple(emp["observer_base"]), yaw=float(emp["observer_yaw"]))
        self.camera = Camera(emp["camera"], self.mediator.client)
        self.plane_y = -cfg["models"]["v3.2"]["arm"]["shoulder_offset_y"]

    def pose(self, pitch: float) -> None:
        pose = dict(self.emp["mediator_pose"])
        pose[JOINT] = pitch
        self.mediator.reset(pose, self.emp["mediator_stiffness"])
        self.observer.reset(self.cfg["initial_pose"], self.cfg["collaborative_stiffness"])
        p.resetBasePositionAndOrientation(
            self.observer.body, self.observer.base,
            p.getQuaternionFromEuler((0, 0, float(self.emp["observer_yaw"]))),
            physicsClientId=self.mediator.client)

    def look(self, light: str):
        """One frame: (rgb, marker centre or None, projected shoulder angle or None)."""
        rgb = self.camera.render(self.emp["lighting"][light])
        centre = find_marker(rgb, self.emp["marker_rule"])
        return rgb, centre

    def calibrate(self, light: str = "default"):
        points, angles = [], []
        for pitch in self.emp["calibration_poses"]:
            self.pose(pitch)
            _, centre = self.look(light)
            if centre is None:
                continue
            points.append(self.camera.on_plane_y(centre[0], centre[1], self.plane_y))
            angles.append(pitch)
        if len(points) < 3:
            raise RuntimeError("calibration failed: the marker was seen in fewer than 3 poses")
        return calibrate(points, angles, self.plane_y)

    def close(self) -> None:
        self.observer.close()
        self.mediator.close()


def _agent(registry, plan: str, name: str, model: str, seed: int, cfg: dict, period: float,
           exteroceptive: bool, society: Society, predictor: str):
    program = load(shipped("plans", plan), registry).raise_on_errors()
    agent = Agent(program, registry, seed=seed, name=name)
    society.join(agent)
    config = from_program(agent.program, model)
    config.limits = sensor_limits(cfg, "v3.2", cfg["empathy"]["projection_tolerance"])
    return agent, RobotMind(agent, config, predictor=predictor, exteroceptive=exteroceptive,
                            sampling_s=period)


def run(er: EmpathyRun, gui: bool = False, db=None, world: Optional[World] = None,
        registry=None) -> EmpathyOutcome:
    cfg = load_config()
    emp = cfg["empathy"]
    if er.direction not in ("up", "down"):
        raise ValueError(f"direction must be up or down, not {er.direction!r}")
    if er.setting not in SETTINGS:
        raise ValueError(f"setting must be empathy or self-reflection, not {er.setting!r}")
    own_world = world is None
    world = world or World(cfg, gui)
    registry = registry or build_registry(["nao"])
    try:
        # 1. calibration stage
        cal = world.calibrate()
        if db is not None:
            db.store_calibration("observer-camera", cal.as_dict())
        # 2. interaction
        rng = random.Random(f"empathy-{er.direction}-{er.seed}")
        profile = PushProfile.draw({**emp["human"], "directions": [er.direction]}, rng)
        world.pose(0.0)
        med = world.mediator
        human = Human(profile, emp["human"], rng)
        sign = -1.0 if er.direction == "up" else 1.0
        period = float(emp["camera"]["period_s"])
        society = Society()
        plan = "observer_empathy.plan" if er.setting == "empathy" else "observer.plan"
        obs_agent, obs_mind = _agent(registry, plan, "observer", er.model, er.seed, cfg, period,
                                     True, society, er.predictor)
        med_agent, med_mind = _agent(registry, "mediator.plan", "mediator", er.model, er.seed,
                                     cfg, period, False, society, er.predictor)
        plugin.attach(med, bodies={"mediator": med, "observer": world.observer})
        encoder = JointSensor(med, JOINT, int(cfg["sensor"]["bits"]), 0.0,
                              random.Random(f"encoder-{er.seed}"))
        low = obs_mind.config.region(JOINT)
        side = low.negative if er.direction == "up" else low.positive
        entry_at = side.low
        observer_recs, mediator_recs = [], []
        entry_s = stop_s = told_s = None
        errors, wrong_region, frame_costs = [], 0, []
        seq, next_frame = 0, 0.0
        horizon = profile.onset_s + profile.duration_s + human.release + er.settle_s
        heard = None
        looking = True
        while med.time < horizon:
            force = None
            if med.time >= profile.onset_s:
                pos, vel = med.marker_state()
                t = med.arc_tangent(pos, JOINT)
                force = human.force(med.time, tuple(sign * x for x in t), vel, med.dt)
            med.step(force)
            plugin.tick(med.time)
            angle = med.angle(JOINT)
            if entry_s is None and sign * angle > abs(entry_at):
                entry_s = med.time
            if heard is not None and human.released_at is None and \
                    med.time >= heard + float(emp["human"]["reaction_s"]):
                human.released_at = med.time  # the person heard "Stop now" and lets go
            if med.time + 1e-9 >= next_frame:
                next_frame += period
                seq += 1
                t0 = time.perf_counter()
                projected = None
                if looking:
                    rgb, centre = world.look(er.light)
                    if centre is not None:
                        projected = cal.angle(world.camera.on_plane_y(centre[0], centre[1],
                                                                      world.plane_y))
                    rec = obs_mind.perceive(JOINT, seq, round(med.time, 6), projected)
                    frame_costs.append(time.perf_counter() - t0)
                    if er.frames_dir is not None and (seq % 5 == 1 or rec["stop_now"]):
                        _save_frame(er.frames_dir, seq, draw_marker(rgb, centre))
                    observer_recs.append(rec)
                    if rec["stop_now"] and stop_s is None:
                        stop_s = rec["time"]
                        heard = med.time
                        looking = False  # its attention is on helping now, not watching
                own = encoder.read()
                mrec = med_mind.perceive(JOINT, seq, round(med.time, 6), own)
                mediator_recs.append(mrec)
                if any(a["name"] == "body.set_stiffness" for a in mrec["actions"]) and told_s is None:
                    told_s = mrec["time"]
                if projected is not None:  # how well the Observer sees the Mediator's arm
                    errors.append(projected - own)
                    region = obs_mind.config.region(JOINT)
                    if pain_region(projected, region) != pain_region(own, region):
                        wrong_region += 1
            for agent in (obs_agent, med_agent):
                if agent.feedback or agent.inbox:
                    agent.run_until_idle()
            if human.released_at is not None and med.time > human.released_at + human.release + er.settle_s:
                break
        rms = math.sqrt(sum(e * e for e in errors) / len(errors)) if errors else None
        summary = {
            "direction": er.direction, "model": er.model, "seed": er.seed, "setting": er.setting,
            "predictor": er.predictor,
            "light": er.light, "calibration_rms_rad": cal.rms_rad,
            "projection_rms_rad": rms,
            "projection_max_rad": max(abs(e) for e in errors) if errors else None,
            "wrong_region_frames": wrong_region, "frames": len(observer_recs),
            "special_frames": sum(1 for r in observer_recs if r["belief"] == "special"),
            "observer_first_warning_s": next((r["time"] for r in observer_recs
                                              if r["warning"] != "none"), None),
            "observer_stop_s": stop_s,
            "mediator_resisted_s": told_s,
            "mediator_faulty_entry_s": entry_s,
            "faulty_region_rad": -abs(entry_at) if er.direction == "up" else abs(entry_at),
            "frame_cost_ms_median": statistics.median(frame_costs) * 1e3 if frame_costs else None,
            "push": {"peak_force_n": profile.peak_force_n, "speed_m_s": profile.speed_m_s,
                     "onset_s": profile.onset_s},
        }
        return EmpathyOutcome(summary, observer_recs, mediator_recs, cal.as_dict())
    finally:
        plugin.attach(None)
        if own_world:
            world.close()


def _save_frame(folder: Path, seq: int, rgb) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    folder.mkdir(parents=True, exist_ok=True)
    plt.imsave(folder / f"frame-{seq:04d}.png", rgb)


def timeline(outcome: EmpathyOutcome, rows: int = 14) -> str:
    """The Observer's and the Mediator's cycles side by side (Tables 6.69-6.70)."""
    head = (f"{'N':>4} | {'Observer: projected':>19} {'belief':>8} {'warning':>11} "
            f"{'actions':<28} | {'Mediator: own':>13} {'warning':>11} actions")
    lines = [head, "-" * len(head)]
    obs, med = outcome.observer, outcome.mediator
    events = [i for i, r in enumerate(obs) if r["warning"] != "none" or r["actions"]] or [len(obs) - 1]
    start = max(0, events[0] - rows // 2)
    for i in range(start, min(len(med), start + rows)):
        o = obs[i] if i < len(obs) else None
        m = med[i]
        ov = "-" if o is None else ("special" if o["belief"] == "special" else f"{o['value']:+.4f}")
        lines.append(
            f"{m['seq']:>4} | {ov:>19} {(o or {}).get('belief', '-'):>8} "
            f"{(o or {}).get('warning', '-'):>11} "
            f"{', '.join(a['name'] for a in (o or {}).get('actions', [])) or '-':<28} | "
            f"{m['value']:+13.4f} {m['warning']:>11} {', '.join(a['name'] for a in m['actions']) or '-'}")
    return "\n".join(lines)


def bench(runs: int = 50, seed: int = 0, as_json: bool = False, stream=None) -> list[dict]:
    import json
    import sys
    stream = stream or sys.stdout
    cfg = load_config()
    world = World(cfg)
    registry = build_registry(["nao"])
    rows = []
    try:
        for model in ("spd", "pain_matrix"):
            for direction in ("up", "down"):
                outs = [run(EmpathyRun(direction, model, seed + i), world=world, registry=registry)
                        .summary for i in range(runs)]
                entered = [s for s in outs if s["mediator_faulty_entry_s"] is not None]
                late = sum(1 for s in entered if s["observer_stop_s"] is None
                           or s["observer_stop_s"] >= s["mediator_faulty_entry_s"])
                quiet = sum(1 for s in outs if s["observer_stop_s"] is None
                            and s["mediator_faulty_entry_s"] is None)
                row = {"model": model, "direction": direction, "runs": runs,
                       "stop_before_entry": runs - late,
                       "stop_after_entry_or_never": late,
                       "no_danger": quiet,
                       "projection_rms_rad": max(s["projection_rms_rad"] for s in outs),
                       "projection_max_rad": max(s["projection_max_rad"] for s in outs),
                       "wrong_region_frames": sum(s["wrong_region_frames"] for s in outs),
                       "special_frames": sum(s["special_frames"] for s in outs),
                       "frame_cost_ms_median": statistics.median(s["frame_cost_ms_median"]
                                                                 for s in outs),
                       "mediator_entered": len(entered)}
                rows.append(row)
                if as_json:
                    print(json.dumps(row), file=stream, flush=True)
    finally:
        world.close()
    if not as_json:
        print(f"\n{'model':>11} {'dir':>4} {'runs':>5} {'decided in time':>16} {'no danger':>10} "
              f"{'proj. RMS (worst run)':>22} {'proj. max':>10} {'wrong region':>13} "
              f"{'frame cost':>11}", file=stream)
        for r in rows:
            print(f"{r['model']:>11} {r['direction']:>4} {r['runs']:>5} "
                  f"{r['stop_before_entry']:>11}/{r['runs']:<4} {r['no_danger']:>10} "
                  f"{r['projection_rms_rad']:>18.4f} rad "
                  f"{r['projection_max_rad']:>6.4f} rad {r['wrong_region_frames']:>13} "
                  f"{r['frame_cost_ms_median']:>8.2f} ms", file=stream)
    return rows
