"""Range/bearing sensing between agents and the navigator's bearing broadcast (paper-notes §2).

Agent 0 is the navigator, agents 1..F the followers. Bearings a follower measures are in its
own frame (antenna array on the robot); the navigator broadcasts world-frame bearings theta_0j.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim_world.dynamics import atan2_array, distance, wrap_angle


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

    def own_velocity_mps(self) -> np.ndarray:
        """v_i [cos alpha_i, sin alpha_i] from odometry, world frame: (W, F, 2)."""
        return np.stack(self.own_velocity_xy_mps(), axis=-1)

    def own_velocity_xy_mps(self) -> tuple[np.ndarray, np.ndarray]:
        """``own_velocity_mps`` as its x and y components, (W, F) each (for callers that work
        on components: stacking costs more than the arithmetic at one world)."""
        return self.speed_mps * np.cos(self.heading_rad), self.speed_mps * np.sin(self.heading_rad)

    def agent_offsets_m(self) -> np.ndarray:
        """r_ij = p_j - p_i from range and bearing, turned by the own heading into the world
        frame: (W, F, N, 2); nan at the own entry."""
        return np.stack(self.agent_offsets_xy_m(), axis=-1)

    def agent_offsets_xy_m(self) -> tuple[np.ndarray, np.ndarray]:
        """``agent_offsets_m`` as its x and y components, (W, F, N) each."""
        world_bearing = self.bearing_rad + self.heading_rad[..., None]
        r = self.range_m
        return r * np.cos(world_bearing), r * np.sin(world_bearing)

    def relative_to_navigator(self) -> np.ndarray:
        """z_i = d_i0 [cos theta_0i, sin theta_0i], eq. (8): (W, F, 2); nan where not heard."""
        d = np.where(self.broadcast_valid & self.in_range[..., 0], self.range_m[..., 0], np.nan)
        th = self.broadcast_bearing_rad
        return np.stack([d * np.cos(th), d * np.sin(th)], axis=-1)


def relative_geometry(agent_pos_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pairwise distance and world bearing (``atan2_array``) from agent a to agent b:
    (W, N, N) each."""
    diff = agent_pos_m[:, None, :, :] - agent_pos_m[:, :, None, :]  # (W, N, N, 2): b - a
    return distance(diff[..., 0], diff[..., 1]), atan2_array(diff[..., 1], diff[..., 0])


def measure_agents(
    agent_pos_m: np.ndarray,
    follower_heading_rad: np.ndarray,
    connection_zone_m: float,
    range_noise: np.ndarray,
    bearing_noise: np.ndarray,
    broadcast_noise: np.ndarray,
) -> dict[str, np.ndarray]:
    """Range/bearing of every agent seen from each follower, and the navigator's broadcast.

    ``agent_pos_m`` (W, N, 2) with the navigator first; ``follower_heading_rad`` (W, F);
    noise arrays already scaled: (W, F, N), (W, F, N), (W, F).
    """
    dist, world_bearing = relative_geometry(agent_pos_m)
    n_agents = agent_pos_m.shape[1]
    own = np.eye(n_agents, dtype=bool)[1:]  # (F, N)
    in_range = (dist[:, 1:, :] <= connection_zone_m) & ~own
    rng = np.where(own, np.nan, dist[:, 1:, :] + range_noise)
    bearing = wrap_angle(world_bearing[:, 1:, :] - follower_heading_rad[..., None] + bearing_noise)
    return {
        "range_m": rng,
        "bearing_rad": np.where(own, np.nan, bearing),
        "in_range": in_range,
        "broadcast_bearing_rad": wrap_angle(world_bearing[:, 0, 1:] + broadcast_noise),
        "broadcast_valid": dist[:, 0, 1:] <= connection_zone_m,
    }
