"""The virtual navigator (agent 0): drives toward goal points, ignores obstacles, no noise.

The paper cites a navigation method it does not describe; this project's navigator is a
pure-pursuit of goal points: speed ramps to ``nav_v_max`` at ``nav_a_max``, and the yaw rate
is ``nav_heading_gain * heading error`` clipped to ``nav_omega_max`` (docs/WORLD.md).
"""

from __future__ import annotations

import math

import numpy as np

from sim_world.dynamics import ALPHA, OMEGA, V, X, Y, unicycle_step, wrap_angle
from sim_world.params import WorldParams
from sim_world.scenario import next_goal


def navigator_step(state: np.ndarray, goal_m: np.ndarray, params: WorldParams) -> np.ndarray:
    """Next navigator state. ``state`` (W, 5), ``goal_m`` (W, 2); returns (W, 5)."""
    to_goal = goal_m - state[:, [X, Y]]
    err = wrap_angle(np.arctan2(to_goal[:, 1], to_goal[:, 0]) - state[:, ALPHA])
    cmd = state.copy()
    cmd[:, V] = np.minimum(state[:, V] + params.nav_a_max_mps2 * params.dt_s, params.nav_v_max_mps)
    cmd[:, OMEGA] = np.clip(
        params.nav_heading_gain * err, -params.nav_omega_max_radps, params.nav_omega_max_radps
    )
    out = unicycle_step(cmd, np.zeros((state.shape[0], 2)), params.dt_s)
    out[:, ALPHA] = wrap_angle(out[:, ALPHA])
    return out


def goal_reached(state: np.ndarray, goal_m: np.ndarray, params: WorldParams) -> np.ndarray:
    """(W,) bool: the navigator is within the goal tolerance."""
    return np.hypot(*(goal_m - state[:, [X, Y]]).T) <= params.nav_goal_tolerance_m


class NavigatorPlan:
    """One world's navigator: initial heading and goal sequence from its own generator, so the
    offline world and the ROS navigator node given the same world seed drive the same path."""

    def __init__(self, params: WorldParams, rng: np.random.Generator) -> None:
        self.params, self._rng = params, rng
        self.state = np.zeros(5)  # [x, y, v, alpha, omega]
        self.state[ALPHA] = rng.uniform(-math.pi, math.pi)
        self.goal_m = next_goal(params, rng, self.state[[X, Y]], self.state[ALPHA])

    def step(self) -> np.ndarray:
        """Advance one dt; draw the next goal when this one is reached. Returns the new state
        (5,)."""
        self.state = navigator_step(self.state[None], self.goal_m[None], self.params)[0]
        if goal_reached(self.state[None], self.goal_m[None], self.params)[0]:
            self.goal_m = next_goal(self.params, self._rng, self.goal_m, self.state[ALPHA])
        return self.state
