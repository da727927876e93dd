"""Scenario generation (paper-notes §3): start slots, obstacles, respawn, navigator goals."""

from __future__ import annotations

import math

import numpy as np

from sim_world.dynamics import distance
from sim_world.params import WorldParams


def formation_slots(params: WorldParams) -> np.ndarray:
    """eta_i = d [cos theta_i, sin theta_i] in the world frame: (F, 2)."""
    ang = np.asarray(params.slot_angles_rad)
    return params.formation_radius_m * np.stack([np.cos(ang), np.sin(ang)], axis=-1)


MAX_TRIES = 20_000  # rejection draws before a placement is declared impossible (bad params)


def _clear_of(centre: np.ndarray, radius: float, points: np.ndarray, clearance_m: float) -> bool:
    """True if the disc's surface is at least ``clearance_m`` from every point (K, 2)."""
    return bool(np.all(distance(*(points - centre).T) - radius >= clearance_m))


def sample_obstacles(
    params: WorldParams,
    rng: np.random.Generator,
    nav_pos_m: np.ndarray,
    keep_clear_m: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Obstacles of a new episode: centres (O_max, 2), radii (O_max,) with 0 for absent ones.

    The count is uniform in [obstacles_min, obstacles_max]; centres uniform in the square of
    half width ``area_half_width_m`` around the navigator; no surface within d_risk of any
    point of ``keep_clear_m`` (K, 2), the start slots.
    """
    centres = np.zeros((params.obstacles_max, 2))
    radii = np.zeros(params.obstacles_max)
    count = int(rng.integers(params.obstacles_min, params.obstacles_max + 1))
    hw = params.area_half_width_m
    for k in range(count):
        for _ in range(MAX_TRIES):
            r = rng.uniform(params.obstacle_radius_min_m, params.obstacle_radius_max_m)
            c = nav_pos_m + rng.uniform(-hw, hw, size=2)
            if _clear_of(c, r, keep_clear_m, params.d_risk_m):
                break
        else:
            raise ValueError(
                f"no obstacle fits {MAX_TRIES} draws: the {2 * hw:g} m square "
                f"(area_half_width_m) has no point d_risk_m = {params.d_risk_m:g} m clear of "
                "the formation's slots"
            )
        centres[k], radii[k] = c, r
    return centres, radii


def outside_square(
    centres_m: np.ndarray, radii_m: np.ndarray, nav_pos_m: np.ndarray, half_width_m: float
) -> np.ndarray:
    """Present obstacles whose centre left the square around the navigator: (W, O) bool.

    ``centres_m`` (W, O, 2), ``radii_m`` (W, O), ``nav_pos_m`` (W, 2).
    """
    off = np.max(np.abs(centres_m - nav_pos_m[:, None, :]), axis=-1)
    return (radii_m > 0.0) & (off > half_width_m)


def respawn_obstacle(
    params: WorldParams,
    rng: np.random.Generator,
    nav_pos_m: np.ndarray,
    nav_heading_rad: float,
    followers_m: np.ndarray,
) -> tuple[np.ndarray, float]:
    """A replacement obstacle in the part of the square ahead of the navigator.

    Uniform over the square, kept where it lies at least ``respawn_ahead_m`` ahead along the
    navigator's heading (so it never appears inside a lidar's range) and d_risk clear of every
    follower. Returns (centre (2,), radius).
    """
    hw = params.area_half_width_m
    ahead = np.array([math.cos(nav_heading_rad), math.sin(nav_heading_rad)])
    for _ in range(MAX_TRIES):
        r = rng.uniform(params.obstacle_radius_min_m, params.obstacle_radius_max_m)
        offset = rng.uniform(-hw, hw, size=2)
        c = nav_pos_m + offset
        if offset @ ahead >= params.respawn_ahead_m and _clear_of(
            c, r, followers_m, params.d_risk_m
        ):
            return c, r
    raise ValueError(respawn_failure(params))


def respawn_failure(params: WorldParams) -> str:
    """Why no obstacle respawned within ``MAX_TRIES`` draws."""
    return (
        f"no obstacle respawns in {MAX_TRIES} draws: the {2 * params.area_half_width_m:g} m "
        f"square (area_half_width_m) has no point respawn_ahead_m = {params.respawn_ahead_m:g} m "
        f"ahead of the navigator and d_risk_m = {params.d_risk_m:g} m clear of the followers"
    )


def next_goal(
    params: WorldParams, rng: np.random.Generator, from_m: np.ndarray, heading_rad: float
) -> np.ndarray:
    """The navigator's next goal: a distance in [nav_goal_min, nav_goal_max] along a bearing
    within +/- nav_goal_spread of its heading. Returns (2,)."""
    dist = rng.uniform(params.nav_goal_min_m, params.nav_goal_max_m)
    bearing = heading_rad + math.radians(
        rng.uniform(-params.nav_goal_spread_deg, params.nav_goal_spread_deg)
    )
    return from_m + dist * np.array([math.cos(bearing), math.sin(bearing)])
