"""The Observer's eye (Sec. 5.2.2): an offscreen camera, the red marker found by its
chromaticity, and back-projection from the marker's pixel to the Mediator's shoulder
angle through the camera's geometry (a pinhole ray meeting the plane the arm moves in),
calibrated against a few known poses of the Mediator's arm. The simulator's own joint
angles are never read here."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Optional

import numpy as np
import pybullet as p


def _norm(v):
    n = math.sqrt(sum(x * x for x in v))
    return tuple(x / n for x in v)


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


class Camera:
    def __init__(self, cfg: dict, client: int):
        self.cfg, self.client = cfg, client
        self.w, self.h = int(cfg["width"]), int(cfg["height"])
        self.eye, self.target = tuple(cfg["eye"]), tuple(cfg["target"])
        self.view = p.computeViewMatrix(self.eye, self.target, (0, 0, 1))
        self.proj = p.computeProjectionMatrixFOV(float(cfg["vfov_deg"]), self.w / self.h,
                                                 float(cfg["near"]), float(cfg["far"]))
        f = _norm(tuple(t - e for t, e in zip(self.target, self.eye)))
        r = _norm(_cross(f, (0, 0, 1)))
        self.axes = (r, _cross(r, f), f)  # right, up, forward
        # the projection's own vertical field of view, and the horizontal it implies
        self.tan_v = math.tan(math.radians(float(cfg["vfov_deg"])) / 2)
        self.tan_h = self.tan_v * self.w / self.h

    def render(self, light: dict) -> np.ndarray:
        img = p.getCameraImage(self.w, self.h, self.view, self.proj,
                               renderer=p.ER_TINY_RENDERER, flags=p.ER_NO_SEGMENTATION_MASK,
                               lightDirection=light["direction"], lightColor=light["color"],
                               lightAmbientCoeff=light["ambient"],
                               lightDiffuseCoeff=light["diffuse"], shadow=int(light["shadow"]),
                               physicsClientId=self.client)[2]
        return np.asarray(img, dtype=np.uint8).reshape(self.h, self.w, 4)[:, :, :3]

    def ray(self, u: float, v: float):
        """The world direction through pixel (u, v) (column, row; centre of the pixel)."""
        x = (2 * (u + 0.5) / self.w - 1) * self.tan_h
        y = (1 - 2 * (v + 0.5) / self.h) * self.tan_v
        r, up, f = self.axes
        return tuple(r[i] * x + up[i] * y + f[i] for i in range(3))

    def on_plane_y(self, u: float, v: float, y: float):
        """Where the ray through (u, v) meets the plane y = const."""
        d = self.ray(u, v)
        t = (y - self.eye[1]) / d[1]
        return tuple(self.eye[i] + t * d[i] for i in range(3))


def find_marker(rgb: np.ndarray, rule: dict) -> Optional[tuple[float, float]]:
    """The red marker's centroid (column, row), or None when it is not seen. Red is a
    share of the brightness (chromaticity r = R / (R + G + B)), so the rule holds in dim
    light and in shadow, where fixed RGB thresholds fail."""
    red = rgb[:, :, 0].astype(np.int16)
    total = red + rgb[:, :, 1] + rgb[:, :, 2]  # at most 765: int16 holds it
    share = int(round(rule["min_red_share"] * 16))  # in sixteenths: products stay in int16
    mask = (red * 16 > total * share) & (red >= rule["min_red"])
    rows, cols = np.nonzero(mask)
    if rows.size < rule["min_pixels"]:
        return None
    return float(cols.mean()), float(rows.mean())


def draw_marker(rgb: np.ndarray, centre, size: int = 6) -> np.ndarray:
    """A copy of the frame with a green cross on the detected centre."""
    out = rgb.copy()
    if centre is None:
        return out
    u, v = int(round(centre[0])), int(round(centre[1]))
    h, w = out.shape[:2]
    out[max(0, v - size):min(h, v + size + 1), max(0, u - 1):min(w, u + 2)] = (0, 255, 0)
    out[max(0, v - 1):min(h, v + 2), max(0, u - size):min(w, u + size + 1)] = (0, 255, 0)
    return out


@dataclass
class Calibration:
    """The arm's circle in the plane of shoulder pitch, fitted from known poses."""

    plane_y: float
    centre_x: float
    centre_z: float
    radius: float
    offset: float  # angle of the fitted circle's zero against the joint's zero
    rms_rad: float
    poses: int

    def angle(self, point) -> float:
        """Shoulder pitch for a point on the plane: positive pitch lowers the hand."""
        a = math.atan2(-(point[2] - self.centre_z), point[0] - self.centre_x) + self.offset
        return math.atan2(math.sin(a), math.cos(a))

    def as_dict(self) -> dict:
        return asdict(self)


def calibrate(points, angles, plane_y: float) -> Calibration:
    """Least-squares circle through the marker's plane points, then the angle offset."""
    xs = np.array([pt[0] for pt in points])
    zs = np.array([pt[2] for pt in points])
    # x^2 + z^2 + D x + E z + F = 0
    A = np.column_stack([xs, zs, np.ones_like(xs)])
    b = -(xs ** 2 + zs ** 2)
    (D, E, F), *_ = np.linalg.lstsq(A, b, rcond=None)
    cx, cz = -D / 2, -E / 2
    radius = math.sqrt(max(cx ** 2 + cz ** 2 - F, 0.0))
    raw = np.arctan2(-(zs - cz), xs - cx)
    diff = np.arctan2(np.sin(np.array(angles) - raw), np.cos(np.array(angles) - raw))
    offset = float(math.atan2(np.sin(diff).mean(), np.cos(diff).mean()))
    cal = Calibration(plane_y, float(cx), float(cz), radius, offset, 0.0, len(points))
    errs = [cal.angle(pt) - a for pt, a in zip(points, angles)]
    cal.rms_rad = float(math.sqrt(sum(e * e for e in errs) / len(errs)))
    return cal
