"""Contact (paper-notes §3): a follower is in collision while its footprint disc overlaps an
obstacle or another follower. The simulator pushes it back out along the contact normal and
sets its speed to 0; the episode goes on. One pass: obstacles first, then follower pairs."""

from __future__ import annotations

import numpy as np

from sim_world.dynamics import ALPHA, V, X, Y, distance

# A footprint is in contact where it overlaps by more than this [m]. A push leaves it touching
# to within a rounding error, often inside by ~1e-16 m: without the tolerance a follower at
# rest stayed in contact from then on (its speed zeroed every step, so it never moved again).
CONTACT_TOLERANCE_M = 1e-9


def _unit_away(diff: np.ndarray, dist: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    """diff / dist, or ``fallback`` where the centres coincide."""
    safe = np.where(dist > 1e-12, dist, 1.0)[..., None]
    return np.where((dist > 1e-12)[..., None], diff / safe, fallback)


def resolve_contacts(
    state: np.ndarray,
    obs_centre_m: np.ndarray,
    obs_radius_m: np.ndarray,
    body_radius_m: float,
) -> tuple[np.ndarray, np.ndarray]:
    """In place on ``state`` (W, F, 5); returns the contact flags (W, F) bool with an obstacle
    and with another follower (the metrics count both; a follower in either is in contact).

    ``obs_centre_m`` (W, O, 2), ``obs_radius_m`` (W, O) (0 = absent).
    """
    pos = state[..., [X, Y]]  # (W, F, 2) copy
    backward = -np.stack(
        [np.cos(state[..., ALPHA]), np.sin(state[..., ALPHA])], axis=-1
    )  # (W, F, 2)
    # followers vs obstacles
    diff = pos[:, :, None, :] - obs_centre_m[:, None, :, :]  # (W, F, O, 2)
    dist = distance(diff[..., 0], diff[..., 1])  # (W, F, O)
    reach = obs_radius_m[:, None, :] + body_radius_m
    hit_obs = (obs_radius_m[:, None, :] > 0.0) & (dist < reach - CONTACT_TOLERANCE_M)
    normal = _unit_away(diff, dist, backward[:, :, None, :])
    pos += np.sum(np.where(hit_obs[..., None], normal * (reach - dist)[..., None], 0.0), axis=2)
    # follower pairs
    diff = pos[:, :, None, :] - pos[:, None, :, :]  # (W, F, F, 2)
    dist = distance(diff[..., 0], diff[..., 1])
    n = state.shape[1]
    hit_pair = (dist < 2.0 * body_radius_m - CONTACT_TOLERANCE_M) & ~np.eye(n, dtype=bool)
    normal = _unit_away(diff, dist, backward[:, :, None, :])
    pos += np.sum(
        np.where(hit_pair[..., None], 0.5 * normal * (2.0 * body_radius_m - dist)[..., None], 0.0),
        axis=2,
    )
    obstacle, pair = hit_obs.any(axis=2), hit_pair.any(axis=2)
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
        distance(diff[..., 0], diff[..., 1]) - obs_radius_m[:, None, :] - body_radius_m
    )  # (W, F, O)
    gap = np.where(obs_radius_m[:, None, :] > 0.0, gap, np.inf)
    return gap.min(axis=2, initial=np.inf)
