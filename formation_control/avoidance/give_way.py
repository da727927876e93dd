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
        # x and y components, world frame: last relative positions (W, F, K) [m], last own
        # velocity (W, F, 1) and the neighbours' estimated velocities (W, F, K) [m/s]
        self._prev_m: tuple[np.ndarray, np.ndarray] | None = None
        self._prev_own_mps: tuple[np.ndarray, np.ndarray] | None = None
        self._velocity_mps: tuple[np.ndarray, np.ndarray] | None = None
        self._giving: np.ndarray | None = None  # (W, F, K) bool: giving way to neighbour k
        self.yielding: np.ndarray | None = None  # (W, F) bool, the last update's answer

    def reset(self) -> None:
        self._prev_m = self._prev_own_mps = self._velocity_mps = None
        self._giving = self._course_steps = self.yielding = None

    def update(self, m: Measurements) -> np.ndarray:
        """Whether each follower gives way this step (W, F) bool.

        Vectors are kept as x and y arrays: at one world per node the per-call overhead of
        numpy's stacking and ``linalg.norm`` was most of the time, and the same arithmetic on
        the components gives the same bits."""
        heard = m.in_range[..., 1:]  # (W, F, K) the followers
        r = np.where(heard, m.range_m[..., 1:], np.nan)
        rel = tuple(np.where(heard, c[..., 1:], np.nan) for c in m.agent_offsets_xy_m())  # x, y
        own = tuple(c[..., None] for c in m.own_velocity_xy_mps())  # (W, F, 1) x, y
        if self._velocity_mps is None:
            self._velocity_mps = (np.zeros(r.shape), np.zeros(r.shape))
            self._giving, self._course_steps = np.zeros(r.shape, bool), np.zeros(r.shape, int)
        else:
            self._velocity_mps = tuple(
                self._filtered(v, (q - q0) / self.dt_s + o0)
                for v, q, q0, o0 in zip(self._velocity_mps, rel, self._prev_m, self._prev_own_mps)
            )
        self._prev_m, self._prev_own_mps = rel, own
        (vn_x, vn_y), (rx, ry) = self._velocity_mps, rel
        vx, vy = vn_x - own[0], vn_y - own[1]  # the neighbour's velocity relative to ours
        moving = np.sqrt(vn_x * vn_x + vn_y * vn_y) > self.min_speed_mps
        closing = rx * vx + ry * vy  # (W, F, K) < 0 while the range falls
        t_cpa = -closing / np.maximum(vx * vx + vy * vy, 1e-9)
        mx, my = rx + vx * t_cpa, ry + vy * t_cpa
        miss = np.sqrt(mx * mx + my * my)  # centre to centre
        bearing = m.bearing_rad[..., 1:]
        on_right = (bearing >= GIVE_WAY_SECTOR_RAD[0]) & (bearing < GIVE_WAY_SECTOR_RAD[1])
        held = (r < self.range_m) & moving & (closing < 0.0)  # nan ranges compare False
        course = held & on_right & (t_cpa < self.horizon_s) & (miss < self.miss_m)
        self._course_steps = np.where(course, self._course_steps + 1, 0)
        self._giving = (self._course_steps >= self.confirm_steps) | (self._giving & held)
        self.yielding = self._giving.any(axis=-1)
        return self.yielding

    def _filtered(self, estimate: np.ndarray, sample: np.ndarray) -> np.ndarray:
        """One EMA step of a velocity component; a track starts again from rest where the
        neighbour was not heard (the sample is nan)."""
        return np.where(np.isfinite(sample), estimate + self.weight * (sample - estimate), 0.0)
