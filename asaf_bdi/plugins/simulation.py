"""Pieces a simulated robot's world is built from, for robot plugins (the NAO's and the
Panda's are built from them).

- ``Encoder``: a joint position sensor over any simulation with ``angle(joint)``, its
  readings quantised and with seeded Gaussian noise;
- ``Push`` and ``Person``: a seeded push of a robot's hand by a person, and the force
  their hand exerts;
- ``sweep``: a joint driven slowly past one end of its range, read by an encoder (what
  ``asaf-bdi calibrate`` reads a faulty region from).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional


class Encoder:
    """A joint position sensor: readings quantised to ``quantum`` rad, with Gaussian
    noise of ``noise_std`` drawn from ``rng``."""

    def __init__(self, sim, joint: str, quantum: float, noise_std: float, rng):
        self.sim, self.joint, self.quantum = sim, joint, quantum
        self.noise_std, self.rng = noise_std, rng

    def read(self) -> float:
        v = self.sim.angle(self.joint)
        if self.noise_std:
            v += self.rng.gauss(0.0, self.noise_std)
        return round(v / self.quantum) * self.quantum


@dataclass
class Push:
    """A person's push, drawn from a robot's ``human`` ranges and the episode's seed: when
    it starts, how long the force takes to build, how fast the person's hand goes (m/s),
    how hard they push at most, how long they push, their tremor, and for a benign push
    the joint angle they stop at."""
    onset_s: float
    ramp_s: float
    speed_m_s: float
    peak_force_n: float
    duration_s: float
    jitter_n: float
    target_rad: Optional[float] = None

    @classmethod
    def draw(cls, human: dict, rng, **fields):
        def pick(key):
            lo, hi = human[key]
            return rng.uniform(lo, hi)
        return cls(pick("onset_s"), pick("ramp_s"), pick("speed_m_s"), pick("peak_force_n"),
                   pick("duration_s"), float(human["jitter_n"]), **fields)


class Person:
    """A person moving a robot's hand (Sec. 4.1.5). Their own hand goes at the push's
    speed along the arc the joint turns in and pulls the robot's through a spring-damper
    (``human``'s ``spring_n_m``, ``damping_n_s_m``), with at most the peak force (reached
    over the ramp with ``ramped_peak``) and never pushing back. When the robot's hand stops
    giving way while they pull at the peak force, or the push's duration is over, they let
    go over ``release_s``. A benign push (a stopping distance given) slows down at
    ``benign.decel_m_s2`` so that their hand stops there, holds it ``benign.hold_s`` and
    lets go. ``push`` None: nobody touches the robot.

    ``force(t, progress, speed, direction, dt, limit_m)``: the force (a 3-vector along
    ``direction``) at time ``t``, given how far the robot's hand has gone along the arc
    (``progress``, m), its speed along it and, for a benign push, the distance to stop at."""

    def __init__(self, push: Optional[Push], human: dict, rng, ramped_peak: bool = False):
        self.push, self.rng, self.ramped_peak = push, rng, ramped_peak
        self.k, self.b = float(human["spring_n_m"]), float(human["damping_n_s_m"])
        self.resist_speed = float(human["resistance_speed"])
        self.resist_time = float(human["resistance_time_s"])
        self.release = float(human["release_s"])
        benign = human.get("benign")
        if benign is not None:
            self.decel, self.hold = float(benign["decel_m_s2"]), float(benign["hold_s"])
        self.travel = 0.0  # how far the person's own hand has gone along the arc
        self.still_for = 0.0
        self.stopped_at: Optional[float] = None
        self.released_at: Optional[float] = None

    def force(self, t: float, progress: float, speed: float, direction, dt: float,
              limit_m: Optional[float] = None):
        pu = self.push
        if pu is None or t < pu.onset_s:
            return None
        ramp = min(1.0, (t - pu.onset_s) / pu.ramp_s)
        if self.released_at is None:
            speed_now = pu.speed_m_s * ramp
            if limit_m is not None:  # slow down to stop at the benign target
                left = max(0.0, limit_m - self.travel)
                speed_now = min(speed_now, math.sqrt(2 * self.decel * left))
                if left <= 1e-6 and self.stopped_at is None:
                    self.stopped_at = t
            self.travel += speed_now * dt
        cap = pu.peak_force_n * ramp if self.ramped_peak else pu.peak_force_n
        pull = min(cap, max(0.0, self.k * (self.travel - progress) - self.b * speed))
        if self.released_at is None:
            if pull >= 0.95 * pu.peak_force_n and speed < self.resist_speed:
                self.still_for += dt
            else:
                self.still_for = 0.0
            held = self.stopped_at is not None and t - self.stopped_at >= self.hold
            if self.still_for >= self.resist_time or t - pu.onset_s >= pu.duration_s or held:
                self.released_at = t
        level = 1.0
        if self.released_at is not None:
            level = max(0.0, 1.0 - (t - self.released_at) / self.release)
            if level == 0.0:
                return None
        magnitude = max(0.0, (pull + self.rng.gauss(0.0, pu.jitter_n)) * level)
        return (direction[0] * magnitude, direction[1] * magnitude, direction[2] * magnitude)


def sweep(sim, joint: str, end: str, declared: tuple, encoder, speed_rad_s: float,
          overshoot_rad: float = 0.15) -> tuple:
    """Drive ``joint`` of a simulation (``target``, ``set_stiffness``, ``step``, ``dt``)
    from where it is towards ``end`` (upper or lower) of its ``declared`` range and
    ``overshoot_rad`` past it at ``speed_rad_s``, reading ``encoder`` every step:
    (commands, readings). The caller has posed the arm and set its stiffness."""
    if end not in ("upper", "lower"):
        raise ValueError(f"a sweep goes to the upper or the lower end, not {end!r}")
    d = 1.0 if end == "upper" else -1.0
    stop = (declared[1] if d > 0 else declared[0]) + d * overshoot_rad
    command = sim.target[joint]
    step = d * speed_rad_s * sim.dt
    commands, angles = [], []
    while (stop - command) * d > 0:
        command += step
        sim.target[joint] = command
        sim.set_stiffness({})  # the motors take the new target
        sim.step()
        commands.append(command)
        angles.append(encoder.read())
    return tuple(commands), tuple(angles)


def calibration_sweep(sim, joint: str, end: str, declared: tuple, quantum: float,
                      speed_rad_s: float, pose: dict, joints, seed: int = 0):
    """A robot plugin's ``sweep`` (protocol.Sweep) on a simulation it made for it: the arm
    posed at ``pose`` with every motor of ``joints`` at full stiffness, ``joint`` driven
    past ``end`` of its ``declared`` range (``sweep``), read by an encoder of ``quantum``
    without noise; the simulation is closed after."""
    import random

    from .protocol import Sweep
    try:
        sim.reset(dict(pose), {j: 1.0 for j in joints})
        commands, angles = sweep(sim, joint, end, declared,
                                 Encoder(sim, joint, quantum, 0.0, random.Random(seed)),
                                 speed_rad_s)
    finally:
        sim.close()
    return Sweep(joint, end, commands, angles, quantum, declared)
