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
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Optional

import pybullet as p

from asaf_bdi.asaf.config import (apply_booster, booster_for, from_program, thesis_figures,
                                  thesis_initial_cdvs)
from asaf_bdi.asaf.mind import RobotMind
from asaf_bdi.asaf.regions import pain_region
from asaf_bdi.core import collector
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
    # the Observer's Pain Matrix Booster, instead of its plan's: a number or predicted_advance
    booster: Optional[str] = None
    # the Observer's initial consciousness direction, set at the initiation stage; None:
    # the thesis's for this model and direction (2 for SPD, 95 and 119 for the Pain Matrix)
    cdv: Optional[int] = None


@dataclass
class EmpathyOutcome:
    summary: dict
    observer: list = field(default_factory=list)  # reading records
    mediator: list = field(default_factory=list)
    calibration: Optional[dict] = None
    path: list = field(default_factory=list)  # (time, true shoulder angle) at every frame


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
           exteroceptive: bool, society: Society, predictor: str, booster=None, cdv=None):
    program = load(shipped("plans", plan), registry).raise_on_errors()
    agent = Agent(program, registry, seed=seed, name=name)
    society.join(agent)
    config = apply_booster(from_program(agent.program, model), booster)
    config.limits = sensor_limits(cfg, "v3.2", cfg["empathy"]["projection_tolerance"])
    return agent, RobotMind(agent, config, predictor=predictor, exteroceptive=exteroceptive,
                            sampling_s=period, cdv=cdv)


def initial_cdv(er: EmpathyRun) -> Optional[int]:
    """The Observer's CDV at the initiation stage: the run's, else the thesis's."""
    if er.cdv is not None:
        return er.cdv
    trial = f"empathy-{'spd' if er.model == 'spd' else 'pm'}-{er.direction}"
    return thesis_initial_cdvs().get(trial)


class _Push:
    """The person holding the Mediator's fingertips, drawn from the run's seed: the same
    push for a run and for its unattended twin."""

    def __init__(self, er: EmpathyRun, emp: dict):
        rng = random.Random(f"empathy-{er.direction}-{er.seed}")
        self.profile = PushProfile.draw({**emp["human"], "directions": [er.direction]}, rng)
        self.human = Human(self.profile, emp["human"], rng)
        self.sign = -1.0 if er.direction == "up" else 1.0
        self.horizon = (self.profile.onset_s + self.profile.duration_s + self.human.release
                        + er.settle_s)

    def step(self, med: ArmSim) -> None:
        force = pos = None
        if med.time >= self.profile.onset_s:
            pos, vel, t = med.push_frame(JOINT)
            force = self.human.force(med.time, tuple(self.sign * x for x in t), vel, med.dt)
        med.step(force, at=pos)

    def inside(self, angle: float, threshold: float) -> bool:
        return self.sign * angle > abs(threshold)


def unattended_entry(er: EmpathyRun, world: World, threshold: float) -> Optional[float]:
    """When the same push would take the Mediator's shoulder past ``threshold`` if nobody
    responded (no Observer, no Mediator mind, the person never told to stop): what a
    decision is measured against."""
    push = _Push(er, world.emp)
    world.pose(0.0)
    med = world.mediator
    while med.time < push.horizon:
        push.step(med)
        if push.inside(med.angle(JOINT), threshold):
            return med.time
    return None


def run(er: EmpathyRun, gui: bool = False, db=None, world: Optional[World] = None,
        registry=None) -> EmpathyOutcome:
    """One run; ``world`` (reused across runs, with its robot.yaml contents) saves the
    set-up time."""
    cfg = world.cfg if world is not None else load_config()
    emp = cfg["empathy"]
    if er.direction not in ("up", "down"):
        raise ValueError(f"direction must be up or down, not {er.direction!r}")
    if er.setting not in SETTINGS:
        raise ValueError(f"setting must be empathy or self-reflection, not {er.setting!r}")
    booster_for(er.model, er.booster)  # a bad Booster is the caller's error, before any work
    own_world = world is None
    world = world or World(cfg, gui)
    registry = registry or build_registry(["nao"])
    steady = False  # the collector set for the interaction (core/collector.py)
    try:
        period = float(emp["camera"]["period_s"])
        society = Society()
        plan = "observer_empathy.plan" if er.setting == "empathy" else "observer.plan"
        # 1. initiation stage: the Observer's awareness region (its CDV) and the faulty
        # regions of both robots (Table 6.66, asaf.plan), then the camera's calibration
        obs_agent, obs_mind = _agent(registry, plan, "observer", er.model, er.seed, cfg, period,
                                     True, society, er.predictor, er.booster, initial_cdv(er))
        med_agent, med_mind = _agent(registry, "mediator.plan", "mediator", er.model, er.seed,
                                     cfg, period, False, society, er.predictor)
        med_region = med_mind.config.region(JOINT)  # the Mediator's own faulty region
        entry_at = (med_region.negative if er.direction == "up" else med_region.positive).low
        region = obs_mind.config.region(JOINT)  # what the Observer believes of it
        would_enter = unattended_entry(er, world, entry_at)
        cal = world.calibrate()
        initiation = {"observer_cdv": obs_agent.value_of("cdv"),
                      "observer_region": obs_agent.value_of("attention"),
                      "faulty_regions": {name: asdict(mind.config.region(JOINT))
                                         for name, mind in (("observer", obs_mind),
                                                            ("mediator", med_mind))}}
        if db is not None:
            db.store_calibration("observer-camera", cal.as_dict())
            db.store_calibration("empathy-initiation", initiation)
        # 2. interaction
        push = _Push(er, emp)
        world.pose(0.0)
        med = world.mediator
        human = push.human
        plugin.attach(med, bodies={"mediator": med, "observer": world.observer})
        encoder = JointSensor(med, JOINT, int(cfg["sensor"]["bits"]), 0.0,
                              random.Random(f"encoder-{er.seed}"))
        observer_recs, mediator_recs, path = [], [], []
        entry_s = stop_s = told_s = stop_angle = None
        errors, wrong_region, frame_costs = [], 0, []
        seq, next_frame = 0, 0.0
        heard = None
        looking = True
        collector.begin()  # the setup's objects out of the collector's walks
        steady = True
        while med.time < push.horizon:
            push.step(med)
            plugin.tick(med.time)
            angle = med.angle(JOINT)
            if entry_s is None and push.inside(angle, entry_at):
                entry_s = med.time
            if heard is not None and human.released_at is None and \
                    med.time >= heard + float(emp["human"]["reaction_s"]):
                human.released_at = med.time  # the person heard "Stop now" and lets go
            if med.time + 1e-9 >= next_frame:
                next_frame += period
                seq += 1
                path.append((round(med.time, 6), angle))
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
                        stop_s, stop_angle = rec["time"], angle
                        heard = med.time
                        looking = False  # its attention is on helping now, not watching
                own = encoder.read()
                mrec = med_mind.perceive(JOINT, seq, round(med.time, 6), own)
                mediator_recs.append(mrec)
                if any(a["name"] == "body.set_stiffness" for a in mrec["actions"]) and told_s is None:
                    told_s = mrec["time"]
                if projected is not None:  # how well the Observer sees the Mediator's arm
                    errors.append(projected - own)
                    if pain_region(projected, region) != pain_region(own, region):
                        wrong_region += 1
            for agent in (obs_agent, med_agent):
                if agent.feedback or agent.inbox:
                    agent.run_until_idle()
            if human.released_at is not None and \
                    med.time > human.released_at + human.release + er.settle_s:
                break
        rms = math.sqrt(sum(e * e for e in errors) / len(errors)) if errors else None
        profile = push.profile
        summary = {
            "direction": er.direction, "model": er.model, "seed": er.seed, "setting": er.setting,
            "predictor": er.predictor, "booster": (obs_mind.config.booster.describe()
                                                   if er.model == "pain_matrix" else None),
            "light": er.light, "calibration_rms_rad": cal.rms_rad,
            "observer_initial_cdv": initiation["observer_cdv"],
            "observer_initial_region": initiation["observer_region"],
            "projection_rms_rad": rms,
            "projection_max_rad": max(abs(e) for e in errors) if errors else None,
            "wrong_region_frames": wrong_region, "frames": len(observer_recs),
            "special_frames": sum(1 for r in observer_recs if r["belief"] == "special"),
            "observer_first_warning_s": next((r["time"] for r in observer_recs
                                              if r["warning"] != "none"), None),
            "observer_stop_s": stop_s,
            "mediator_angle_at_stop_rad": stop_angle,
            "mediator_resisted_s": told_s,
            "mediator_faulty_entry_s": entry_s,
            "unattended_entry_s": would_enter,
            "lead_s": (would_enter - stop_s if would_enter is not None and stop_s is not None
                       else None),
            "faulty_region_rad": push.sign * entry_at,
            "frame_cost_ms_median": statistics.median(frame_costs) * 1e3 if frame_costs else None,
            "push": {"peak_force_n": profile.peak_force_n, "speed_m_s": profile.speed_m_s,
                     "onset_s": profile.onset_s},
            # Tables 6.69-6.70: each robot's data cycles (its mind's reasoning cycles) by
            # the Observer's decision, and the empathy delay: from the Observer's Stop Now
            # to the Mediator's arm resisting
            "observer_data_cycles": _cycles_until(observer_recs, stop_s),
            "mediator_data_cycles": _cycles_until(mediator_recs, stop_s),
            "empathy_delay_ms": ((told_s - stop_s) * 1e3 if told_s is not None
                                 and stop_s is not None else None),
        }
        return EmpathyOutcome(summary, observer_recs, mediator_recs, cal.as_dict(), path)
    finally:
        if steady:
            collector.end()
        plugin.attach(None)
        if own_world:
            world.close()


def _cycles_until(records: list, until: Optional[float]) -> int:
    """The reasoning cycles a mind ran over its readings up to ``until`` (all, if None)."""
    return sum(r.get("cycles", 0) for r in records if until is None or r["time"] <= until)


def data_cycles(outcome: "EmpathyOutcome", rows: int = 8) -> str:
    """The ``rows`` camera frames up to the Observer's Stop Now (the last ones of the run
    when it never decided), laid out as the thesis's Tables 6.69-6.70: for each, the
    Mediator's data cycle (its mind's reasoning cycles so far) and its own sensor, the
    Observer's data cycle, its projection and its first prediction; then both robots'
    totals, and the thesis's own figures for the same direction."""
    s = outcome.summary
    lines = [f"{'N':>3} | {'Mediator: data cycle':>20} {'data':>9} | "
             f"{'Observer: data cycle':>20} {'data':>9} {'prediction':>10}"]
    med_at = {}
    for r in outcome.mediator:
        med_at[r["time"]] = r
    obs = outcome.observer
    end = next((i + 1 for i, r in enumerate(obs) if r["stop_now"]), len(obs))
    for i, o in enumerate(obs[max(0, end - rows):end], max(0, end - rows) + 1):
        m = med_at.get(o["time"])
        first = o["predictions"][0]["value"] if o["predictions"] else None
        ov = "special" if o["belief"] == "special" else f"{o['value']:+.4f}"
        lines.append(f"{i:>3} | {_cycles_until(outcome.mediator, o['time']):>20} "
                     f"{(m['value'] if m else float('nan')):+9.4f} | "
                     f"{_cycles_until(outcome.observer, o['time']):>20} {ov:>9} "
                     + (f"{first:+10.3f}" if first is not None else f"{'-':>10}"))
    delay = s.get("empathy_delay_ms")
    lines.append(f"by the Observer's Stop Now: the Mediator {s['mediator_data_cycles']} data "
                 f"cycles, the Observer {s['observer_data_cycles']}; empathy delay "
                 + ("none (the Mediator never resisted)" if delay is None else f"{delay:.2f} ms"))
    printed = thesis_figures()
    thesis = (printed.get("empathy_data_cycles") or {}).get(s["direction"])
    if thesis:
        lines.append(f"the thesis ({thesis['table']}): the Mediator's data cycles "
                     f"{', '.join(str(c) for c in thesis['mediator_cycles'] if c is not None)}"
                     f" ({thesis['mediator_total']} in all), the Observer's "
                     f"{thesis['observer_total']}; empathy delays reported: "
                     f"{', '.join(str(d) for d in printed['empathy_delays'])} "
                     f"(no unit printed)")
    return "\n".join(lines)


def _save_frame(folder: Path, seq: int, rgb) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    folder.mkdir(parents=True, exist_ok=True)
    plt.imsave(folder / f"frame-{seq:04d}.png", rgb)


def timeline(outcome: EmpathyOutcome, around: int = 3) -> str:
    """The Observer's and the Mediator's cycles side by side (Tables 6.69-6.70): the
    frames around the first warning, the Observer's decision and the Mediator's
    resistance, with "..." where frames are left out."""
    head = (f"{'N':>4} | {'Observer: projected':>19} {'belief':>8} {'warning':>11} "
            f"{'actions':<28} | {'Mediator: own':>13} {'warning':>11} actions")
    lines = [head, "-" * len(head)]
    obs, med = outcome.observer, outcome.mediator
    keys = [next((i for i, r in enumerate(obs) if r["warning"] != "none"), None),
            next((i for i, r in enumerate(obs) if r["stop_now"]), None),
            next((i for i, r in enumerate(med) if r["actions"]), None)]
    keys = sorted({k for k in keys if k is not None}) or [len(med) - 1]
    shown = sorted({i for k in keys for i in range(k - around, k + around + 1)
                    if 0 <= i < len(med)})
    last = None
    for i in shown:
        if last is not None and i > last + 1:
            lines.append(f"{'...':>4} |")
        last = i
        o = obs[i] if i < len(obs) else None
        m = med[i]
        ov = "-" if o is None else ("special" if o["belief"] == "special" else f"{o['value']:+.4f}")
        lines.append(
            f"{m['seq']:>4} | {ov:>19} {(o or {}).get('belief', '-'):>8} "
            f"{(o or {}).get('warning', '-'):>11} "
            f"{', '.join(a['name'] for a in (o or {}).get('actions', [])) or '-':<28} | "
            f"{m['value']:+13.4f} {m['warning']:>11} "
            f"{', '.join(a['name'] for a in m['actions']) or '-'}")
    return "\n".join(lines)


VARIANTS = (("spd", None), ("pain_matrix", None), ("pain_matrix", "0.000787"))


def summarise(outs: list, model: str, direction: str) -> dict:
    """One benchmark row from the summaries of runs of one model and direction."""
    runs = len(outs)
    entered = [s for s in outs if s["mediator_faulty_entry_s"] is not None]
    late = sum(1 for s in entered if s["observer_stop_s"] is None
               or s["observer_stop_s"] >= s["mediator_faulty_entry_s"])
    decided = [s for s in outs if s["observer_stop_s"] is not None]
    leads = [s["lead_s"] for s in decided if s["lead_s"] is not None]
    margins = [abs(s["faulty_region_rad"]) - abs(s["mediator_angle_at_stop_rad"]) for s in decided]
    return {"model": model, "booster": outs[0]["booster"], "direction": direction, "runs": runs,
            "would_enter": sum(1 for s in outs if s["unattended_entry_s"] is not None),
            "decided": len(decided),
            "stop_before_entry": runs - late,
            "stop_after_entry_or_never": late,
            "mediator_entered": len(entered),
            "decided_without_danger": sum(1 for s in decided if s["unattended_entry_s"] is None),
            "lead_s_median": statistics.median(leads) if leads else None,
            "lead_s_min": min(leads) if leads else None,
            "margin_rad_min": min(margins) if margins else None,
            "projection_rms_rad": max(s["projection_rms_rad"] for s in outs),
            "projection_max_rad": max(s["projection_max_rad"] for s in outs),
            "wrong_region_frames": sum(s["wrong_region_frames"] for s in outs),
            "special_frames": sum(s["special_frames"] for s in outs),
            "frame_cost_ms_median": statistics.median(s["frame_cost_ms_median"] for s in outs),
            "empathy_delay_ms_median": _median([s["empathy_delay_ms"] for s in outs
                                                if s["empathy_delay_ms"] is not None]),
            "mediator_data_cycles_median": _median([s["mediator_data_cycles"] for s in decided]),
            "observer_data_cycles_median": _median([s["observer_data_cycles"] for s in decided])}


def _median(values: list):
    return statistics.median(values) if values else None


_WORLD: dict = {}  # this process's world and registry, for the benchmark's runs


def empathy_summary(spec: dict) -> dict:
    """One empathy run's summary (a job of asaf_bdi.parallel): ``spec`` holds EmpathyRun's
    fields."""
    if not _WORLD:
        _WORLD["world"], _WORLD["registry"] = World(load_config()), build_registry(["nao"])
    return run(EmpathyRun(**spec), world=_WORLD["world"], registry=_WORLD["registry"]).summary


def _close_world() -> None:
    world = _WORLD.pop("world", None)
    _WORLD.clear()
    if world is not None:
        world.close()


def bench(runs: int = 50, seed: int = 0, as_json: bool = False, stream=None,
          model: Optional[str] = None, booster: Optional[str] = None,
          out: Optional[Path] = None, runner=None) -> list[dict]:
    """``runs`` seeded runs per (model, Booster) variant and direction: all of VARIANTS,
    those of ``model``, or the Pain Matrix with ``booster``. The target: the Observer
    decides Stop Now before the Mediator's shoulder enters its faulty region. Each run is
    also measured against its unattended twin (the same push, nobody responding): how
    many pushes would have entered, and how long before that the Observer decided (the
    lead). ``out``: write empathy.json and empathy.md there."""
    import json
    import sys
    stream = stream or sys.stdout
    if booster is not None:
        booster_for(model or "pain_matrix", booster)  # refused before the world is built
        variants = (("pain_matrix", booster),)
    else:
        variants = tuple(v for v in VARIANTS if model in (None, v[0]))
    from asaf_bdi.parallel import Serial
    runner = runner or Serial()
    rows = []
    try:
        for model, booster in variants:
            for direction in ("up", "down"):
                outs = runner.map(empathy_summary, [
                    {"direction": direction, "model": model, "seed": seed + i,
                     "booster": booster} for i in range(runs)])
                row = summarise(outs, model, direction)
                rows.append(row)
                if as_json:
                    print(json.dumps(row), file=stream, flush=True)
                else:
                    print(f"  {model} (Booster {row['booster']}) {direction}: "
                          f"{row['stop_before_entry']}/{runs} in time", file=sys.stderr, flush=True)
    finally:
        _close_world()
    if not as_json:
        print(bench_table(rows), file=stream)
    if out is not None:
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        (out / "empathy.json").write_text(json.dumps(rows, indent=2))
        (out / "empathy.md").write_text(bench_table(rows) + "\n")
    return rows


def bench_table(rows: list) -> str:
    def s(v, f="{:.2f}"):
        return "-" if v is None else f.format(v)
    head = ("| model | Booster | direction | in time | would enter | decided | lead median | "
            "lead min | margin min | projection RMS (worst run) | projection max | "
            "wrong-region frames | frame cost (median) | empathy delay (median) | "
            "data cycles by Stop Now, Mediator / Observer (median) |")
    lines = [head, "|" + "---|" * head.count(" | ") + "---|"]
    for r in rows:
        lines.append(
            f"| {r['model']} | {r['booster'] or '-'} | {r['direction']} | "
            f"{r['stop_before_entry']}/{r['runs']} | {r['would_enter']} | {r['decided']} | "
            f"{s(r['lead_s_median'])} s | {s(r['lead_s_min'])} s | "
            f"{s(r['margin_rad_min'], '{:+.3f}')} rad | {r['projection_rms_rad']:.4f} rad | "
            f"{r['projection_max_rad']:.4f} rad | {r['wrong_region_frames']} | "
            f"{r['frame_cost_ms_median']:.2f} ms | {s(r.get('empathy_delay_ms_median'))} ms | "
            f"{s(r.get('mediator_data_cycles_median'), '{:g}')} / "
            f"{s(r.get('observer_data_cycles_median'), '{:g}')} |")
    return "\n".join(lines)
