"""Sensor faults injected into the simulated elbow encoder (``asaf-bdi run --fault``), so
that the Sensory Malfunction Pain responses can be tried online, not only on hand-made
CSV files. The amounts are robot.yaml's ``faults``:

- ``nan``: from the fault's time on, every reading is not a number (a broken line);
- ``stuck``: from then on, the encoder repeats the reading it gave at that time;
- ``spike``: one reading ``spike_rad`` above the true angle, then true readings again;
- ``blip``: one reading ``blip_rad`` above the true angle, small enough that the joint
  could have moved there (not special): false information only the Pain Matrix's
  counter-feedback can take back;
- ``dropout``: ``dropout_readings`` readings are missing, then true readings again;
- ``noise``: from then on, Gaussian noise of ``noise_rad`` on every reading.

How the mind classifies them (SMP 3.1 temporary, 3.2 damaged) is the kernel's
(asaf_bdi/asaf/special.py); ``asaf-bdi bench faults`` measures it.

Link faults (``asaf-bdi run --link-fault``, :class:`LinkFault`) break the link between the
mind and the robot instead, as the NAOqi backend (robots/nao/naoqi.py) meets them: no
readings, actions that fail, and a link that comes back on the backend's reconnection
schedule.
"""

from __future__ import annotations

import math
from typing import Optional

FAULTS = ("nan", "stuck", "spike", "blip", "dropout", "noise")
LINK_FAULTS = ("freeze", "drop", "reboot")

# The NAOqi backend's link: a call longer than CALL_TIMEOUT_S is a broken link; a lost
# link is reconnected after these waits, the last repeated (a robot that is back is
# found within 0.1 s: a link back after a wait that had grown to seconds came too late
# to stiffen the arm); a connection attempt to a robot that accepts the socket but does
# not answer gives up after CONNECT_RETRY_S.
CALL_TIMEOUT_S = 0.5
BACKOFF_S = (0.05, 0.1)
CONNECT_RETRY_S = 1.0


class FaultySensor:
    """A JointSensor whose readings go wrong from ``at_s`` (simulated time) on."""

    def __init__(self, sensor, kind: str, at_s: float, cfg: dict, period_s: float, rng):
        if kind not in FAULTS:
            raise ValueError(f"unknown fault {kind!r}; choose {', '.join(FAULTS)}")
        self.sensor, self.kind, self.at_s = sensor, kind, float(at_s)
        self.cfg, self.period_s, self.rng = cfg, period_s, rng
        self.frozen: Optional[float] = None
        self.faulty_readings = 0  # readings the fault changed

    def read(self) -> Optional[float]:
        true = self.sensor.read()
        if self.sensor.sim.time + 1e-9 < self.at_s:
            return true
        kind, n = self.kind, self.faulty_readings
        if kind in ("spike", "blip") and n >= 1 or \
                kind == "dropout" and n >= int(self.cfg["dropout_readings"]):
            return true
        self.faulty_readings += 1
        if kind == "nan":
            return math.nan
        if kind == "stuck":
            if self.frozen is None:
                self.frozen = true
            return self.frozen
        if kind == "spike":
            return true + float(self.cfg["spike_rad"])
        if kind == "blip":
            return true + float(self.cfg["blip_rad"])
        if kind == "dropout":
            return None
        q = self.sensor.quantum
        return round((true + self.rng.gauss(0.0, float(self.cfg["noise_rad"]))) / q) * q


OK, SKIPPED, MISSING = "ok", "skipped", "missing"  # what a sample of a faulty link gives


class LinkFault:
    """The link to the robot fails at ``at_s`` for ``duration_s`` (simulated time), as the
    NAOqi backend meets it:

    - ``freeze``: the robot's software stops answering and the connection stays open (a
      hung NAOqi, ``kill -STOP``); its body goes on moving. A read waits for an answer: one
      that comes within CALL_TIMEOUT_S is only late (the slots that passed are skipped);
      otherwise the read fails when it times out and the link is lost. A reconnection
      attempt hangs until the robot answers, or CONNECT_RETRY_S;
    - ``drop``: the connection is gone (Wi-Fi out): every call fails at once, and each
      reconnection attempt is refused; the robot keeps its state;
    - ``reboot``: the robot restarts: as ``drop``, and its motors come back with the
      stiffness they boot with, whatever the mind had set.

    The link is lost at the first read that fails, and back at the first reconnection
    attempt, on the backend's schedule (BACKOFF_S), that finds the robot answering. While
    the robot does not answer, or the link is lost, every action fails.
    """

    def __init__(self, kind: str, at_s: float, duration_s: float):
        if kind not in LINK_FAULTS:
            raise ValueError(f"unknown link fault {kind!r}; choose {', '.join(LINK_FAULTS)}")
        if not (math.isfinite(at_s) and at_s >= 0):
            raise ValueError(f"a link fault starts at 0 s or later, not {at_s:g}")
        if not (math.isfinite(duration_s) and duration_s > 0):
            raise ValueError(f"a link fault lasts more than 0 s, not {duration_s:g}")
        self.kind, self.at_s, self.duration_s = kind, float(at_s), float(duration_s)
        self.end_s = self.at_s + self.duration_s
        self.lost_s: Optional[float] = None  # when the backend found the link broken
        self.back_s: Optional[float] = None  # when its reconnection succeeded
        self._late_until: Optional[float] = None  # a frozen read that will be answered

    def robot_answers(self, t: float) -> bool:
        return not (self.at_s <= t + 1e-9 < self.end_s)

    def link_up(self, t: float) -> bool:
        """Whether the backend would call the robot at ``t`` and get an answer."""
        if not self.robot_answers(t):
            return False
        return self.lost_s is None or t + 1e-9 < self.lost_s or \
            (self.back_s is not None and t + 1e-9 >= self.back_s)

    def sample(self, t: float) -> str:
        """What the backend's read due at ``t`` gives: OK (a reading), SKIPPED (the backend
        was still waiting for an earlier read, so this slot passed) or MISSING (the read
        failed: no reading)."""
        if self._late_until is not None:
            if t + 1e-9 < self._late_until:
                return SKIPPED
            self._late_until = None
        if self.lost_s is None:
            if t + 1e-9 < self.at_s or t + 1e-9 >= self.end_s:
                return OK
            if self.kind == "freeze":
                if self.end_s - t <= CALL_TIMEOUT_S:  # answered late, when it thaws
                    self._late_until = self.end_s
                    return SKIPPED
                self.lost_s = t + CALL_TIMEOUT_S  # the read times out
                self._late_until = self.lost_s
            else:
                self.lost_s = t
            self.back_s = self._reconnected(self.lost_s)
            return MISSING if self.kind != "freeze" else SKIPPED
        if t + 1e-9 < self.back_s:
            return MISSING
        return OK

    def _reconnected(self, lost: float) -> float:
        """When the backend's reconnection succeeds, lost at ``lost``."""
        t, attempt = lost, 0
        while True:
            t += BACKOFF_S[min(attempt, len(BACKOFF_S) - 1)]
            attempt += 1
            if t + 1e-9 >= self.end_s:
                return t
            if self.kind == "freeze":  # the attempt hangs until the robot answers
                if self.end_s <= t + CONNECT_RETRY_S:
                    return self.end_s
                t += CONNECT_RETRY_S

    def waiting(self, t: float) -> bool:
        """Whether the backend is still waiting for a frozen robot's answer at ``t``: it
        does nothing else meanwhile (its loop is blocked in the read)."""
        return self._late_until is not None and t + 1e-9 < self._late_until

    def describe(self) -> dict:
        return {"kind": self.kind, "at_s": self.at_s, "duration_s": self.duration_s,
                "lost_s": self.lost_s, "back_s": self.back_s}
