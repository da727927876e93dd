"""Contact (paper-notes §3): a follower is in collision while its footprint disc overlaps an
obstacle or another follower. The simulator pushes it back out along the contact normal and
sets its speed to 0; the episode goes on. One pass: obstacles first, then follower pairs."""

from __future__ import annotations

import numba
import numpy as np

from sim_world.dynamics import ALPHA, V, X, Y


@numba.njit(cache=True)
def _push_kernel(pos, diff, dist, reach, hit, backward, scale, flags):  # pragma: no cover - jit
    """Move each ``pos[w, i]`` (W, F, 2) out of the discs it overlaps: by ``scale * normal *
    (reach - dist)`` summed over the discs ``k`` with ``hit[w, i, k]``, the normal being
    ``diff / dist`` or ``backward[w, i]`` where the centres coincide; ``flags[w, i]`` = any hit.
    """
    n_worlds, n_robots, n_discs = dist.shape
    for w in range(n_worlds):
        for i in range(n_robots):
            push_x = push_y = 0.0
            any_hit = False
            for k in range(n_discs):
                if not hit[w, i, k]:
                    continue
                any_hit = True
                d = dist[w, i, k]
                if d > 1e-12:
                    nx, ny = diff[w, i, k, 0] / d, diff[w, i, k, 1] / d
                else:
                    nx, ny = backward[w, i, 0], backward[w, i, 1]
                depth = reach[w, i, k] - d
                push_x += scale * nx * depth
                push_y += scale * ny * depth
            pos[w, i, 0] += push_x
            pos[w, i, 1] += push_y
            flags[w, i] = any_hit


def resolve_contacts(
    state: np.ndarray,
    obs_centre_m: np.ndarray,
    obs_radius_m: np.ndarray,
    body_radius_m: float,
) -> tuple[np.ndarray, np.ndarray]:
    """In place on ``state`` (W, F, 5); returns the contact flags (W, F) bool with an obstacle
    and with another follower (the metrics count both; a follower in either is in contact).

    ``obs_centre_m`` (W, O, 2), ``obs_radius_m`` (W, O) (0 = absent). Distances come from
    ``np.hypot`` (the same values as ``obstacle_clearance``); the pushes from one jitted pass.
    """
    W, F = state.shape[:2]
    pos = np.ascontiguousarray(state[..., [X, Y]])  # (W, F, 2) copy
    backward = -np.stack(
        [np.cos(state[..., ALPHA]), np.sin(state[..., ALPHA])], axis=-1
    )  # (W, F, 2)
    # followers vs obstacles
    diff = pos[:, :, None, :] - obs_centre_m[:, None, :, :]  # (W, F, O, 2)
    dist = np.hypot(diff[..., 0], diff[..., 1])  # (W, F, O)
    reach = np.broadcast_to(obs_radius_m[:, None, :] + body_radius_m, dist.shape)  # (W, F, O)
    hit = (obs_radius_m[:, None, :] > 0.0) & (dist < reach)
    obstacle = np.empty((W, F), dtype=bool)
    _push_kernel(pos, diff, dist, np.ascontiguousarray(reach), hit, backward, 1.0, obstacle)
    # follower pairs, from the pushed positions
    diff = pos[:, :, None, :] - pos[:, None, :, :]  # (W, F, F, 2)
    dist = np.hypot(diff[..., 0], diff[..., 1])  # (W, F, F)
    reach = np.full(dist.shape, 2.0 * body_radius_m)
    hit = (dist < reach) & ~np.eye(F, dtype=bool)
    pair = np.empty((W, F), dtype=bool)
    _push_kernel(pos, diff, dist, reach, hit, backward, 0.5, pair)
    state[..., X], state[..., Y] = pos[..., 0], pos[..., 1]
    state[..., V] = np.where(obstacle | pair, 0.0, state[..., V])
    return obstacle, pair


def obstacle_clearance(
    pos_m: np.ndarray, obs_centre_m: np.ndarray, obs_radius_m: np.ndarray, body_radius_m: float
) -> np.ndarray:
    """Distance from each footprint to the nearest obstacle surface (W, F); +inf without obstacles.

    ``pos_m`` (W, F, 2), ``obs_centre_m`` (W, O, 2), ``obs_radius_m`` (W, O) (0 = absent)."""
    diff = pos_m[:, :, None, :] - obs_centre_m[:, None, :, :]  # (W, F, O, 2)
    gap = (
        np.hypot(diff[..., 0], diff[..., 1]) - obs_radius_m[:, None, :] - body_radius_m
    )  # (W, F, O)
    gap = np.where(obs_radius_m[:, None, :] > 0.0, gap, np.inf)
    return gap.min(axis=2, initial=np.inf)
