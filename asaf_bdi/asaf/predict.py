"""Prediction (Eq. 4.1, 4.2; Sec. 3 of the ASAF rules), behind a predictor interface.

``asaf`` (the default) reproduces every prediction the thesis printed: with the direction
``s`` fixed when prediction starts and ``step = s * |d_k - d_(k-1)|``, it predicts
``p_(k,j) = d_k + j * step`` at times ``t_k + j * (t_k - t_(k-1))``. A reading that moves
against the direction is taken as noise: its magnitude keeps the direction.

Two others are there for comparison: ``velocity`` (constant velocity, signed step) and
``kalman`` (a constant-velocity Kalman filter over the trusted readings).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np


@dataclass(frozen=True)
class Forecast:
    values: tuple[float, ...]
    times: tuple[float, ...]


class Predictor(Protocol):
    name: str

    def reset(self) -> None: ...

    def predict(self, times: list, values: list, direction: int, horizon: int) -> Forecast: ...


def _times(times, horizon):
    t, dt = times[-1], times[-1] - times[-2]
    return tuple(t + j * dt for j in range(1, horizon + 1))


class AsafPredictor:
    name = "asaf"

    def reset(self) -> None:
        pass

    def predict(self, times, values, direction, horizon) -> Forecast:
        d_k = values[-1]
        step = direction * abs(values[-1] - values[-2])
        return Forecast(tuple(d_k + j * step for j in range(1, horizon + 1)), _times(times, horizon))


class VelocityPredictor:
    """Constant velocity: the signed last step, repeated."""

    name = "velocity"

    def reset(self) -> None:
        pass

    def predict(self, times, values, direction, horizon) -> Forecast:
        d_k = values[-1]
        step = values[-1] - values[-2]
        return Forecast(tuple(d_k + j * step for j in range(1, horizon + 1)), _times(times, horizon))


class KalmanPredictor:
    """A constant-velocity Kalman filter (state: angle, angular velocity), filtered over
    the trusted readings and extrapolated ``horizon`` sampling periods ahead.

    ``q`` is the process noise (rad^2/s^3, white acceleration), ``r`` the measurement
    noise (rad^2); the default ``r`` is the variance of NAO's 12-bit quantisation."""

    name = "kalman"

    def __init__(self, q: float = 4.0, r: float = (2 * np.pi / 4096) ** 2 / 12):
        self.q, self.r = q, r
        self.reset()

    def reset(self) -> None:
        self.x = None
        self.P = None
        self.seen = 0

    def _filter(self, times, values):
        while self.seen < len(values):
            i = self.seen
            z = values[i]
            if self.x is None:
                self.x = np.array([z, 0.0])
                self.P = np.diag([self.r, 1.0])
            else:
                dt = max(times[i] - times[i - 1], 1e-6)
                F = np.array([[1.0, dt], [0.0, 1.0]])
                Q = self.q * np.array([[dt ** 3 / 3, dt ** 2 / 2], [dt ** 2 / 2, dt]])
                x = F @ self.x
                P = F @ self.P @ F.T + Q
                S = P[0, 0] + self.r
                K = P[:, 0] / S
                self.x = x + K * (z - x[0])
                self.P = P - np.outer(K, P[0, :])
            self.seen += 1

    def predict(self, times, values, direction, horizon) -> Forecast:
        self._filter(times, values)
        dt = times[-1] - times[-2]
        angle, rate = self.x
        return Forecast(tuple(float(angle + rate * j * dt) for j in range(1, horizon + 1)),
                        _times(times, horizon))


PREDICTORS = {"asaf": AsafPredictor, "velocity": VelocityPredictor, "kalman": KalmanPredictor}


def make_predictor(name: str) -> Predictor:
    try:
        return PREDICTORS[name]()
    except KeyError:
        raise ValueError(f"unknown predictor {name!r}; choose {', '.join(PREDICTORS)}") from None
