"""Prediction (Eq. 4.1, 4.2; docs/rules.md, section 3), behind a predictor interface.

``asaf`` (the default) reproduces every prediction the thesis printed: with the direction
``s`` fixed when prediction starts and ``step = s * |d_k - d_(k-1)|``, it predicts
``p_(k,j) = d_k + j * step`` at times ``t_k + j * (t_k - t_(k-1))``. A reading that moves
against the direction is taken as noise: its magnitude keeps the direction.

Predictions are one *prediction period* apart (the thesis's 0.52 s sampling, Table 6.10),
whatever the sensor's rate: with ``lag`` readings per prediction period, the step is the
change over the last ``lag`` readings (scaled up while fewer have come). At the thesis's
sampling ``lag`` is 1 and this is the rule above; a 10 ms sensor decides 52 times as
often with the same lookahead.

Two others are there for comparison: ``velocity`` (constant velocity, signed step) and
``kalman`` (a constant-velocity Kalman filter over the trusted readings).
"""

from __future__ import annotations

import math
from typing import NamedTuple, Protocol

import numpy as np


class Forecast(NamedTuple):
    values: tuple[float, ...]
    times: tuple[float, ...]


class Predictor(Protocol):
    name: str

    def reset(self) -> None: ...

    def predict(self, times: list, values: list, direction: int, horizon: int,
                lag: int = 1) -> Forecast: ...


def _span(times, values, lag, noise=0.0):
    """(change, time) over one prediction period: the last ``lag`` readings, scaled up
    while fewer have come. What is scaled up is the change beyond ``noise`` (twice the
    similarity epsilon): a few readings of a still joint, a millisecond apart, show noise
    alone, and scaled to a prediction period it would look like a push."""
    i = min(lag, len(values) - 1)
    scale = lag / i
    change = values[-1] - values[-1 - i]
    if i < lag and noise > 0.0:
        change = math.copysign(max(0.0, abs(change) - noise), change)
    return change * scale, (times[-1] - times[-1 - i]) * scale


def _line(d_k, t_k, step, dt, horizon) -> Forecast:
    """``horizon`` predictions on a straight line from (t_k, d_k): j steps and j
    intervals on for the j-th."""
    values, times = [], []
    for j in range(1, horizon + 1):
        values.append(d_k + j * step)
        times.append(t_k + j * dt)
    return _forecast(Forecast, (tuple(values), tuple(times)))


_forecast = tuple.__new__  # a Forecast made without its generated __new__'s Python call


class AsafPredictor:
    name = "asaf"
    signed = False  # the rule's step: the magnitude of the change, in the fixed direction
    noise = 0.0  # the change noise alone may show (the mind sets twice the similarity epsilon)

    def reset(self) -> None:
        pass

    def predict(self, times, values, direction, horizon, lag=1) -> Forecast:
        change, dt = _span(times, values, lag, self.noise)
        step = change if self.signed else direction * abs(change)
        return _line(values[-1], times[-1], step, dt, horizon)


class VelocityPredictor(AsafPredictor):
    """Constant velocity: the signed change, repeated."""

    name = "velocity"
    signed = True


class KalmanPredictor:
    """A constant-velocity Kalman filter (state: angle, angular velocity), filtered over
    the trusted readings and extrapolated ``horizon`` sampling periods ahead.

    ``q`` is the process noise (rad^2/s^3, white acceleration), ``r`` the measurement
    noise (rad^2); the default ``r`` is the variance of NAO's 12-bit quantisation."""

    name = "kalman"

    def __init__(self, q: float = 0.05, r: float = (2 * np.pi / 4096) ** 2 / 12):
        self.q, self.r = q, r
        self.reset()

    def reset(self) -> None:
        self.x = None
        self.P = None

    def _update(self, z: float, dt: float) -> None:
        if self.x is None:
            self.x = np.array([z, 0.0])
            self.P = np.diag([self.r, 1.0])
            return
        dt = max(dt, 1e-6)
        F = np.array([[1.0, dt], [0.0, 1.0]])
        Q = self.q * np.array([[dt ** 3 / 3, dt ** 2 / 2], [dt ** 2 / 2, dt]])
        x = F @ self.x
        P = F @ self.P @ F.T + Q
        K = P[:, 0] / (P[0, 0] + self.r)
        self.x = x + K * (z - x[0])
        self.P = P - np.outer(K, P[0, :])

    def _filter(self, times, values):
        """Filter what came since the last call: all of ``values`` the first time, then
        the newest (predict is called once per trusted reading)."""
        if self.x is None:
            for i, z in enumerate(values):
                self._update(z, times[i] - times[i - 1] if i else 0.0)
        else:
            self._update(values[-1], times[-1] - times[-2])

    def predict(self, times, values, direction, horizon, lag=1) -> Forecast:
        self._filter(times, values)
        _, dt = _span(times, values, lag)
        angle, rate = self.x
        t_k = times[-1]
        return Forecast(tuple(float(angle + rate * j * dt) for j in range(1, horizon + 1)),
                        tuple(t_k + j * dt for j in range(1, horizon + 1)))


PREDICTORS = {"asaf": AsafPredictor, "velocity": VelocityPredictor, "kalman": KalmanPredictor}


def make_predictor(name: str) -> Predictor:
    try:
        return PREDICTORS[name]()
    except KeyError:
        raise ValueError(f"unknown predictor {name!r}; choose {', '.join(PREDICTORS)}") from None
