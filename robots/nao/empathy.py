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
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Optional

import pybullet as p

from asaf_bdi.asaf.config import booster_for, thesis_figures, thesis_initial_cdvs
from asaf_bdi.asaf.regions import pain_region
from asaf_bdi.plugins import protocol
from asaf_bdi.resources import shipped

from . import load_config, plugin, sensor_limits
from .perception import Camera, calibrate, draw_marker, find_marker
from .scenario import STIFFENING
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


def check(er: EmpathyRun) -> None:
    """A run's settings, refused (ValueError, ConfigError) before any work."""
    if er.direction not in ("up", "down"):
        raise ValueError(f"direction must be up or down, not {er.direction!r}")
    if er.setting not in SETTINGS:
        raise ValueError(f"setting must be empathy or self-reflection, not {er.setting!r}")
    booster_for(er.model, er.booster)  # a bad Booster is the caller's error


def empathy_mind(er: EmpathyRun):
    """The mind a run asks for (episode.Mind): its model, predictor, Booster and the
    Observer's initial CDV."""
    from asaf_bdi.plugins import episode
    return episode.Mind(model=er.model, predictor=er.predictor, booster=er.booster,
                        cdv=initial_cdv(er))


class Scene(protocol.Environment):
    """What the empathy scene's environments share, simulated and over NAOqi: its two
    minds and their configuration. ``er`` (EmpathyRun), ``cfg`` and ``emp`` are set by
    the subclass."""

    robot = "nao"
    scenario = "empathy"
    stiffening = STIFFENING

    def minds(self, mind) -> list:
        """The two minds of the scene, made from the one asked for: the Observer
        (exteroceptive, on its setting's plan, the Booster and CDV asked for) and the
        Mediator (on its own shoulder, no consciousness direction, its plan's Booster)."""
        plan = "observer_empathy.plan" if self.er.setting == "empathy" else "observer.plan"
        observer = replace(mind, name="observer", plan=str(shipped("plans", plan)),
                           exteroceptive=True)
        mediator = replace(mind, name="mediator", plan=str(shipped("plans", "mediator.plan")),
                           exteroceptive=False, booster=None, cdv=None)
        return [observer, mediator]

    def configure(self, config, mind=None) -> None:
        """Each mind sees the arm within the projection's tolerance of its range; the
        configurations are kept by mind (the faulty regions each one holds)."""
        config.limits = sensor_limits(self.cfg, "v3.2", self.emp["projection_tolerance"])
        self.configs[mind.name] = config

    def camera_evidence(self, rms_rad: float) -> None:
        """The exteroceptive terms of Eq. 3.2-3.3 that a mind's plan asks the camera for
        (``param booster_exteroceptive = camera;``), from the calibration's projection
        error: the Pain Originator counts only what the camera vouches for (minus the
        error), and the Signal Distributor, comparing with the camera's data, takes it
        back (plus the error): the Matrix is primed only by evidence beyond the camera's
        error, at the level the projection shows (docs/rules.md, section 8)."""
        for config in self.configs.values():
            po, sd = config.extero_camera
            if po or sd:
                config.extero = (-rms_rad if po else config.extero[0],
                                 rms_rad if sd else config.extero[1])


class EmpathyEnvironment(Scene):
    """One empathy run as the episode loop's environment (protocol.Environment): the two
    arms and the Observer's camera (``World``), the person moving the Mediator's arm, and
    two minds (``minds``): the Observer on the marker's back-projection, the Mediator on
    its own shoulder sensor. Each camera frame gives both their readings; the step after
    a frame lets them answer what came in (messages, completed actions). The person lets
    go once they have heard the Observer say Stop Now (its alert, as it is said), and the
    Observer stops watching then: its attention is on helping."""

    def __init__(self, er: EmpathyRun, world: World):
        check(er)
        self.er, self.world = er, world
        self.cfg, self.emp = world.cfg, world.emp
        self.seed, self.joint, self.joints = er.seed, JOINT, (JOINT,)
        self.period_s = float(self.emp["camera"]["period_s"])
        self.noise_std = 0.0
        self.source = f"sim:empathy-{er.direction}"
        self.angles: list = []
        self.path: list = []  # (time, true shoulder angle) at every frame
        self.agents: dict = {}
        self.configs: dict = {}  # mind name -> its configuration

    def describe(self) -> dict:
        return {"robot": "two NAO v3.2 (Observer, Mediator)", "nao_model": "v3.2",
                "direction": self.er.direction, "setting": self.er.setting}

    def reset(self) -> None:
        self.entry_at = self.would_enter = None
        self.entry_s = self.heard = self.stop_s = self.stop_angle = None
        self.looking = True
        self.errors, self.wrong_region, self.frame_costs = [], 0, []
        self.decision_frame = None  # the index in frame_costs of the frame it decided on
        self.seq, self.next_frame = 0, 0.0
        self.frame_t0 = None
        self.frame = None  # the last camera frame and the marker found in it
        self.peak = 0.0
        self.done = False
        self.initiation: dict = {}
        self.calibration = None
        self.booster = None
        self.agents = {}
        self.path = []
        self.push = _Push(self.er, self.emp)  # the interaction's, drawn from the seed
        self.med = self.world.mediator

    def _prepare(self) -> None:
        """Before the first step: the same push with nobody responding (what a decision
        is measured against), the calibration stage (the camera against the Mediator's
        arm from known poses), then the arms posed for the interaction."""
        er, world = self.er, self.world
        mediator = self.configs.get("mediator")
        if mediator is not None:
            region = mediator.region(JOINT)  # the Mediator's own faulty region
            self.entry_at = (region.negative if er.direction == "up" else region.positive).low
            self.would_enter = unattended_entry(er, world, self.entry_at)
        self.calibration = world.calibrate()
        self.camera_evidence(self.calibration.rms_rad)
        self.push = _Push(er, self.emp)
        self.human = self.push.human
        world.pose(0.0)
        self.encoder = JointSensor(self.med, JOINT, int(self.cfg["sensor"]["bits"]), 0.0,
                                   random.Random(f"encoder-{er.seed}"))
        plugin.attach(self.med, bodies={"mediator": self.med, "observer": world.observer})

    def attach(self, agent) -> None:
        """The initiation stage, for each mind: its awareness region and the faulty
        regions it holds (Table 6.66); the Observer hears itself say Stop Now."""
        self.agents[agent.name] = agent
        med = self.med
        agent.clock = lambda: round(med.time, 6)
        region = self.configs[agent.name].region(JOINT)
        self.initiation.setdefault("faulty_regions", {})[agent.name] = asdict(region)
        if agent.name != "observer":
            return
        self.region = region  # what the Observer believes of the Mediator's shoulder
        self.initiation["observer_cdv"] = agent.value_of("cdv")
        self.initiation["observer_region"] = agent.value_of("attention")
        self.booster = self.configs["observer"].booster.describe()
        then = agent.on_output

        def heard(entry: dict) -> None:
            if entry.get("kind") == "alert" and entry.get("level") == "stop_now" and \
                    self.heard is None:
                self.heard, self.stop_s = med.time, entry["time"]
                self.decision_frame = len(self.frame_costs)  # its cost comes as it ends
                self.stop_angle = med.angle(JOINT)
                self.looking = False  # its attention is on helping now, not watching
                if self.er.frames_dir is not None and self.frame is not None:
                    _save_frame(self.er.frames_dir, self.seq, draw_marker(*self.frame))
            if then is not None:
                then(entry)
        agent.on_output = heard

    def detach(self) -> None:
        plugin.attach(None)
        self.agents = {}

    def progress(self) -> float:
        return min(1.0, self.med.time / self.push.horizon)

    def step(self):
        if self.frame_t0 is not None:  # the minds answer what the frame brought
            self.frame_costs.append(time.perf_counter() - self.frame_t0)
            self.frame_t0 = None
            return ()
        if self.calibration is None:
            self._prepare()
        med, push, human, emp = self.med, self.push, self.human, self.emp
        if self.done or med.time >= push.horizon:
            return None
        push.step(med)
        plugin.tick(med.time)
        angle = med.angle(JOINT)
        self.peak = max(self.peak, push.sign * angle)
        if self.entry_s is None and self.entry_at is not None and \
                push.inside(angle, self.entry_at):
            self.entry_s = med.time
        if self.heard is not None and human.released_at is None and \
                med.time >= self.heard + float(emp["human"]["reaction_s"]):
            human.released_at = med.time  # the person heard "Stop now" and lets go
        if human.released_at is not None and \
                med.time > human.released_at + human.release + self.er.settle_s:
            self.done = True  # this step is the last
        if med.time + 1e-9 < self.next_frame or not self.agents:
            return ()
        self.next_frame += self.period_s
        self.seq += 1
        now = round(med.time, 6)
        self.path.append((now, angle))
        self.frame_t0 = time.perf_counter()
        out = []
        own = self.encoder.read()
        if self.looking:
            world = self.world
            rgb, centre = world.look(self.er.light)
            projected = None
            if centre is not None:
                projected = self.calibration.angle(world.camera.on_plane_y(
                    centre[0], centre[1], world.plane_y))
            self.frame = (rgb, centre)
            if self.er.frames_dir is not None and self.seq % 5 == 1:
                _save_frame(self.er.frames_dir, self.seq, draw_marker(rgb, centre))
            out.append(protocol.Reading(JOINT, self.seq, now, projected, mind="observer"))
            if projected is not None:  # how well the Observer sees the Mediator's arm
                self.errors.append(projected - own)
                if pain_region(projected, self.region) != pain_region(own, self.region):
                    self.wrong_region += 1
        out.append(protocol.Reading(JOINT, self.seq, now, own, mind="mediator"))
        return tuple(out)

    def summary(self) -> dict:
        er, push, errors = self.er, self.push, self.errors
        profile = push.profile
        rms = math.sqrt(sum(e * e for e in errors) / len(errors)) if errors else None
        return {
            "direction": er.direction, "setting": er.setting, "light": er.light,
            "calibration_rms_rad": self.calibration.rms_rad,
            # the Observer's exteroceptive terms of Eq. 3.2-3.3, as its Pain Matrix used them
            "observer_exteroceptive_rad": (list(self.configs["observer"].extero)
                                           if "observer" in self.configs else None),
            "observer_initial_cdv": self.initiation.get("observer_cdv"),
            "observer_initial_region": self.initiation.get("observer_region"),
            "projection_rms_rad": rms,
            "projection_max_rad": max(abs(e) for e in errors) if errors else None,
            "wrong_region_frames": self.wrong_region,
            "observer_stop_s": self.stop_s,
            "mediator_angle_at_stop_rad": self.stop_angle,
            "mediator_faulty_entry_s": self.entry_s,
            "unattended_entry_s": self.would_enter,
            "lead_s": (self.would_enter - self.stop_s if self.would_enter is not None
                       and self.stop_s is not None else None),
            "faulty_region_rad": push.sign * self.entry_at if self.entry_at is not None
            else None,
            "frame_cost_ms_median": (statistics.median(self.frame_costs) * 1e3
                                     if self.frame_costs else None),
            # the computation of the frame the Observer said Stop Now on: render, detect,
            # project and both minds' reasoning, in wall time
            "observer_decision_ms": (self.frame_costs[self.decision_frame] * 1e3
                                     if self.decision_frame is not None
                                     and self.decision_frame < len(self.frame_costs)
                                     else None),
            # the protocol's keys: the Mediator's shoulder and its faulty region
            "entered_faulty_region": self.entry_s is not None,
            "faulty_region_entry_s": self.entry_s,
            "faulty_region_low_rad": (push.sign * abs(self.entry_at)
                                      if self.entry_at is not None else None),
            "faulty_region_side": "negative" if er.direction == "up" else "positive",
            "peak_elbow_rad": push.sign * self.peak,
            "push": {"peak_force_n": profile.peak_force_n, "speed_m_s": profile.speed_m_s,
                     "onset_s": profile.onset_s},
            "push_start_s": profile.onset_s,
            "person_let_go_s": self.human.released_at,
            "sim_time_s": self.med.time,
            "readings": self.seq,
        }


def run(er: EmpathyRun, gui: bool = False, db=None, world: Optional[World] = None,
        on_cycle=None) -> EmpathyOutcome:
    """One run through the framework's episode loop; ``world`` (reused across runs, with
    its robot.yaml contents) saves the set-up time; ``on_cycle`` sees both minds' trace
    records."""
    from asaf_bdi.plugins import episode
    check(er)
    own_world = world is None
    world = world or World(load_config(), gui)
    try:
        env = EmpathyEnvironment(er, world)
        out = episode.run(episode.robot("nao"), env, empathy_mind(er), db=db,
                          on_cycle=on_cycle)
        if db is not None:
            db.store_calibration("observer-camera", env.calibration.as_dict())
            db.store_calibration("empathy-initiation", env.initiation)
        observer, mediator = out.records, out.by_mind["mediator"]
        w, minds = out.summary, out.summary["minds"]
        stop_s = w["observer_stop_s"]
        told_s = minds["mediator"]["stiffened_s"]
        summary = {
            "direction": er.direction, "model": er.model, "seed": er.seed, "setting": er.setting,
            "predictor": er.predictor,
            "booster": env.booster if er.model == "pain_matrix" else None,
            "light": er.light} | {k: w[k] for k in (
                "calibration_rms_rad", "observer_exteroceptive_rad", "observer_initial_cdv",
                "observer_initial_region",
                "projection_rms_rad", "projection_max_rad", "wrong_region_frames")} | {
            "frames": len(observer),
            "special_frames": w["special_readings"],
            "observer_first_warning_s": minds["observer"]["first_warning_s"],
            "observer_stop_s": stop_s,
            "mediator_angle_at_stop_rad": w["mediator_angle_at_stop_rad"],
            # when the Mediator's arm was held stiff, as its motors reported it
            "mediator_resisted_s": told_s,
            "mediator_faulty_entry_s": w["mediator_faulty_entry_s"],
            "unattended_entry_s": w["unattended_entry_s"],
            "lead_s": w["lead_s"],
            "faulty_region_rad": w["faulty_region_rad"],
            "frame_cost_ms_median": w["frame_cost_ms_median"],
            "push": w["push"],
            # Tables 6.69-6.70: each robot's data cycles (its mind's reasoning cycles) by
            # the Observer's decision, and the empathy delay: from the Observer's Stop Now
            # to the Mediator's arm held stiff
            "observer_data_cycles": _cycles_until(observer, stop_s),
            "mediator_data_cycles": _cycles_until(mediator, stop_s),
            "empathy_delay_ms": ((told_s - stop_s) * 1e3 if told_s is not None
                                 and stop_s is not None else None),
            "observer_decision_ms": w["observer_decision_ms"],
        }
        # the empathy delay with the Observer's computation: from the camera frame that
        # showed the danger to the Mediator's arm held (that frame's wall-clock cost, which
        # the lock-stepped simulation does not count as time, and then the simulated time)
        summary["empathy_response_ms"] = (
            summary["observer_decision_ms"] + summary["empathy_delay_ms"]
            if summary["observer_decision_ms"] is not None
            and summary["empathy_delay_ms"] is not None else None)
        return EmpathyOutcome(summary, observer, mediator, env.calibration.as_dict(),
                              env.path)
    finally:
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
                 + ("none (the Mediator never resisted)" if delay is None else f"{delay:.2f} ms")
                 + ("" if s.get("empathy_response_ms") is None else
                    f", {s['empathy_response_ms']:.2f} ms with the Observer's computation of "
                    f"its decision frame"))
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
            "empathy_response_ms_median": _median([s["empathy_response_ms"] for s in outs
                                                   if s["empathy_response_ms"] is not None]),
            "mediator_data_cycles_median": _median([s["mediator_data_cycles"] for s in decided]),
            "observer_data_cycles_median": _median([s["observer_data_cycles"] for s in decided])}


def _median(values: list):
    return statistics.median(values) if values else None


_WORLD: dict = {}  # this process's world, for the benchmark's runs


def empathy_summary(spec: dict) -> dict:
    """One empathy run's summary (a job of asaf_bdi.parallel): ``spec`` holds EmpathyRun's
    fields."""
    if not _WORLD:
        _WORLD["world"] = World(load_config())
    return run(EmpathyRun(**spec), world=_WORLD["world"]).summary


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
            "with the Observer's computation (median) | "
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
            f"{s(r.get('empathy_response_ms_median'))} ms | "
            f"{s(r.get('mediator_data_cycles_median'), '{:g}')} / "
            f"{s(r.get('observer_data_cycles_median'), '{:g}')} |")
    return "\n".join(lines)
