"""Stream function of eq. (4), c_bound, and the per-robot avoidance state of Algorithm 1."""

from __future__ import annotations

import math

import numpy as np

from formation_control.avoidance.cylinder import Cylinders, virtual_cylinders
from formation_control.avoidance.intervals import Intervals, find_intervals
from formation_control.avoidance.kernel import LoopCylinders
from formation_control.avoidance.params import AvoidanceParams

BACKENDS = ("numba", "python", "numpy")
SIDE_SIGN = np.array(
    [-1.0, 1.0]
)  # the robot passes an LHS cylinder on its right (psi < 0), RHS on its left


def stream_value(
    x_m: np.ndarray, y_m: np.ndarray, radius_m: np.ndarray, flow_speed: float
) -> np.ndarray:
    """psi = U y - U r^2 y / (x^2 + y^2) in the cylinder frame (flow along +x); 0 inside the
    cylinder."""
    rho2 = np.maximum(x_m * x_m + y_m * y_m, radius_m * radius_m)
    return flow_speed * y_m * (1.0 - radius_m * radius_m / np.where(rho2 > 0.0, rho2, 1.0))


def robot_stream_value(cyl: Cylinders, flow_speed: float) -> np.ndarray:
    """The robot's own stream value per side: psi at -p_cyl (robot frame aligned with the flow).
    (..., 2)"""
    return stream_value(-cyl.centre_m[..., 0], -cyl.centre_m[..., 1], cyl.radius_m, flow_speed)


def bound_value(radius_m: np.ndarray, d_stop_m: float, flow_speed: float) -> np.ndarray:
    """c_bound per side: the stream value of the streamline abeam the cylinder (x = 0) at
    d_stop from its *surface*, y = -/+ (r + d_stop) for LHS/RHS. (..., 2)"""
    y = SIDE_SIGN * (radius_m + d_stop_m)
    return stream_value(np.zeros_like(y), y, radius_m, flow_speed)


def clear_of_bound(c: np.ndarray, c_bound: np.ndarray) -> np.ndarray:
    """The stream value that passes at least as wide as c_bound on the side's passing side."""
    return np.where(SIDE_SIGN > 0, np.maximum(c, c_bound), np.minimum(c, c_bound))


class StreamAvoidance:
    """Algorithm 1 for (W, F) robots at once, carrying avoid flags, alpha_start and c_desired.

    Per step: intervals -> virtual cylinders -> stream values c -> c_desired. When a side starts
    avoiding, c_desired = c clipped to c_bound; while avoiding, the cylinder is the same while
    |alpha_start| does not shrink by more than ``same_tolerance``; a new one resets c_desired to
    the (bound-checked) current c.
    """

    def __init__(
        self, params: AvoidanceParams, angles_rad: np.ndarray, backend: str = "numba"
    ) -> None:
        """``backend``: 'numba' (the batched fast path), 'python' (the same loops in the
        interpreter: fastest for one robot, and a controller then never imports numba) or 'numpy'
        (the reference both are tested against)."""
        self.p = params
        self.angles_rad = np.asarray(angles_rad, dtype=float)
        if backend == "numba":
            from formation_control.avoidance.fast import FastCylinders

            self._cylinders = FastCylinders(self.angles_rad, params)
        elif backend == "python":
            self._cylinders = LoopCylinders(self.angles_rad, params)
        elif backend == "numpy":
            self._cylinders = self._reference_cylinders
        else:
            raise ValueError(f"backend must be one of {', '.join(BACKENDS)}, got '{backend}'")
        self._avoid: np.ndarray | None = None  # (W, F, 2)
        self._alpha_start: np.ndarray | None = None  # (W, F, 2) outward angle u of the start ray
        self.c_desired: np.ndarray | None = None  # (W, F, 2)

    def reset(self) -> None:
        self._avoid = self._alpha_start = self.c_desired = None

    def _reference_cylinders(self, ranges_m: np.ndarray) -> tuple[Intervals, Cylinders]:
        iv = find_intervals(ranges_m, self.angles_rad, self.p.detect_range_m, self.p.gap_beams)
        return iv, virtual_cylinders(ranges_m, self.angles_rad, iv, self.p)

    def update(self, ranges_m: np.ndarray) -> tuple[Intervals, Cylinders, np.ndarray]:
        """One step from scans (W, F, B). Returns intervals, cylinders and c (W, F, 2)."""
        p = self.p
        iv, cyl = self._cylinders(ranges_m)
        c = robot_stream_value(cyl, p.flow_speed)
        start_u = iv.u_rad[np.arange(2), iv.start]  # (W, F, 2) outward angle of each start ray
        bounded = clear_of_bound(c, bound_value(cyl.radius_m, p.d_stop_m, p.flow_speed))
        avoid = iv.valid
        if self._avoid is None:
            self._avoid = np.zeros_like(avoid)
            self._alpha_start = np.zeros_like(start_u)
            self.c_desired = np.zeros_like(c)
        same = (
            self._avoid
            & avoid
            & (start_u >= self._alpha_start - math.radians(p.same_tolerance_deg))
        )
        self.c_desired = np.where(avoid & ~same, bounded, np.where(avoid, self.c_desired, 0.0))
        self._avoid, self._alpha_start = avoid, np.where(avoid, start_u, 0.0)
        return iv, cyl, c

    @property
    def avoid(self) -> np.ndarray:
        """(W, F, 2) avoid flags of the last update."""
        return self._avoid
