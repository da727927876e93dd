"""The virtual navigator (agent 0): drives toward goal points, ignores obstacles, no noise.

The paper cites a navigation method it does not describe; this project's navigator is a
pure-pursuit of goal points: speed ramps to ``nav_v_max`` at ``nav_a_max``, and the yaw rate
is ``nav_heading_gain * heading error`` clipped to ``nav_omega_max`` (docs/WORLD.md).
"""

from __future__ import annotations

import math
from typing import Callable, Iterable, Sequence

import numpy as np

from sim_world.dynamics import (
    ALPHA,
    OMEGA,
    V,
    X,
    Y,
    atan2_array,
    distance,
    unicycle_step,
    wrap_angle,
)
from sim_world.params import WorldParams
from sim_world.scenario import next_goal

# advance(state, goal_m, params) -> next state, with each reaching world's next goal drawn
# into goal_m in place, from that world's navigator generator
Advance = Callable[[np.ndarray, np.ndarray, WorldParams], np.ndarray]


def navigator_step(state: np.ndarray, goal_m: np.ndarray, params: WorldParams) -> np.ndarray:
    """Next navigator state. ``state`` (W, 5), ``goal_m`` (W, 2); returns (W, 5)."""
    to_goal = goal_m - state[:, [X, Y]]
    err = wrap_angle(atan2_array(to_goal[:, 1], to_goal[:, 0]) - state[:, ALPHA])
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
    return distance(*(goal_m - state[:, [X, Y]]).T) <= params.nav_goal_tolerance_m


class Navigators:
    """The navigators of ``W`` worlds as one batched state, stepped in one vectorised call.

    Each world's initial heading and goal sequence come from its own generator, touched only
    when that world starts or reaches a goal, so world ``s`` drives the same path alone, in a
    batch, and in the ROS navigator node given the same world seed.
    """

    def __init__(self, params: WorldParams, generators: Sequence[np.random.Generator]) -> None:
        self.params = params
        self.generators = list(generators)  # (W,) each world's navigator stream
        self.state = np.zeros((len(self.generators), 5))  # (W, 5) [x, y, v, alpha, omega]
        self.goal_m = np.zeros((len(self.generators), 2))  # (W, 2)
        self.reset_at(range(len(self.generators)))

    def reset_at(
        self, worlds: Iterable[int], generators: Sequence[np.random.Generator] | None = None
    ) -> None:
        """Start ``worlds`` afresh at the origin, at rest; from new generators if given (one per
        world)."""
        for k, w in enumerate(worlds):
            if generators is not None:
                self.generators[w] = generators[k]
            rng = self.generators[w]
            self.state[w] = 0.0
            self.state[w, ALPHA] = rng.uniform(-math.pi, math.pi)
            self.goal_m[w] = next_goal(
                self.params, rng, self.state[w, [X, Y]], self.state[w, ALPHA]
            )

    def step(self, advance: Advance | None = None) -> np.ndarray:
        """Advance every world one dt; a world that reaches its goal draws the next one.
        ``advance`` is the jitted ``kernels.navigator_advance`` bound to these generators'
        addresses; without it, the specification (``navigator_step``, ``goal_reached``,
        ``scenario.next_goal``). Returns the new state (W, 5)."""
        if advance is not None:
            self.state = advance(self.state, self.goal_m, self.params)
            return self.state
        self.state = navigator_step(self.state, self.goal_m, self.params)
        for w in np.flatnonzero(goal_reached(self.state, self.goal_m, self.params)):
            self.goal_m[w] = next_goal(
                self.params, self.generators[w], self.goal_m[w], self.state[w, ALPHA]
            )
        return self.state
