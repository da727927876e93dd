"""``find_intervals`` + ``virtual_cylinders`` for one robot as plain loops: one source, run two
ways.

``fast.py`` compiles ``robot_cylinders`` with numba and runs it over a batch in parallel; the
``python`` backend (``LoopCylinders``) runs the same function in the interpreter, robot by robot,
for a controller node: on one robot that beats the numpy reference's hundred small array
operations, and the node never loads numba (memory). Same rules, same outputs as the numpy
reference; ``test_avoidance_fast.py`` checks both ways against it.
"""

from __future__ import annotations

import math

import numpy as np

from formation_control.avoidance.cylinder import Cylinders
from formation_control.avoidance.intervals import Intervals, front_beams
from formation_control.avoidance.params import AvoidanceParams


def robot_cylinders(
    ranges,
    near,
    order,
    cs,
    sn,
    i0,
    detect,
    gap,
    lsq,
    default_r,
    max_r,
    valid,
    start,
    end,
    centre,
    radius,
    rays,
    fitted,
):  # pragma: no cover - also jitted
    """One robot's scan ``ranges`` (B,) -> per side: valid, start, end (2,), centre (2, 2),
    radius (2,), rays (2, 3, 2), fitted (2,), written in place. ``near``: some reading is within
    ``detect`` (False: no interval on either side, found without the loops; the caller knows
    it from one array operation over the batch). ``order``, ``cs``, ``sn`` (2, S): u-ordered
    front beams and their cos/sin; ``i0`` the first beam with u > 0."""
    S = order.shape[1]
    r = np.empty((2, S))
    hit = np.zeros((2, S), dtype=np.bool_)
    filled = np.zeros((2, S), dtype=np.bool_)
    merged = np.zeros(2, dtype=np.bool_)
    for k in range(2):
        valid[k] = False
        start[k], end[k] = 0, S - 1
        if not near:
            continue
        for j in range(S):
            r[k, j] = ranges[order[k, j]]
            hit[k, j] = r[k, j] < detect
            filled[k, j] = hit[k, j]
        for aa in range(1, gap + 1):
            for bb in range(1, gap + 2 - aa):
                for j in range(aa, S - bb):
                    if hit[k, j - aa] and hit[k, j + bb]:
                        filled[k, j] = True
        s0 = -1
        for j in range(i0, S):
            if filled[k, j]:
                s0 = j
                break
        if s0 < 0:
            continue
        valid[k] = True
        s1 = S - 1
        for j in range(s0 + 1, S):
            if not filled[k, j]:
                s1 = j - 1
                break
        if s0 == i0:
            nb = 0
            while nb < i0 and filled[k, i0 - 1 - nb]:
                nb += 1
            if nb > 0:
                merged[k] = True
                s0 = i0 - nb
        start[k], end[k] = s0, s1
    if merged[0] and merged[1]:
        if end[0] >= end[1]:
            valid[1] = False
        else:
            valid[0] = False
    for k in range(2):
        fitted[k] = False
        centre[k, 0] = centre[k, 1] = radius[k] = 0.0
        for q in range(3):
            rays[k, q, 0] = rays[k, q, 1] = 0.0
        if not valid[k]:
            continue
        s0, s1 = start[k], end[k]
        # the shortest ray strictly inside the interval, else the interval's shortest
        m, best, n_inner = -1, math.inf, 0
        for j in range(s0 + 1, s1):
            if hit[k, j]:
                n_inner += 1
                if r[k, j] < best:
                    best, m = r[k, j], j
        if m < 0:
            for j in range(s0, s1 + 1):
                if hit[k, j] and r[k, j] < best:
                    best, m = r[k, j], j
        px = np.empty(3)
        py = np.empty(3)
        for q in range(3):
            j = s0 if q == 0 else (m if q == 1 else s1)
            rays[k, q, 0] = r[k, j]
            rays[k, q, 1] = math.atan2(sn[k, j], cs[k, j])
            px[q], py[q] = r[k, j] * cs[k, j], r[k, j] * sn[k, j]
        ok = False
        cx = cy = rad = 0.0
        if lsq:
            sxx = sxy = sx = syy = sy = sw = sxz = syz = sz = 0.0
            for j in range(s0, s1 + 1):
                if hit[k, j]:
                    x, y = r[k, j] * cs[k, j], r[k, j] * sn[k, j]
                    z = x * x + y * y
                    sxx += x * x
                    sxy += x * y
                    sx += x
                    syy += y * y
                    sy += y
                    sw += 1.0
                    sxz += x * z
                    syz += y * z
                    sz += z
            det = (
                sxx * (syy * sw - sy * sy)
                - sxy * (sxy * sw - sy * sx)
                + sx * (sxy * sy - syy * sx)
            )
            if sw >= 3.0 and abs(det) > 1e-12:
                b0, b1, b2 = -sxz, -syz, -sz
                d_ = (
                    b0 * (syy * sw - sy * sy)
                    - sxy * (b1 * sw - sy * b2)
                    + sx * (b1 * sy - syy * b2)
                ) / det
                e_ = (
                    sxx * (b1 * sw - b2 * sy)
                    - b0 * (sxy * sw - sy * sx)
                    + sx * (sxy * b2 - b1 * sx)
                ) / det
                g_ = (
                    sxx * (syy * b2 - sy * b1)
                    - sxy * (sxy * b2 - b1 * sx)
                    + b0 * (sxy * sy - syy * sx)
                ) / det
                cx, cy = -0.5 * d_, -0.5 * e_
                r2 = cx * cx + cy * cy - g_
                if r2 > 0.0:
                    ok, rad = True, math.sqrt(r2)
        elif n_inner > 0:
            ax, ay = px[1] - px[0], py[1] - py[0]
            bx, by = px[2] - px[0], py[2] - py[0]
            d = 2.0 * (ax * by - ay * bx)
            if abs(d) > 1e-9:
                aa2, bb2 = ax * ax + ay * ay, bx * bx + by * by
                ux, uy = (by * aa2 - ay * bb2) / d, (ax * bb2 - bx * aa2) / d
                cx, cy, rad, ok = px[0] + ux, py[0] + uy, math.hypot(ux, uy), True
        pm = max(math.hypot(px[1], py[1]), 1e-9)
        ok = ok and rad <= max_r and math.hypot(cx, cy) > pm
        if not ok:  # the default cylinder of the Remark
            rad = min(max(default_r, 0.5 * math.hypot(px[2] - px[0], py[2] - py[0])), max_r)
            cx, cy = px[1] * (pm + rad) / pm, py[1] * (pm + rad) / pm
        centre[k, 0], centre[k, 1] = cx, cy
        radius[k] = rad
        fitted[k] = ok


class LoopCylinders:
    """Precomputed beam tables for one lidar geometry; ``robot_cylinders`` per robot."""

    def __init__(self, angles_rad: np.ndarray, params: AvoidanceParams) -> None:
        self.p = params
        self.order, self.u, self.i0 = front_beams(np.asarray(angles_rad, dtype=float))
        ang = np.asarray(angles_rad, dtype=float)[self.order]
        self.cos, self.sin = np.ascontiguousarray(np.cos(ang)), np.ascontiguousarray(np.sin(ang))

    def __call__(self, ranges_m: np.ndarray) -> tuple[Intervals, Cylinders]:
        """Intervals (``hit`` left None) and cylinders of scans (W, F, B)."""
        ranges = np.ascontiguousarray(ranges_m, dtype=np.float64)
        W, F = ranges.shape[:2]
        out = (
            np.empty((W, F, 2), dtype=bool),
            np.empty((W, F, 2), dtype=np.int64),
            np.empty((W, F, 2), dtype=np.int64),
            np.empty((W, F, 2, 2)),
            np.empty((W, F, 2)),
            np.empty((W, F, 2, 3, 2)),
            np.empty((W, F, 2), dtype=bool),
        )
        p = self.p
        self._run(
            ranges,
            np.any(ranges < p.detect_range_m, axis=-1),
            self.order,
            self.cos,
            self.sin,
            self.i0,
            p.detect_range_m,
            p.gap_beams,
            p.circle_fit == "lsq",
            p.default_radius_m,
            p.max_radius_m,
            *out,
        )
        valid, start, end, centre, radius, rays, fitted = out
        return Intervals(valid, start, end, self.u, self.order, self.i0, None), Cylinders(
            centre, radius, rays, fitted
        )

    @staticmethod
    def _run(
        ranges,
        near,
        order,
        cs,
        sn,
        i0,
        detect,
        gap,
        lsq,
        default_r,
        max_r,
        valid,
        start,
        end,
        centre,
        radius,
        rays,
        fitted,
    ) -> None:
        for w in range(ranges.shape[0]):
            for f in range(ranges.shape[1]):
                robot_cylinders(
                    ranges[w, f],
                    near[w, f],
                    order,
                    cs,
                    sn,
                    i0,
                    detect,
                    gap,
                    lsq,
                    default_r,
                    max_r,
                    valid[w, f],
                    start[w, f],
                    end[w, f],
                    centre[w, f],
                    radius[w, f],
                    rays[w, f],
                    fitted[w, f],
                )
