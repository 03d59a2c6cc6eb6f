"""The Franka Emika Panda in PyBullet: pybullet_data's panda.urdf on a fixed base, stepped
at the robot's 1 kHz control rate, and the person who pushes its hand.

Stiffness is a torque limit, as on the NAO: each joint is position-controlled towards its
posture with at most ``stiffness * effort`` of torque (the URDF's effort limits: 87 N m on
joints 1-4, 12 N m on joints 5-7), so a push below the limit holds and one above it moves
the arm. The Panda's own controller compensates gravity; the simulation leaves gravity
out instead (robot.yaml, physics).
"""

from __future__ import annotations

import math
import os
import sys
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Optional

import pybullet as p

from asaf_bdi.plugins import simulation

URDF = "franka_panda/panda.urdf"  # in pybullet_data


def urdf_path() -> Path:
    import pybullet_data
    return Path(pybullet_data.getDataPath()) / URDF


def urdf_limits(path: Optional[Path] = None) -> dict:
    """Joint -> (lower, upper, effort, velocity), as the URDF declares them."""
    out = {}
    for joint in ET.parse(path or urdf_path()).getroot().iter("joint"):
        limit = joint.find("limit")
        if joint.get("type") == "revolute" and limit is not None:
            out[joint.get("name")] = tuple(float(limit.get(k)) for k in
                                           ("lower", "upper", "effort", "velocity"))
    return out


def _need_display() -> None:
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY")
                                                 or os.environ.get("WAYLAND_DISPLAY")):
        raise ValueError("--gui needs a display, and DISPLAY is not set; "
                         "run without --gui (headless)")


class PandaSim:
    """One Panda in its own PyBullet world."""

    def __init__(self, cfg: dict, gui: bool = False):
        if gui:
            _need_display()
        self.cfg = cfg
        self.client = p.connect(p.GUI if gui else p.DIRECT)
        phys = cfg["physics"]
        self.dt = float(phys["timestep_s"])
        self.gains = (float(phys["position_gain"]), float(phys["velocity_gain"]))
        p.setTimeStep(self.dt, physicsClientId=self.client)
        p.setGravity(0, 0, float(phys["gravity"]), physicsClientId=self.client)
        self.body = p.loadURDF(str(urdf_path()), [0, 0, 0], useFixedBase=True,
                               physicsClientId=self.client)
        self.joints = tuple(cfg["chains"]["panda_arm"])
        self.index, self.effort, self.speed = {}, {}, {}
        for i in range(p.getNumJoints(self.body, physicsClientId=self.client)):
            info = p.getJointInfo(self.body, i, physicsClientId=self.client)
            name = info[1].decode()
            if name in self.joints:
                self.index[name] = i
                self.effort[name] = float(info[10])
                self.speed[name] = float(info[11])
            if info[12].decode() == cfg["hand_link"]:
                self.hand = i
        for i in range(p.getNumJoints(self.body, physicsClientId=self.client)):
            # no passive damping beyond the motors' own (PyBullet's default is 0.04)
            p.changeDynamics(self.body, i, linearDamping=0.0, angularDamping=0.0,
                             jointDamping=float(phys["joint_damping"]),
                             physicsClientId=self.client)
        self._ids = [self.index[j] for j in self.joints]
        # the world as loaded (every joint, the fingers too, and the solver's warm start):
        # each episode starts from it, so that an episode is the same whatever ran before
        self._loaded = p.saveState(physicsClientId=self.client)
        self.time = 0.0
        self.stiffness: dict = {}
        self.target: dict = {}
        self._angles: dict = {}

    def reset(self, pose: dict, stiffness: dict) -> None:
        p.restoreState(stateId=self._loaded, physicsClientId=self.client)
        for j in self.joints:
            p.resetJointState(self.body, self.index[j], float(pose[j]), 0.0,
                              physicsClientId=self.client)
        self.target = {j: float(pose[j]) for j in self.joints}
        self.time = 0.0
        self._angles = {}
        self.set_stiffness(stiffness)

    def joints_of(self, names: str) -> list:
        chains = self.cfg["chains"]
        if names in chains:
            return list(chains[names])
        if names in self.index:
            return [names]
        raise ValueError(f"no joint or chain {names!r}; chains: {', '.join(chains)}, "
                         f"joints: {', '.join(self.joints)}")

    def set_stiffness(self, values: dict) -> None:
        """Joint -> stiffness in [0, 1]: the torque limit of each motor."""
        for j, s in values.items():
            self.stiffness[j] = min(1.0, max(0.0, float(s)))
        for j in self.joints:  # at most the URDF's speed: a motor drives no faster
            p.setJointMotorControl2(
                self.body, self.index[j], p.POSITION_CONTROL, targetPosition=self.target[j],
                force=self.stiffness[j] * self.effort[j], positionGain=self.gains[0],
                velocityGain=self.gains[1], maxVelocity=self.speed[j],
                physicsClientId=self.client)

    def step(self, force=None, at=None) -> None:
        if force is not None:
            p.applyExternalForce(self.body, self.hand, force, at, p.WORLD_FRAME,
                                 physicsClientId=self.client)
        p.stepSimulation(physicsClientId=self.client)
        self.time += self.dt
        self._angles = {}

    def angle(self, joint: str) -> float:
        """The joint's angle now (read from the engine once per step)."""
        a = self._angles.get(joint)
        if a is None:
            a = self._angles[joint] = p.getJointState(self.body, self.index[joint],
                                                      physicsClientId=self.client)[0]
        return a

    def push_frame(self, joint: str):
        """(hand position, hand velocity, the unit direction the hand moves in when
        ``joint`` turns negative, the hand's distance from the joint's axis): where a
        person pushing the hand to fold ``joint`` pushes, read in one engine call."""
        hand, child = p.getLinkStates(self.body, (self.hand, self.index[joint]),
                                      computeLinkVelocity=1, computeForwardKinematics=1,
                                      physicsClientId=self.client)
        pos, vel = hand[0], hand[6]
        origin, orn = child[4], child[5]
        m = p.getMatrixFromQuaternion(orn)
        ax = (m[2], m[5], m[8])  # the child link's z axis: a revolute joint's axis here
        r = (pos[0] - origin[0], pos[1] - origin[1], pos[2] - origin[2])
        t = (ax[1] * r[2] - ax[2] * r[1], ax[2] * r[0] - ax[0] * r[2],
             ax[0] * r[1] - ax[1] * r[0])  # moves the hand as the joint turns positive
        n = math.sqrt(t[0] ** 2 + t[1] ** 2 + t[2] ** 2)
        return pos, vel, (-t[0] / n, -t[1] / n, -t[2] / n), n

    def close(self) -> None:
        if self.client is not None:
            p.disconnect(physicsClientId=self.client)
            self.client = None


class Person(simulation.Person):
    """The person at the Panda's hand (simulation.Person): they push along the arc that
    folds the elbow, their force building to the peak over the push's ramp. How far the
    robot's hand has gone is the elbow's fold times its lever; a benign push
    (``push.target_rad``) stops where the elbow reaches that angle. ``push`` None:
    nobody touches the arm."""

    def __init__(self, push: Optional[simulation.Push], human: dict, rng, start_rad: float):
        super().__init__(push, human, rng, ramped_peak=True)
        self.start = start_rad

    def force(self, t: float, angle: float, direction, hand_velocity, lever: float, dt: float):
        pu = self.push
        if pu is None or t < pu.onset_s:
            return None
        speed = sum(a * b for a, b in zip(hand_velocity, direction))
        limit = (self.start - pu.target_rad) * lever if pu.target_rad is not None else None
        return super().force(t, (self.start - angle) * lever, speed, direction, dt, limit)
