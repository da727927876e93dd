"""The fixed-width observation of eq. (10), one layout for training, evaluation and the node.

Layout version 3 (``OBS_LAYOUT_VERSION``; width 6 + 2K + 12 + 6 + 4 with K nearest
neighbours, + 2 with a base):

| block | entries | absent default |
| --- | --- | --- |
| e | e_x, e_y [m] in the robot frame, norm clipped to ``E_OBS_MAX_M`` | dead-reckoned |
| own | v0_x, v0_y [m/s] navigator velocity, v [m/s], omega [rad/s] | 0 before the first estimate |
| P_i | K nearest neighbours' (range [m], bearing [rad]), nearest first | (connection zone, 0) |
| P_sensor | per side (LHS, RHS) x (start, m, end) x (range [m], angle [rad]) | (detect range, 0) |
| o_cyl | per side x (x_cyl, y_cyl, r) [m] in the robot frame | (0, 0, 0) |
| stream | per side x (avoid flag, c - c_desired) | (0, 0) |
| base | residual policy only: the base controller's action (a / a_max, beta / beta_max) | - |

In the robot frame, e is e rotated by -alpha; it is dead-reckoned while the navigator is not
heard. v0 is the estimated navigator velocity in the robot frame.

Version 1 gave e in the world frame beside (cos alpha, sin alpha); version 2 gave the same
information (e, alpha) without the world's rotation, which the policy then need not learn, and
added the navigator velocity the tracking law also uses (a follower estimates it from its own
measurements). Version 3 clips the norm of e (the direction is kept): a follower that has
fallen far behind needs only the direction to its slot, and a policy never sees an error larger
than those it was trained on (version 2 policies, fed 5-10 m errors they had never met, could
lock into turning on the spot and lose the formation for good). The stream block is an
addition to eq. (10): the avoidance cost depends on it, so the policy is given it. The base
block is optional within version 3: a residual policy (docs/TRAINING.md) declares its base
controller in policy.json, and its observation ends with that controller's normalised action.
"""

from __future__ import annotations

import numpy as np

from formation_control.avoidance.cylinder import Cylinders

OBS_LAYOUT_VERSION = 3
# norm clip of e in the observation; training starts followers up to this far off (EnvParams)
E_OBS_MAX_M = 3.0


def obs_layout(n_neighbours: int, base: bool = False) -> list[tuple[str, int]]:
    """(block name, width) in order; ``base``: with the residual policy's base action."""
    blocks = [
        ("e", 2),
        ("own", 4),
        ("neighbours", 2 * n_neighbours),
        ("sensor", 12),
        ("cylinders", 6),
        ("stream", 4),
    ]
    return blocks + [("base", 2)] if base else blocks


def obs_width(n_neighbours: int, base: bool = False) -> int:
    return sum(n for _, n in obs_layout(n_neighbours, base))


def nearest_neighbours(
    range_m: np.ndarray,
    bearing_rad: np.ndarray,
    in_range: np.ndarray,
    k: int,
    absent_range_m: float,
) -> np.ndarray:
    """K nearest followers' (range, bearing), nearest first: (W, F, 2K). Column 0 (navigator) is
    skipped."""
    r = np.where(in_range[..., 1:], range_m[..., 1:], np.inf)
    b = np.where(in_range[..., 1:], bearing_rad[..., 1:], 0.0)
    pad = max(0, k - r.shape[-1])
    r = np.concatenate([r, np.full((*r.shape[:-1], pad), np.inf)], axis=-1)
    b = np.concatenate([b, np.zeros((*b.shape[:-1], pad))], axis=-1)
    order = np.argsort(r, axis=-1, kind="stable")[..., :k]
    r, b = np.take_along_axis(r, order, -1), np.take_along_axis(b, order, -1)
    present = np.isfinite(r)
    return np.stack(
        [np.where(present, r, absent_range_m), np.where(present, b, 0.0)], axis=-1
    ).reshape(*r.shape[:-1], 2 * k)


def to_robot_frame(vec: np.ndarray, heading_rad: np.ndarray) -> np.ndarray:
    """World-frame vectors (..., 2) rotated into the frame of robots with heading (...)."""
    c, s = np.cos(heading_rad), np.sin(heading_rad)
    return np.stack(
        [c * vec[..., 0] + s * vec[..., 1], -s * vec[..., 0] + c * vec[..., 1]], axis=-1
    )


def clip_norm(vec: np.ndarray, max_norm: float) -> np.ndarray:
    """Vectors (..., 2) scaled down to at most ``max_norm``, direction kept."""
    norm = np.linalg.norm(vec, axis=-1, keepdims=True)
    return vec * np.minimum(1.0, max_norm / np.maximum(norm, 1e-12))


def build_observation(
    e_m: np.ndarray,
    nav_velocity_mps: np.ndarray,
    heading_rad: np.ndarray,
    speed_mps: np.ndarray,
    yaw_rate_radps: np.ndarray,
    neighbours: np.ndarray,
    cyl: Cylinders,
    avoid: np.ndarray,
    c_error: np.ndarray,
    detect_range_m: float,
) -> np.ndarray:
    """Concatenate the blocks of ``obs_layout`` into (W, F, width) float32. ``e_m`` and
    ``nav_velocity_mps`` (W, F, 2) are in the world frame."""
    rays = np.where(
        avoid[..., None, None], cyl.rays, np.array([detect_range_m, 0.0])
    )  # (W, F, 2, 3, 2)
    v0 = to_robot_frame(nav_velocity_mps, heading_rad)
    blocks = [
        to_robot_frame(clip_norm(np.nan_to_num(e_m, nan=0.0), E_OBS_MAX_M), heading_rad),
        np.stack([v0[..., 0], v0[..., 1], speed_mps, yaw_rate_radps], axis=-1),
        neighbours,
        rays.reshape(*rays.shape[:-3], 12),
        np.concatenate([cyl.centre_m, cyl.radius_m[..., None]], axis=-1).reshape(
            *avoid.shape[:-1], 6
        ),
        np.stack([avoid.astype(float), np.where(avoid, c_error, 0.0)], axis=-1).reshape(
            *avoid.shape[:-1], 4
        ),
    ]
    return np.concatenate(blocks, axis=-1).astype(np.float32)
