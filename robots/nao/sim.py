"""The simulated arm, its joint sensor and the human who pushes its hand.

PyBullet, headless by default (DIRECT), fixed-base torso, explicit stepping. Stiffness
is NAOqi's: a torque limit. Each joint is position-controlled towards its posture with
at most ``stiffness * effort`` of torque, so a push below the limit holds and a push
above it moves the arm (at the speed the motors' damping allows).
"""

from __future__ import annotations

import math
import os
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import pybullet as p

from asaf_bdi.plugins.simulation import Encoder, Person, Push

from .urdf import ARM, marker_offset, right_arm


def _need_display() -> None:
    """PyBullet's window needs a display; without one it ends the process itself."""
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY")
                                                 or os.environ.get("WAYLAND_DISPLAY")):
        raise ValueError("--gui needs a display, and DISPLAY is not set; "
                         "run without --gui (headless)")


# How many times each physics client's world has changed (stepped, or a joint reset): an
# arm's joint angles, read once per change (ArmSim.angle), are read anew after one. Two
# arms may share one world (empathy): stepping it moves both.
_CHANGES: dict = {}


def _changed(client) -> None:
    _CHANGES[client] = _CHANGES.get(client, 0) + 1


class ArmSim:
    def __init__(self, config: dict, model: str = "v3.2", gui: bool = False,
                 client: Optional[int] = None, base=(0.0, 0.0, 0.0), yaw: float = 0.0):
        """A new world, or (``client``) one more arm in an existing world, its torso at
        ``base`` turned by ``yaw`` about the vertical."""
        if model not in config["models"]:
            raise ValueError(f"unknown NAO model {model!r}; choose {', '.join(config['models'])}")
        self.config, self.model = config, model
        self.owns_client = client is None
        self.base = tuple(base)
        if gui and client is None:
            _need_display()
        self.client = p.connect(p.GUI if gui else p.DIRECT) if client is None else client
        phys = config["physics"]
        self.dt = float(phys["timestep_s"])
        self.gains = (float(phys["position_gain"]), float(phys["velocity_gain"]))
        if self.owns_client:
            p.setTimeStep(self.dt, physicsClientId=self.client)
            p.setGravity(0, 0, float(phys["gravity"]), physicsClientId=self.client)
        self._dir = tempfile.TemporaryDirectory(prefix="asaf-nao-")
        urdf = Path(self._dir.name) / f"nao_right_arm_{model.replace('.', '')}.urdf"
        urdf.write_text(right_arm(config, model))
        self.body = p.loadURDF(str(urdf), list(base), p.getQuaternionFromEuler((0, 0, yaw)),
                               useFixedBase=True, flags=p.URDF_USE_INERTIA_FROM_FILE,
                               physicsClientId=self.client)
        self.joint_index, self.effort = {}, {}
        for i in range(p.getNumJoints(self.body, physicsClientId=self.client)):
            info = p.getJointInfo(self.body, i, physicsClientId=self.client)
            name = info[1].decode()
            if name in ARM:
                self.joint_index[name] = i
                self.effort[name] = float(info[10])
            if info[12].decode() == "r_wrist":
                self.hand = i
        self.offset = marker_offset(config, model)
        self.axes = {j: tuple(config["joints"][j]["axis"]) for j in ARM}
        self.lower = {j: config["models"][model]["limits"][j][0] for j in ARM}
        self.upper = {j: config["models"][model]["limits"][j][1] for j in ARM}
        self.time = 0.0
        self.target: dict = {}
        self.stiffness: dict = {}
        self._angles: dict = {}  # joint -> angle, as read since the world last changed
        self._angles_at = -1  # the world's change (_CHANGES) they were read at

    # ---- posture and stiffness
    def reset(self, pose: dict, stiffness: dict) -> None:
        self.time = 0.0
        for j, q in pose.items():
            p.resetJointState(self.body, self.joint_index[j], q, 0.0, physicsClientId=self.client)
        _changed(self.client)
        self.target = dict(pose)
        self.stiffness = {j: 0.0 for j in ARM}
        self.set_stiffness(stiffness)

    def joints_of(self, names: str) -> list[str]:
        chains = self.config["chains"]
        if names in chains:
            return list(chains[names])
        if names == "Body":
            return list(ARM)
        if names in self.joint_index:
            return [names]
        raise ValueError(f"no joint or chain {names!r}; chains: {', '.join(chains)}, "
                         f"joints: {', '.join(ARM)}")

    def set_stiffness(self, values: dict) -> None:
        """Joint -> stiffness in [0, 1]: the torque limit of each motor."""
        for j, s in values.items():
            self.stiffness[j] = min(1.0, max(0.0, float(s)))
        idx = [self.joint_index[j] for j in ARM]
        p.setJointMotorControlArray(
            self.body, idx, p.POSITION_CONTROL, targetPositions=[self.target[j] for j in ARM],
            forces=[self.stiffness[j] * self.effort[j] for j in ARM],
            positionGains=[self.gains[0]] * len(idx), velocityGains=[self.gains[1]] * len(idx),
            physicsClientId=self.client)

    # ---- stepping and reading
    def step(self, force: Optional[tuple] = None, at: Optional[tuple] = None) -> None:
        """One physics step; ``force`` (N, world frame) pushes the marker, at ``at`` when
        given (its position as marker_state read it this step), else where it is."""
        if force is not None:
            pos = at if at is not None else self.marker_state(velocity=False)[0]
            p.applyExternalForce(self.body, self.hand, force, pos, p.WORLD_FRAME,
                                 physicsClientId=self.client)
        client = self.client
        p.stepSimulation(client)  # by place: no keyword dict made at every physics step
        _CHANGES[client] = _CHANGES.get(client, 0) + 1  # _changed(), written out
        self.time += self.dt

    def angle(self, joint: str) -> float:
        """The joint's angle now. Read from the engine once per step of the world: a
        request for one joint's state copies the whole body's state (about 36,000
        instructions here), and a step's angle is read by the scenario loop and again
        by the encoder's reading."""
        changes = _CHANGES.get(self.client, 0)
        angles = self._angles
        if self._angles_at != changes:
            angles.clear()
            self._angles_at = changes
        a = angles.get(joint)
        if a is None:
            a = angles[joint] = p.getJointState(self.body, self.joint_index[joint],
                                                physicsClientId=self.client)[0]
        return a

    def lever(self, joint: str) -> float:
        """The distance from ``joint``'s axis to the marker, m: how far the hand goes along
        its arc when the joint turns one radian."""
        pos, _ = self.marker_state(velocity=False)
        st = p.getLinkState(self.body, self.joint_index[joint], computeForwardKinematics=1,
                            physicsClientId=self.client)
        origin, orn = st[4], st[5]
        ax = _rotate(orn, self.axes[joint])
        r = [pos[i] - origin[i] for i in range(3)]
        along = sum(r[i] * ax[i] for i in range(3))
        return math.sqrt(max(0.0, sum(x * x for x in r) - along * along))

    def marker_state(self, velocity: bool = True):
        """The marker's world position and linear velocity, as tuples (plain arithmetic:
        this runs every physics step)."""
        st = p.getLinkState(self.body, self.hand, computeLinkVelocity=int(velocity),
                            computeForwardKinematics=1, physicsClientId=self.client)
        if not velocity:
            return _transform(st[4], st[5], self.offset), None
        return self._marker(st)

    def _marker(self, st):
        """The marker's position and velocity from its link's state (with velocities)."""
        pos = _transform(st[4], st[5], self.offset)
        v, w, com = st[6], st[7], st[0]
        r = (pos[0] - com[0], pos[1] - com[1], pos[2] - com[2])
        return pos, (v[0] + w[1] * r[2] - w[2] * r[1], v[1] + w[2] * r[0] - w[0] * r[2],
                     v[2] + w[0] * r[1] - w[1] * r[0])

    def arc_tangent(self, pos, joint: str = "RElbowRoll"):
        """The direction the marker moves in when ``joint`` turns positive: the joint's
        axis in the world crossed with the arm from the joint to the marker."""
        child = self.joint_index[joint]
        st = p.getLinkState(self.body, child, computeForwardKinematics=1,
                            physicsClientId=self.client)
        return self._tangent(st, pos, joint)

    def _tangent(self, st, pos, joint: str):
        origin, orn = st[4], st[5]
        ax = _rotate(orn, self.axes[joint])
        r = (pos[0] - origin[0], pos[1] - origin[1], pos[2] - origin[2])
        t = (ax[1] * r[2] - ax[2] * r[1], ax[2] * r[0] - ax[0] * r[2], ax[0] * r[1] - ax[1] * r[0])
        n = math.sqrt(t[0] ** 2 + t[1] ** 2 + t[2] ** 2)
        return (t[0] / n, t[1] / n, t[2] / n)

    def push_frame(self, joint: str = "RElbowRoll"):
        """(marker position, marker velocity, arc tangent of ``joint``): marker_state()
        and arc_tangent() of this step, read in one call to the engine (getLinkStates:
        one forward-kinematics pass for both links; 3.9-5.0 against 5.3-7.2 us for two
        calls here). A person's push reads them at every physics step."""
        hand, child = p.getLinkStates(self.body, (self.hand, self.joint_index[joint]),
                                      computeLinkVelocity=1, computeForwardKinematics=1,
                                      physicsClientId=self.client)
        pos, vel = self._marker(hand)
        return pos, vel, self._tangent(child, pos, joint)

    def close(self) -> None:
        if self.client is not None:
            if self.owns_client:
                p.disconnect(physicsClientId=self.client)
            self.client = None
            self._dir.cleanup()


def _rotate(q, v):
    """Rotate vector v by the unit quaternion q = (x, y, z, w)."""
    x, y, z, w = q
    tx, ty, tz = 2 * (y * v[2] - z * v[1]), 2 * (z * v[0] - x * v[2]), 2 * (x * v[1] - y * v[0])
    return (v[0] + w * tx + y * tz - z * ty, v[1] + w * ty + z * tx - x * tz,
            v[2] + w * tz + x * ty - y * tx)


def _transform(origin, q, v):
    r = _rotate(q, v)
    return (origin[0] + r[0], origin[1] + r[1], origin[2] + r[2])


class JointSensor(Encoder):
    """A magnetic rotary encoder: ``bits`` of resolution, optional Gaussian noise."""

    def __init__(self, sim: ArmSim, joint: str, bits: int, noise_std: float, rng):
        super().__init__(sim, joint, 2 * math.pi / (2 ** bits), noise_std, rng)


@dataclass
class PushProfile(Push):
    """The NAO's push: a Push, horizontal or vertical (elbow roll in the horizontal plane,
    or the forearm turned up by RElbowYaw), the direction drawn first."""
    direction: str = "horizontal"

    @classmethod
    def draw(cls, human: dict, rng) -> "PushProfile":
        direction = rng.choice(human["directions"])
        return super().draw(human, rng, direction=direction)


class Human(Person):
    """A person moving the NAO's hand (simulation.Person): they pull along the arc the
    elbow bends in, at most the peak force from the start of the push. A benign push
    (``profile.target_rad``) stops the hand at that elbow angle: ``reach_m``, the marker's
    distance from the elbow's axis, turns the angle into a distance along the arc. How
    far the robot's hand has gone is its speed along the arc, summed over the steps.
    ``profile`` None is the rest scenario: no force at all."""

    def __init__(self, profile: Optional[PushProfile], human: dict, rng,
                 reach_m: Optional[float] = None, start_rad: Optional[float] = None):
        super().__init__(profile, human, rng)
        self.profile = profile
        self.limit_m = None
        if profile is not None and profile.target_rad is not None:
            self.limit_m = max(0.0, (profile.target_rad - float(start_rad)) * float(reach_m))
        self.progress = 0.0  # how far the robot's hand has gone

    @property
    def done(self) -> bool:
        return self.profile is None or self.released_at is not None

    def force(self, t: float, direction, hand_velocity, dt: float):
        pr = self.profile
        if pr is None or t < pr.onset_s:
            return None
        speed = sum(a * b for a, b in zip(hand_velocity, direction))
        self.progress += speed * dt
        return super().force(t, self.progress, speed, direction, dt, self.limit_m)
