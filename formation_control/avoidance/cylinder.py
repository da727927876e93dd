"""Virtual cylinders from scan intervals: the paper's triangle circumcircle, or a least-squares
circle over every point of the interval; a documented default when no circle fits."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from formation_control.avoidance.intervals import Intervals, interval_points
from formation_control.avoidance.params import AvoidanceParams


@dataclass
class Cylinders:
    """Per side (axis -1 of size 2, or -2 before xy): ``...`` = (W, F)."""

    centre_m: np.ndarray  # (..., 2, 2) cylinder centre in the robot frame (x forward, y left)
    radius_m: np.ndarray  # (..., 2)
    rays: np.ndarray  # (..., 2, 3, 2) [range_m, angle_rad] of the start, shortest (m) and end rays
    fitted: (
        np.ndarray
    )  # (..., 2) bool: a circle was fitted (False: default cylinder or no interval)

    @property
    def shortest_m(self) -> np.ndarray:
        """||p_m||, (..., 2)."""
        return self.rays[..., 1, 0]


def circumcircle(
    p1: np.ndarray, p2: np.ndarray, p3: np.ndarray, eps: float = 1e-9
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Circle through three points (..., 2): centre (..., 2), radius (...), ok (...)
    (not collinear)."""
    a, b = p2 - p1, p3 - p1
    d = 2.0 * (a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0])
    ok = np.abs(d) > eps
    d = np.where(ok, d, 1.0)
    aa, bb = np.sum(a * a, axis=-1), np.sum(b * b, axis=-1)
    ux = (b[..., 1] * aa - a[..., 1] * bb) / d
    uy = (a[..., 0] * bb - b[..., 0] * aa) / d
    off = np.stack([ux, uy], axis=-1)
    return p1 + off, np.hypot(ux, uy), ok


def lsq_circle(xy: np.ndarray, mask: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Algebraic (Kasa) least-squares circle over the masked points ``xy`` (..., S, 2).

    Minimises sum (x^2 + y^2 + D x + E y + G)^2; returns centre (..., 2), radius (...), ok (...).
    """
    w = mask.astype(float)
    x, y = xy[..., 0], xy[..., 1]
    z = x * x + y * y
    cols = [x, y, np.ones_like(x)]
    A = np.stack(
        [np.stack([np.sum(w * ci * cj, axis=-1) for cj in cols], axis=-1) for ci in cols], axis=-2
    )
    rhs = -np.stack([np.sum(w * ci * z, axis=-1) for ci in cols], axis=-1)
    det = np.linalg.det(A)
    ok = (mask.sum(axis=-1) >= 3) & (np.abs(det) > 1e-12)
    A = np.where(ok[..., None, None], A, np.eye(3))
    sol = np.linalg.solve(A, np.where(ok[..., None], rhs, 0.0)[..., None])[..., 0]
    centre = -0.5 * sol[..., :2]
    r2 = np.sum(centre * centre, axis=-1) - sol[..., 2]
    ok &= r2 > 0.0
    return centre, np.sqrt(np.maximum(r2, 0.0)), ok


def virtual_cylinders(
    ranges_m: np.ndarray, angles_rad: np.ndarray, iv: Intervals, p: AvoidanceParams
) -> Cylinders:
    """The virtual cylinder of each side's foremost interval (paper Section 4.1 and its Remark).

    Degenerate cases (fewer than 3 rays, collinear points, no positive radius, a radius above
    ``max_radius_m``, or a centre nearer than the shortest ray) get the default cylinder: radius
    max(default_radius, half the start-end chord) capped at max_radius, centred behind p_m.
    """
    xy, mask = interval_points(ranges_m, angles_rad, iv)  # (..., 2, S, 2), (..., 2, S)
    r = np.where(mask, ranges_m[..., iv.order], np.inf)  # (..., 2, S)
    idx = np.arange(r.shape[-1])
    start, end = iv.start, iv.end
    inner = mask & (idx > start[..., None]) & (idx < end[..., None])
    has_inner = inner.any(axis=-1)
    m = np.where(has_inner, np.argmin(np.where(inner, r, np.inf), axis=-1), np.argmin(r, axis=-1))

    ang = np.broadcast_to(angles_rad[iv.order], r.shape)
    keys = np.stack([start, m, end], axis=-1)  # (..., 2, 3)
    rays = np.stack(
        [np.take_along_axis(np.where(mask, r, 0.0), keys, -1), np.take_along_axis(ang, keys, -1)],
        -1,
    )
    pts = np.stack(
        [rays[..., 0] * np.cos(rays[..., 1]), rays[..., 0] * np.sin(rays[..., 1])], axis=-1
    )  # (...,2,3,2)
    if p.circle_fit == "triangle":
        centre, radius, ok = circumcircle(pts[..., 0, :], pts[..., 1, :], pts[..., 2, :])
        ok &= has_inner
    else:
        centre, radius, ok = lsq_circle(xy, mask)
    pm = pts[..., 1, :]
    pm_norm = np.maximum(np.hypot(pm[..., 0], pm[..., 1]), 1e-9)
    ok &= (
        (radius <= p.max_radius_m)
        & (np.hypot(centre[..., 0], centre[..., 1]) > pm_norm)
        & iv.valid
    )
    span = pts[..., 2, :] - pts[..., 0, :]
    chord = 0.5 * np.hypot(span[..., 0], span[..., 1])
    r_def = np.minimum(np.maximum(p.default_radius_m, chord), p.max_radius_m)
    c_def = pm * ((pm_norm + r_def) / pm_norm)[..., None]
    centre = np.where(ok[..., None], centre, c_def)
    radius = np.where(ok, radius, r_def)
    valid = iv.valid
    return Cylinders(
        centre_m=np.where(valid[..., None], centre, 0.0),
        radius_m=np.where(valid, radius, 0.0),
        rays=np.where(valid[..., None, None], rays, 0.0),
        fitted=ok & valid,
    )
