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

from asaf_bdi.plugins.agents import Society

from . import load_config
from .empathy import JOINT, EmpathyRun, World, _agent, initial_cdv, unattended_entry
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


def run(mediator_url: str, observer_url: str, er: EmpathyRun,
        say: Callable[[str], None] = print) -> NaoqiEmpathyOutcome:
    """One empathy run over NAOqi, until the virtual scene's push is over."""
    import pybullet as p

    from asaf_bdi.plugins.discovery import build_registry

    cfg = load_config()
    emp = cfg["empathy"]
    period = float(emp["camera"]["period_s"])
    med, obs = Link(mediator_url), Link(observer_url)
    med.connect()
    obs.connect()
    try:
        obs.video = obs.session.service("ALVideoDevice")
    except RuntimeError:
        raise NaoqiError(f"{observer_url} has no camera (ALVideoDevice)") from None
    client = p.connect(p.DIRECT)  # the camera's geometry only: nothing is rendered here
    try:
        camera = Camera(emp["camera"], client)
        plane_y = -cfg["models"]["v3.2"]["arm"]["shoulder_offset_y"]
        registry = build_registry(["nao"], bind=False)
        Actions(links={"observer": obs, "mediator": med}).bind(registry)
        society = Society()
        plan = "observer_empathy.plan" if er.setting == "empathy" else "observer.plan"
        obs_agent, obs_mind = _agent(registry, plan, "observer", er.model, er.seed, cfg,
                                     period, True, society, er.predictor, er.booster,
                                     initial_cdv(er))
        med_agent, med_mind = _agent(registry, "mediator.plan", "mediator", er.model, er.seed,
                                     cfg, period, False, society, er.predictor)
        handle = obs.call("video", "subscribeCamera", "asaf-bdi", 0, K_QVGA, K_RGB, 30)
        cal = _calibrate(med, obs, handle, camera, plane_y, emp)
        say(f"  the camera calibrated over NAOqi: {cal.rms_rad:.4f} rad RMS over "
            f"{cal.poses} poses")
        med_region = med_mind.config.region(JOINT)
        entry_at = (med_region.negative if er.direction == "up" else med_region.positive).low
        sign = -1.0 if er.direction == "up" else 1.0
        world = World(cfg)
        try:
            would_enter = unattended_entry(er, world, entry_at)  # the same push, unminded
        finally:
            world.close()
        for agent, link in ((obs_agent, obs), (med_agent, med)):
            agent.on_output = speaker(link, agent.on_output)
        realtime()
        med.call("scenario", "start")
        start = time.monotonic()
        for agent in (obs_agent, med_agent):
            agent.clock = lambda: round(time.monotonic() - start, 6)
        observer, mediator = [], []
        stop_s = told_s = entry_s = None
        looking, seq, frames, errors = True, 0, 0, []
        while True:
            seq += 1
            wait_until(start + seq * period)
            t = round(time.monotonic() - start, 6)
            projected = None
            if looking:
                rgb = _frame(obs, handle)
                frames += rgb is not None
                centre = find_marker(rgb, emp["marker_rule"]) if rgb is not None else None
                if centre is not None:
                    projected = cal.angle(camera.on_plane_y(centre[0], centre[1], plane_y))
                rec = obs_mind.perceive(JOINT, seq, t, projected)
                observer.append(rec)
                if rec["stop_now"] and stop_s is None:
                    stop_s, looking = t, False  # its attention is on helping now
            try:
                own = med.call("motion", "getAngles", [JOINT], True)[0]
            except ConnectionError:
                own = None
            mrec = med_mind.perceive(JOINT, seq, t, own)
            mediator.append(mrec)
            if own is not None and entry_s is None and sign * own > abs(entry_at):
                entry_s = t
            if told_s is None and any(a["name"] == "body.set_stiffness" for a in
                                      mrec["actions"] + mrec.get("completed", [])):
                told_s = t
            if projected is not None and own is not None:
                errors.append(projected - own)
            for mind in (obs_mind, med_mind):
                mind.settle()
            if seq % 15 == 0 and med.call("scenario", "status")["done"]:
                break
        status = med.call("scenario", "status")
        obs.call("video", "unsubscribe", handle)
        rms = float(np.sqrt(np.mean(np.square(errors)))) if errors else None
        summary = {"direction": er.direction, "model": er.model, "seed": er.seed,
                   "setting": er.setting, "over": "naoqi", "mediator_url": mediator_url,
                   "observer_url": observer_url, "calibration_rms_rad": cal.rms_rad,
                   "frames": frames, "observer_stop_s": stop_s, "mediator_resisted_s": told_s,
                   "mediator_faulty_entry_s": entry_s, "unattended_entry_s": would_enter,
                   "faulty_region_rad": sign * abs(entry_at),
                   "projection_rms_rad": rms,
                   "projection_max_rad": max(abs(e) for e in errors) if errors else None,
                   "heard_stop_s": status.get("heard_stop_s"),
                   "served_frames": status.get("frames")}
        return NaoqiEmpathyOutcome(summary, observer, mediator)
    finally:
        p.disconnect(client)
        for link in (med, obs):
            link.close()
