"""Range/bearing sensing between agents and the navigator's bearing broadcast (paper-notes §2).

Agent 0 is the navigator, agents 1..F the followers. Bearings a follower measures are in its
own frame (antenna array on the robot); the navigator broadcasts world-frame bearings theta_0j.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np


@dataclass
class Measurements:
    """What each follower's own sensors and the broadcast give it at one step.

    ``W`` worlds, ``F`` followers, ``N = F + 1`` agents, ``B`` lidar beams.
    """

    scan_m: np.ndarray  # (W, F, B) lidar ranges, +inf = no return
    speed_mps: np.ndarray  # (W, F) odometry speed v_i
    heading_rad: np.ndarray  # (W, F) heading alpha_i in the world frame
    yaw_rate_radps: np.ndarray  # (W, F) omega_i
    range_m: np.ndarray  # (W, F, N) measured range to every agent (own entry: nan)
    bearing_rad: np.ndarray  # (W, F, N) measured bearing in the follower frame
    in_range: np.ndarray  # (W, F, N) bool, within the connection zone (own entry False)
    broadcast_bearing_rad: np.ndarray  # (W, F) theta_0i broadcast by the navigator (world frame)
    broadcast_valid: np.ndarray  # (W, F) bool: follower i hears the navigator

    def relative_to_navigator(self) -> np.ndarray:
        """z_i = d_i0 [cos theta_0i, sin theta_0i], eq. (8): (W, F, 2); nan where not heard."""
        d = np.where(self.broadcast_valid & self.in_range[..., 0], self.range_m[..., 0], np.nan)
        th = self.broadcast_bearing_rad
        return np.stack([d * np.cos(th), d * np.sin(th)], axis=-1)


def relative_geometry(agent_pos_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pairwise distance and world bearing from agent a to agent b: (W, N, N) each."""
    diff = agent_pos_m[:, None, :, :] - agent_pos_m[:, :, None, :]  # (W, N, N, 2): b - a
    return np.hypot(diff[..., 0], diff[..., 1]), np.arctan2(diff[..., 1], diff[..., 0])


@numba.njit(cache=True)
def _agents_kernel(
    dist,
    world_bearing,
    heading,
    zone,
    range_std,
    bearing_std,
    noise,
    out_range,
    out_bearing,
    out_in_range,
    out_broadcast,
    out_valid,
):  # pragma: no cover - jit
    """``measure_agents`` element by element, with numpy's operation order (bit for bit)."""
    n_worlds, n_followers = heading.shape
    n_agents = n_followers + 1
    two_pi = 2.0 * math.pi
    for w in range(n_worlds):
        for f in range(n_followers):
            for b in range(n_agents):
                d = dist[w, f + 1, b]
                if b == f + 1:  # its own entry
                    out_range[w, f, b] = out_bearing[w, f, b] = math.nan
                    out_in_range[w, f, b] = False
                    continue
                out_in_range[w, f, b] = d <= zone
                out_range[w, f, b] = d + range_std * noise[w, f, b]
                a = (
                    world_bearing[w, f + 1, b]
                    - heading[w, f]
                    + bearing_std * noise[w, f, n_agents + b]
                )
                out_bearing[w, f, b] = math.pi - (math.pi - a) % two_pi
            a = world_bearing[w, 0, f + 1] + bearing_std * noise[w, f, 2 * n_agents]
            out_broadcast[w, f] = math.pi - (math.pi - a) % two_pi
            out_valid[w, f] = dist[w, 0, f + 1] <= zone


def measure_agents(
    agent_pos_m: np.ndarray,
    follower_heading_rad: np.ndarray,
    connection_zone_m: float,
    range_noise_std_m: float,
    bearing_noise_std_rad: float,
    normal: np.ndarray,
) -> dict[str, np.ndarray]:
    """Range/bearing of every agent seen from each follower, and the navigator's broadcast.

    ``agent_pos_m`` (W, N, 2) with the navigator first; ``follower_heading_rad`` (W, F);
    ``normal`` (W, F, 2N + 1) standard normal draws: N for the ranges, N for the bearings,
    one for the broadcast. Distances and bearings come from ``np.hypot`` / ``np.arctan2``
    (``relative_geometry``); the rest from one jitted pass.
    """
    dist, world_bearing = relative_geometry(agent_pos_m)
    W, F = follower_heading_rad.shape
    out = {
        "range_m": np.empty((W, F, F + 1)),
        "bearing_rad": np.empty((W, F, F + 1)),
        "in_range": np.empty((W, F, F + 1), dtype=bool),
        "broadcast_bearing_rad": np.empty((W, F)),
        "broadcast_valid": np.empty((W, F), dtype=bool),
    }
    _agents_kernel(
        dist,
        world_bearing,
        np.ascontiguousarray(follower_heading_rad),
        float(connection_zone_m),
        float(range_noise_std_m),
        float(bearing_noise_std_rad),
        np.ascontiguousarray(normal),
        *out.values(),
    )
    return out
