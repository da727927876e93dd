"""Give way to a neighbour on a collision course from the right, from range and bearing alone.

The lidar avoidance (``stream.py``) models what it sees as standing cylinders, so a follower
that crosses the path is taken for one beside it and passed on the side it is heading to:
the robot turns into it (issue 12's ``crossing`` encounter with a fast tracking law). A moving
neighbour on a collision course keeps a constant bearing; this rule estimates each
neighbour's world velocity from successive range/bearing measurements and the robot's own
odometry (filtered: the neighbour's velocity changes slowly, the measurements are noisy),
takes the robot's own velocity as it is now, and predicts the closest point of approach
(CPA). The robot starts to give way (brakes to a stop) when a neighbour that moves, within
``range_m`` and on its right (bearing -112.5 deg up to, not including, 0 deg: the sea's
give-way sector; one dead ahead is the lidar's), is predicted to pass closer than ``miss_m``
within ``horizon_s`` for ``confirm_steps`` steps in a row (noise makes brief false courses),
and keeps giving way until the range stops falling (the neighbour has crossed: braking moves
the predicted miss away, and without this hold the robot would creep on). A neighbour on the
left is left to give way itself, so two followers running this rule never both stop. A
standing neighbour is the lidar avoidance's.

numpy only (no ROS): arrays shaped (W, F, ...), one row per follower controlled here.
"""

from __future__ import annotations

import numpy as np

from sim_world.sensing import Measurements

GIVE_WAY_SECTOR_RAD = (-np.radians(112.5), 0.0)  # bearings (robot frame) of those to give way to


class GiveWay:
    """Per follower: whether it gives way this step, from the neighbours' relative tracks."""

    def __init__(
        self,
        dt_s: float,
        range_m: float,
        horizon_s: float,
        miss_m: float,
        min_speed_mps: float,
        velocity_filter: float,
        confirm_steps: int,
    ) -> None:
        """``velocity_filter``: EMA weight per step of a neighbour's velocity estimate (the
        process noise moves every robot each step, so a single difference is mostly noise)."""
        self.dt_s, self.range_m, self.horizon_s = dt_s, range_m, horizon_s
        self.miss_m, self.min_speed_mps, self.weight = miss_m, min_speed_mps, velocity_filter
        self.confirm_steps = confirm_steps
        self._course_steps: np.ndarray | None = None  # (W, F, K) steps the course has held
        self._prev_m: np.ndarray | None = None  # (W, F, K, 2) last relative positions, world
        self._prev_own_mps: np.ndarray | None = None  # (W, F, 1, 2) last own velocity, world
        self._velocity_mps: np.ndarray | None = None  # (W, F, K, 2) neighbour velocity, world
        self._giving: np.ndarray | None = None  # (W, F, K) bool: giving way to neighbour k
        self.yielding: np.ndarray | None = None  # (W, F) bool, the last update's answer

    def reset(self) -> None:
        self._prev_m = self._prev_own_mps = self._velocity_mps = None
        self._giving = self._course_steps = self.yielding = None

    def update(self, m: Measurements) -> np.ndarray:
        """Whether each follower gives way this step (W, F) bool."""
        heard = m.in_range[..., 1:]  # (W, F, K) the followers
        r = np.where(heard, m.range_m[..., 1:], np.nan)
        rel = np.where(heard[..., None], m.agent_offsets_m()[..., 1:, :], np.nan)  # (W, F, K, 2)
        own = m.own_velocity_mps()[..., None, :]  # (W, F, 1, 2)
        if self._velocity_mps is None:
            self._velocity_mps = np.zeros_like(rel)
            self._giving, self._course_steps = np.zeros(r.shape, bool), np.zeros(r.shape, int)
        else:
            sample = (rel - self._prev_m) / self.dt_s + self._prev_own_mps
            ok = np.isfinite(sample)
            self._velocity_mps = np.where(
                ok, self._velocity_mps + self.weight * (sample - self._velocity_mps), 0.0
            )  # a track starts again from rest when the neighbour was not heard
        self._prev_m, self._prev_own_mps = rel, own
        v = self._velocity_mps - own  # (W, F, K, 2): the neighbour's velocity relative to ours
        moving = np.linalg.norm(self._velocity_mps, axis=-1) > self.min_speed_mps
        closing = np.sum(rel * v, axis=-1)  # (W, F, K) < 0 while the range falls
        t_cpa = -closing / np.maximum(np.sum(v * v, axis=-1), 1e-9)
        miss = np.linalg.norm(rel + v * t_cpa[..., None], axis=-1)  # centre to centre
        bearing = m.bearing_rad[..., 1:]
        on_right = (bearing >= GIVE_WAY_SECTOR_RAD[0]) & (bearing < GIVE_WAY_SECTOR_RAD[1])
        held = (r < self.range_m) & moving & (closing < 0.0)  # nan ranges compare False
        course = held & on_right & (t_cpa < self.horizon_s) & (miss < self.miss_m)
        self._course_steps = np.where(course, self._course_steps + 1, 0)
        self._giving = (self._course_steps >= self.confirm_steps) | (self._giving & held)
        self.yielding = self._giving.any(axis=-1)
        return self.yielding
