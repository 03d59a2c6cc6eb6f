"""The empathy scenario over NAOqi: the Observer's and the Mediator's minds in this process,
each robot reached through its own NAOqi link (``asaf-bdi sim serve --robots 2``, or two
NAOs).

1. Initiation: both minds, their faulty regions (Table 6.66), the Observer's CDV; then the
   camera's calibration: the Mediator's arm is posed at the known pitches
   (``ALMotion.setAngles``), and the Observer's frames of each (``ALVideoDevice``) give the
   marker's circle.
2. Interaction: every camera period the Observer reads a frame through
   ``getImageRemote``, finds the marker, projects it to the Mediator's shoulder angle and
   reasons on it; the Mediator reasons on its own encoder (``ALMotion.getAngles``). The
   Observer's Stop Now is said through its ``ALTextToSpeech`` (the person lets go), its
   ``agents.tell`` reaches the Mediator's mind here, and the Mediator stiffens its arm
   through its own ``ALMotion``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable, Optional

import numpy as np

from asaf_bdi.plugins import protocol

from . import load_config
from .empathy import JOINT, EmpathyRun, Scene, World, check, empathy_mind, unattended_entry
from .naoqi import Actions, Link, NaoqiError, realtime, speaker, wait_until
from .perception import Camera, calibrate, find_marker

K_QVGA, K_RGB = 1, 11


@dataclass
class NaoqiEmpathyOutcome:
    summary: dict
    observer: list = field(default_factory=list)
    mediator: list = field(default_factory=list)


def _frame(link: Link, handle: str) -> Optional[np.ndarray]:
    try:
        image = link.call("video", "getImageRemote", handle, timeout_ms=2000)
    except ConnectionError:
        return None
    width, height = int(image[0]), int(image[1])
    return np.frombuffer(bytes(image[6]), dtype=np.uint8).reshape(height, width, 3)


def _calibrate(med: Link, obs: Link, handle: str, camera: Camera, plane_y: float, emp: dict):
    """The marker's circle from the Mediator posed at the known pitches, over NAOqi."""
    points, angles = [], []
    for pitch in emp["calibration_poses"]:
        med.call("motion", "setAngles", [JOINT], [float(pitch)], 1.0)
        deadline = time.monotonic() + 3.0
        while time.monotonic() < deadline:
            if abs(med.call("motion", "getAngles", [JOINT], True)[0] - pitch) < 0.01:
                break
            time.sleep(0.02)
        rgb = _frame(obs, handle)
        centre = find_marker(rgb, emp["marker_rule"]) if rgb is not None else None
        if centre is not None:
            points.append(camera.on_plane_y(centre[0], centre[1], plane_y))
            angles.append(pitch)
    med.call("motion", "setAngles", [JOINT], [0.0], 1.0)
    deadline = time.monotonic() + 3.0
    while time.monotonic() < deadline and \
            abs(med.call("motion", "getAngles", [JOINT], True)[0]) > 0.01:
        time.sleep(0.02)
    if len(points) < 3:
        raise NaoqiError("calibration failed: the Observer's camera saw the marker in fewer "
                         "than 3 of the known poses")
    return calibrate(points, angles, plane_y)


class NaoqiEmpathyEnvironment(Scene):
    """The empathy scene over NAOqi as the episode loop's environment: the Mediator at
    one URL, the Observer (and its camera) at another, the two minds of the simulated
    scene (empathy.minds). Every camera period the Observer's frame and the Mediator's
    encoder are read on a fixed schedule; the step after lets both minds answer what came
    in. The run ends when the virtual scene's push is over."""

    def __init__(self, mediator_url: str, observer_url: str, er: EmpathyRun,
                 say: Callable[[str], None] = print):
        check(er)
        self.mediator_url, self.observer_url, self.er, self.say = (mediator_url, observer_url,
                                                                   er, say)
        self.cfg = cfg = load_config()
        self.emp = cfg["empathy"]
        self.seed, self.joint, self.joints = er.seed, JOINT, (JOINT,)
        self.period_s = float(self.emp["camera"]["period_s"])
        self.noise_std = 0.0
        self.source = f"naoqi:{mediator_url}"
        self.angles: list = []
        self.path: list = []
        self.configs: dict = {}
        self.links: dict = {}
        self.client = None

    def describe(self) -> dict:
        return {"robot": "two NAO over NAOqi (Observer, Mediator)", "nao_model": "v3.2",
                "mediator_url": self.mediator_url, "observer_url": self.observer_url}

    def reset(self) -> None:
        import pybullet as p
        med, obs = Link(self.mediator_url), Link(self.observer_url)
        self.links = {"mediator": med, "observer": obs}
        med.connect()
        obs.connect()
        try:
            obs.video = obs.session.service("ALVideoDevice")
        except RuntimeError:
            raise NaoqiError(f"{self.observer_url} has no camera (ALVideoDevice)") from None
        self.client = p.connect(p.DIRECT)  # the camera's geometry only: nothing is rendered
        self.camera = Camera(self.emp["camera"], self.client)
        self.plane_y = -self.cfg["models"]["v3.2"]["arm"]["shoulder_offset_y"]
        self.handle = None
        self.start = None
        self.seq, self.frames, self.errors = 0, 0, []
        self.looking = True
        self.stop_s = self.entry_s = self.would_enter = None
        self.settle_next, self.over = False, False
        self.status: dict = {}
        self.agents: dict = {}
        self.t = 0.0

    def attach(self, agent) -> None:
        """The robot's actions on each mind's own link; what a mind says is said through
        its robot; the Observer stops watching once it has said Stop Now."""
        from asaf_nao import plugin
        self.agents[agent.name] = agent
        plugin.attach_remote(Actions(links=self.links))
        agent.clock = lambda: round(time.monotonic() - (self.start or time.monotonic()), 6)
        then = speaker(self.links[agent.name], agent.on_output)
        if agent.name == "observer":
            def heard(entry: dict) -> None:
                if entry.get("kind") == "alert" and entry.get("level") == "stop_now" and \
                        self.stop_s is None:
                    self.stop_s, self.looking = entry["time"], False  # it helps now
                then(entry)
            agent.on_output = heard
        else:
            agent.on_output = then

    def detach(self) -> None:
        from asaf_nao import plugin
        plugin.attach_remote(None)
        self.agents = {}

    def progress(self) -> float:
        return 0.0

    def _prepare(self) -> None:
        """The calibration stage over NAOqi, the same push unminded (in a simulation of
        its own), then the scene's clock started."""
        med, obs, er = self.links["mediator"], self.links["observer"], self.er
        self.handle = obs.call("video", "subscribeCamera", "asaf-bdi", 0, K_QVGA, K_RGB, 30)
        self.cal = _calibrate(med, obs, self.handle, self.camera, self.plane_y, self.emp)
        self.camera_evidence(self.cal.rms_rad)
        self.say(f"  the camera calibrated over NAOqi: {self.cal.rms_rad:.4f} rad RMS over "
                 f"{self.cal.poses} poses")
        self.sign = -1.0 if er.direction == "up" else 1.0
        region = self.configs["mediator"].region(JOINT) if "mediator" in self.configs else None
        self.entry_at = None
        if region is not None:
            self.entry_at = (region.negative if er.direction == "up" else region.positive).low
            world = World(self.cfg)
            try:
                self.would_enter = unattended_entry(er, world, self.entry_at)
            finally:
                world.close()
        realtime()
        med.call("scenario", "start")
        self.start = time.monotonic()

    def step(self):
        if self.over:
            return None
        if self.settle_next:
            self.settle_next = False
            med = self.links["mediator"]
            if self.seq % 15 == 0 and med.call("scenario", "status")["done"]:
                self.over = True
            return ()
        if self.start is None:
            self._prepare()
        med, obs = self.links["mediator"], self.links["observer"]
        self.seq += 1
        wait_until(self.start + self.seq * self.period_s)
        self.t = t = round(time.monotonic() - self.start, 6)
        out = []
        projected = None
        if self.looking and "observer" in self.agents:
            rgb = _frame(obs, self.handle)
            self.frames += rgb is not None
            centre = find_marker(rgb, self.emp["marker_rule"]) if rgb is not None else None
            if centre is not None:
                projected = self.cal.angle(self.camera.on_plane_y(centre[0], centre[1],
                                                                  self.plane_y))
            out.append(protocol.Reading(JOINT, self.seq, t, projected, mind="observer"))
        try:
            own = med.call("motion", "getAngles", [JOINT], True)[0]
        except ConnectionError:
            own = None
        out.append(protocol.Reading(JOINT, self.seq, t, own, mind="mediator"))
        if own is not None and self.entry_s is None and self.entry_at is not None and \
                self.sign * own > abs(self.entry_at):
            self.entry_s = t
        if projected is not None and own is not None:
            self.errors.append(projected - own)
        self.settle_next = True
        return tuple(out)

    def summary(self) -> dict:
        er, errors = self.er, self.errors
        med = self.links["mediator"]
        try:
            self.status = med.call("scenario", "status")
        except ConnectionError:
            pass
        status = self.status
        rms = float(np.sqrt(np.mean(np.square(errors)))) if errors else None
        low = self.sign * abs(self.entry_at) if self.entry_at is not None else None
        return {"direction": er.direction, "setting": er.setting, "over": "naoqi",
                "mediator_url": self.mediator_url, "observer_url": self.observer_url,
                "calibration_rms_rad": self.cal.rms_rad, "frames": self.frames,
                "observer_stop_s": self.stop_s,
                "mediator_faulty_entry_s": self.entry_s,
                "unattended_entry_s": self.would_enter,
                "faulty_region_rad": low,
                "projection_rms_rad": rms,
                "projection_max_rad": max(abs(e) for e in errors) if errors else None,
                "heard_stop_s": status.get("heard_stop_s"),
                "served_frames": status.get("frames"),
                # the protocol's keys: the Mediator's shoulder, as its encoder read it
                "entered_faulty_region": self.entry_s is not None,
                "faulty_region_entry_s": self.entry_s,
                "faulty_region_low_rad": low,
                "faulty_region_side": "negative" if er.direction == "up" else "positive",
                "peak_elbow_rad": None, "push": None, "push_start_s": None,
                "person_let_go_s": None, "sim_time_s": self.t, "readings": self.seq}

    def close(self) -> None:
        import pybullet as p
        obs = self.links.get("observer")
        if obs is not None and self.handle is not None:
            try:
                obs.call("video", "unsubscribe", self.handle)
            except ConnectionError:
                pass
        if self.client is not None:
            p.disconnect(self.client)
            self.client = None
        for link in self.links.values():
            link.close()
        self.links = {}


def run(mediator_url: str, observer_url: str, er: EmpathyRun,
        say: Callable[[str], None] = print, on_cycle=None) -> NaoqiEmpathyOutcome:
    """One empathy run over NAOqi through the episode loop, until the virtual scene's push
    is over; ``on_cycle`` sees both minds' trace records."""
    from asaf_bdi.plugins import episode
    env = NaoqiEmpathyEnvironment(mediator_url, observer_url, er, say)
    try:
        out = episode.run(episode.robot("nao"), env, empathy_mind(er), on_cycle=on_cycle)
    finally:
        env.close()
    w = out.summary
    keys = ("direction", "setting", "over", "mediator_url", "observer_url",
            "calibration_rms_rad", "frames", "observer_stop_s", "mediator_faulty_entry_s",
            "unattended_entry_s", "faulty_region_rad", "projection_rms_rad",
            "projection_max_rad", "heard_stop_s", "served_frames")
    summary = {k: w[k] for k in keys} | {
        "model": er.model, "seed": er.seed,
        # when the Mediator's arm was held stiff, as its motors reported it
        "mediator_resisted_s": w["minds"]["mediator"]["stiffened_s"]}
    return NaoqiEmpathyOutcome(summary, out.records, out.by_mind["mediator"])
