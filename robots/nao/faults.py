"""Sensor faults injected into the simulated elbow encoder (``asaf-bdi run --fault``), so
that the Sensory Malfunction Pain responses can be tried online, not only on hand-made
CSV files. The amounts are robot.yaml's ``faults``:

- ``nan``: from the fault's time on, every reading is not a number (a broken line);
- ``stuck``: from then on, the encoder repeats the reading it gave at that time;
- ``spike``: one reading ``spike_rad`` above the true angle, then true readings again;
- ``dropout``: ``dropout_readings`` readings are missing, then true readings again;
- ``noise``: from then on, Gaussian noise of ``noise_rad`` on every reading.

How the mind classifies them (SMP 3.1 temporary, 3.2 damaged) is the kernel's
(asaf_bdi/asaf/special.py); ``asaf-bdi bench faults`` measures it.
"""

from __future__ import annotations

import math
from typing import Optional

FAULTS = ("nan", "stuck", "spike", "dropout", "noise")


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
        if kind == "spike" and n >= 1 or kind == "dropout" and n >= int(self.cfg["dropout_readings"]):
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
        if kind == "dropout":
            return None
        q = self.sensor.quantum
        return round((true + self.rng.gauss(0.0, float(self.cfg["noise_rad"]))) / q) * q
