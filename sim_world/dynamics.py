"""Unicycle dynamics of eq. (5), integrated exactly over one step (paper-notes §1).

State layout along the last axis: ``[x_m, y_m, v_mps, alpha_rad, omega_radps]``.
Input layout: ``[a_mps2, beta_radps2]``.
"""

from __future__ import annotations

import numpy as np

from sim_world.atan2 import atan2

X, Y, V, ALPHA, OMEGA = range(5)

_ATAN2 = np.frompyfunc(atan2, 2, 1)


def atan2_array(y: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Element-wise ``sim_world.atan2.atan2``, the world's bearing function: the numpy
    specifications' copy of what the jitted kernels compute, bit for bit."""
    with np.errstate(invalid="ignore"):  # frompyfunc flags NaN arguments; the result is right
        return np.asarray(_ATAN2(y, x), dtype=np.float64)


def distance(dx_m, dy_m):
    """|(dx, dy)| as sqrt(dx dx + dy dy) [m], the world's distance function, arrays or floats.

    Not ``hypot``: libm's costs ~23 ns a call on this project's 2-core machine (its guard
    against overflow and its extra precision), this ~3 ns, and the world's offsets (metres)
    neither overflow nor underflow; the result is within 1 ulp of the true length. The
    kernels jit this very function, so they and the numpy specifications agree bit for bit.
    """
    return np.sqrt(dx_m * dx_m + dy_m * dy_m)


def wrap_angle(angle_rad: np.ndarray) -> np.ndarray:
    """Wrap to (-pi, pi]."""
    return np.pi - np.mod(np.pi - angle_rad, 2.0 * np.pi)


def unicycle_step(state: np.ndarray, accel: np.ndarray, dt_s: float) -> np.ndarray:
    """One exact step of eq. (5) without noise or limits.

    ``state``: (..., 5); ``accel``: (..., 2). The displacement
    ``v/omega * (sin(alpha + omega dt) - sin alpha, -(cos(alpha + omega dt) - cos alpha))``
    is rewritten as ``v dt sinc(omega dt / 2) (cos, sin)(alpha + omega dt / 2)``, which is
    the same closed form but has no division and tends to ``v dt (cos, sin)(alpha)`` as
    omega -> 0 without a branch.
    """
    v, alpha, omega = state[..., V], state[..., ALPHA], state[..., OMEGA]
    half_turn = 0.5 * omega * dt_s
    chord = v * dt_s * np.sinc(half_turn / np.pi)  # np.sinc(x) = sin(pi x) / (pi x)
    mid = alpha + half_turn
    out = np.empty_like(state)
    out[..., X] = state[..., X] + chord * np.cos(mid)
    out[..., Y] = state[..., Y] + chord * np.sin(mid)
    out[..., V] = v + dt_s * accel[..., 0]
    out[..., ALPHA] = alpha + dt_s * omega
    out[..., OMEGA] = omega + dt_s * accel[..., 1]
    return out


def clip_inputs(accel: np.ndarray, a_max: float, beta_max: float) -> np.ndarray:
    """Clip ``[a, beta]`` (..., 2) to the acceleration limits."""
    return np.stack(
        [np.clip(accel[..., 0], -a_max, a_max), np.clip(accel[..., 1], -beta_max, beta_max)],
        axis=-1,
    )


def braking_inputs(state: np.ndarray, dt_s: float, a_max: float, beta_max: float) -> np.ndarray:
    """``[a, beta]`` (..., 2) that bring speed and yaw rate to zero as fast as the limits allow
    (a base whose command timed out: diff_drive_controller's ``cmd_vel_timeout``)."""
    stop = np.stack([-state[..., V] / dt_s, -state[..., OMEGA] / dt_s], axis=-1)
    return clip_inputs(stop, a_max, beta_max)


def apply_limits(state: np.ndarray, v_max: float, omega_max: float) -> None:
    """In place: speed to [0, v_max], |omega| to omega_max, heading wrapped to (-pi, pi]."""
    np.clip(state[..., V], 0.0, v_max, out=state[..., V])
    np.clip(state[..., OMEGA], -omega_max, omega_max, out=state[..., OMEGA])
    state[..., ALPHA] = wrap_angle(state[..., ALPHA])


def process_noise(state: np.ndarray, std: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """Noise ``w ~ N(0, diag(std^2))`` drawn in the robot frame, position part rotated to the
    world.

    ``state``: (..., 5) (its heading rotates the noise); ``std``: (5,); ``normal``: (..., 5)
    standard normal draws. Returns (..., 5).
    """
    w = normal * std
    c, s = np.cos(state[..., ALPHA]), np.sin(state[..., ALPHA])
    out = w.copy()
    out[..., X] = c * w[..., X] - s * w[..., Y]
    out[..., Y] = s * w[..., X] + c * w[..., Y]
    return out
