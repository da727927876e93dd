"""``stream-controller``: slot tracking, and while a side avoids, follow a streamline round its
virtual cylinder (no training needed; the floor every learned policy must beat).

The stream here flows along the *tracking direction* (the heading ``tracking`` asks for), not
along the robot's heading as in the paper's observation: far from the cylinder its streamlines
are the way to the slot, near it they bend round it, so the robot keeps closing on its slot
while it avoids (potential-flow navigation). Heading = tracking direction + flow direction at
the robot + ``k_stream * (c_desired - psi)``, where c_desired is the robot's own stream value
psi moved out to c_bound on the side it is already on (the bound check of Algorithm 1, in this
frame and every step); the push stops once the cylinder is behind. With both sides avoiding,
the side with the nearer shortest ray wins. Speed: the tracking speed, capped so the robot can
brake before ``stop_margin`` from the nearest return within ``brake_cone`` of the commanded
heading or ``travel_cone`` of the current one, v <= sqrt(2 a_max (rho - stop_margin)), and full
braking above the cap. Near the front of a cylinder the flow is weak and can point into it:
when the cap on that heading falls below ``min_avoid_speed``, the robot turns to the surface
tangent on its passing side instead (and turns on the spot when stopped).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from formation_control.avoidance.give_way import GiveWay
from formation_control.avoidance.params import AvoidanceParams
from formation_control.avoidance.stream import StreamAvoidance, bound_value, stream_value
from formation_control.controllers.tracking import (
    TrackingController,
    TrackingParams,
    speed_and_heading_error,
    steer_to_inputs,
)
from formation_control.estimators import ErrorEstimator
from sim_world.dynamics import wrap_angle
from sim_world.params import WorldParams, spec
from sim_world.sensing import Measurements


@dataclass(frozen=True)
class StreamControllerParams:
    risk_distance_m: float = spec(
        2.0,
        "The controller's d_risk and detection range [m] "
        "(the policies' observation keeps the paper's 0.7 m)",
        0.0,
        10.0,
    )
    k_stream: float = spec(
        1.5, "Heading offset per unit of stream value short of c_bound [rad/(m^2/s)]", 0.0, 100.0
    )
    max_offset_rad: float = spec(
        1.5, "Largest heading offset from the tracking direction while avoiding [rad]", 0.0, 3.2
    )
    stop_margin_m: float = spec(
        0.35, "Braking target: distance kept from the nearest return ahead [m]", 0.0, 10.0
    )
    min_avoid_speed_mps: float = spec(
        0.05, "Speed kept while avoiding, so the robot can get round [m/s]", 0.0, 10.0
    )
    brake_cone_deg: float = spec(
        20.0,
        "Returns within +/- this angle of the commanded heading cap the speed [deg]",
        0.0,
        180.0,
    )
    travel_cone_deg: float = spec(
        25.0, "And so do returns within +/- this angle of the current heading [deg]", 0.0, 180.0
    )
    give_way_range_m: float = spec(
        1.5,
        "Brake for a moving neighbour on a collision course from the right within this "
        "range (avoidance/give_way.py; 0 = off) [m]",
        0.0,
        100.0,
    )
    give_way_horizon_s: float = spec(
        8.0, "Give way while the closest approach is at most this far ahead [s]", 0.0, 100.0
    )
    give_way_miss_m: float = spec(
        0.5, "Give way while the predicted miss (centre to centre) is under this [m]", 0.0, 10.0
    )
    give_way_min_speed_mps: float = spec(
        0.1, "A neighbour slower than this counts as standing (the lidar's) [m/s]", 0.0, 10.0
    )
    neighbour_velocity_filter: float = spec(
        0.2, "EMA weight of a neighbour's velocity estimate per step", 0.0, 1.0
    )
    give_way_confirm_steps: int = spec(
        5, "Steps in a row a collision course must hold before giving way", 1, 1000
    )


def flow_direction(centre_m: np.ndarray, radius_m: np.ndarray) -> np.ndarray:
    """Angle of the flow velocity at the robot (at -p_cyl, flow along +x), per side. (..., 2)"""
    x, y = -centre_m[..., 0], -centre_m[..., 1]
    rho2 = np.maximum(x * x + y * y, np.maximum(radius_m * radius_m, 1e-12))
    r2 = radius_m * radius_m
    u = 1.0 - r2 * (x * x - y * y) / rho2**2  # dpsi/dy / U
    v = -2.0 * r2 * x * y / rho2**2  # -dpsi/dx / U
    return np.arctan2(v, u)


def goal_frame_offset(
    centre_m: np.ndarray,
    radius_m: np.ndarray,
    goal_rad: np.ndarray,
    d_stop_m: float,
    flow_speed: float,
    k_stream: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Heading offset from the goal direction per side: flow direction plus the push out to
    c_bound.

    ``centre_m`` (..., 2, 2) cylinder centres in the robot frame, ``radius_m`` (..., 2), and
    ``goal_rad`` (..., 1) the goal direction in the robot frame. Returns the offsets (..., 2)
    and the passing side per cylinder (..., 2): +1 passes it on its left (cylinder on the right).
    """
    c, s = np.cos(goal_rad), np.sin(goal_rad)
    x = c * centre_m[..., 0] + s * centre_m[..., 1]  # centre in the goal frame (turned by -goal)
    y = -s * centre_m[..., 0] + c * centre_m[..., 1]
    psi = stream_value(-x, -y, radius_m, flow_speed)
    side = np.where(
        psi >= 0.0, 1.0, -1.0
    )  # pass on the side the robot is on: +1 = cylinder on its right
    c_desired = side * np.maximum(np.abs(psi), np.abs(bound_value(radius_m, d_stop_m, flow_speed)))
    push = np.where(
        x > -radius_m, k_stream * (c_desired - psi), 0.0
    )  # until the cylinder is behind
    return flow_direction(np.stack([x, y], axis=-1), radius_m) + push, side


class StreamController:
    def __init__(
        self,
        world: WorldParams,
        slots_m: np.ndarray,
        angles_rad: np.ndarray,
        avoidance: AvoidanceParams | None = None,
        gains: StreamControllerParams | None = None,
        tracking: TrackingParams | None = None,
        backend: str = "numba",
        formation_slots_m: np.ndarray | None = None,
        estimator: ErrorEstimator | None = None,
    ) -> None:
        """``avoidance`` defaults to the paper's parameters with d_risk and the detection range
        both ``gains.risk_distance_m``; ``estimator``: ``TrackingController``'s."""
        self.world = world
        self.gains = gains or StreamControllerParams()
        self.tracking = TrackingController(world, slots_m, tracking, formation_slots_m, estimator)
        r = self.gains.risk_distance_m
        self.avoidance = StreamAvoidance(
            avoidance or AvoidanceParams(d_risk_m=r, detect_range_m=r), angles_rad, backend
        )
        self.angles_rad = np.asarray(angles_rad, dtype=float)  # (B,)
        self._travel_cone = np.abs(self.angles_rad) <= np.radians(
            self.gains.travel_cone_deg
        )  # (B,)
        g = self.gains
        self.give_way = GiveWay(
            world.dt_s,
            g.give_way_range_m,
            g.give_way_horizon_s,
            g.give_way_miss_m,
            g.give_way_min_speed_mps,
            g.neighbour_velocity_filter,
            g.give_way_confirm_steps,
        )
        self.cylinders = None  # the last step's (Cylinders, avoid flags (W, F, 2)), for display
        self._last: tuple | None = None  # the last act's inputs to the steering law
        self._yielding: np.ndarray | None = None  # (W, F) bool: gives way this step; None: off

    def reset(self) -> None:
        self.tracking.reset()
        self.avoidance.reset()
        self.give_way.reset()

    def act(self, m: Measurements, e_m: np.ndarray | None = None) -> np.ndarray:
        """[a, beta] (W, F, 2); ``e_m``: this step's estimate of the shared estimator
        (``TrackingController.desired_velocity``)."""
        w = self.world
        desired, _ = self.tracking.desired_velocity(m, e_m)  # (W, F, 2)
        _, cyl, _ = self.avoidance.update(m.scan_m)
        avoid = self.avoidance.avoid  # (W, F, 2)
        self.cylinders = (cyl, avoid)
        speed, goal_rel = speed_and_heading_error(
            desired, m.heading_rad
        )  # (W, F): goal direction in the robot frame
        tracking = steer_to_inputs(
            speed, goal_rel, m, w, self.tracking.gains
        )  # = velocity_to_inputs(desired)
        self._last = (m, speed, goal_rel, cyl, avoid, tracking)  # what act_with_gain reuses
        self._yielding = self.give_way.update(m) if self.gains.give_way_range_m > 0.0 else None
        return self._law(self.gains.k_stream)

    def act_with_gain(self, k_stream: np.ndarray) -> np.ndarray:
        """[a, beta] (W, F, 2) of the last ``act``'s measurements with k_stream chosen per
        follower (W, F), for a gain policy (``policy/gain.py``). Nothing is stepped: the
        avoidance, the estimator and the cylinders are those of that ``act``."""
        return self._law(np.asarray(k_stream, dtype=float)[..., None])

    def _law(self, k_stream: float | np.ndarray) -> np.ndarray:
        """The steering law on the last ``act``'s inputs, braking where the follower gives way
        (the heading still steered); ``k_stream`` a number or (W, F, 1)."""
        inputs = self._steer(k_stream)
        if self._yielding is None or not self._yielding.any():
            return inputs
        brake = -self.tracking.gains.k_speed * self._last[0].speed_mps  # a = k_speed (0 - v)
        accel = np.where(self._yielding, np.minimum(inputs[..., 0], brake), inputs[..., 0])
        return np.stack([accel, inputs[..., 1]], axis=-1)

    def _steer(self, k_stream: float | np.ndarray) -> np.ndarray:
        """Tracking, or the avoiding law where a side avoids."""
        g, w, ap = self.gains, self.world, self.avoidance.p
        m, speed, goal_rel, cyl, avoid, tracking = self._last
        if not avoid.any():  # nobody avoids (one robot: most steps): the avoiding law's
            return tracking  # inputs would all be discarded below
        side = np.argmin(np.where(avoid, cyl.shortest_m, np.inf), axis=-1)[..., None]  # (W, F, 1)
        offset, pass_side = goal_frame_offset(
            cyl.centre_m, cyl.radius_m, goal_rel[..., None], ap.d_stop_m, ap.flow_speed, k_stream
        )
        offset = np.take_along_axis(
            np.clip(offset, -g.max_offset_rad, g.max_offset_rad), side, axis=-1
        )[..., 0]
        flow_heading = wrap_angle(goal_rel + offset)  # (W, F) robot frame
        centre = np.take_along_axis(cyl.centre_m, side[..., None], axis=-2)[..., 0, :]  # (W, F, 2)
        tangent = wrap_angle(
            np.arctan2(centre[..., 1], centre[..., 0])
            + np.take_along_axis(pass_side, side, axis=-1)[..., 0] * np.pi / 2
        )
        flow_cap = self._speed_cap(m.scan_m, flow_heading)
        blocked = (
            flow_cap < g.min_avoid_speed_mps
        )  # the flow's way is shut: go round along the surface
        heading = np.where(blocked, tangent, flow_heading)
        cap = np.where(blocked, self._speed_cap(m.scan_m, tangent), flow_cap)
        avoiding = steer_to_inputs(
            np.clip(np.minimum(speed, cap), np.minimum(g.min_avoid_speed_mps, cap), None),
            heading,
            m,
            w,
            self.tracking.gains,
        )
        avoiding[..., 0] = np.where(
            m.speed_mps > cap, -w.a_max_mps2, avoiding[..., 0]
        )  # over the cap: full brake
        return np.where(avoid.any(axis=-1)[..., None], avoiding, tracking)

    def _speed_cap(self, scan_m: np.ndarray, heading_rel: np.ndarray) -> np.ndarray:
        """Largest speed that can still stop ``stop_margin`` short of the nearest return within
        ``brake_cone`` of a heading (robot frame, (W, F)) or ``travel_cone`` of the way the robot
        moves now: sqrt(2 a_max (rho - stop_margin)). (W, F)"""
        g = self.gains
        cone = np.abs(wrap_angle(self.angles_rad - heading_rel[..., None])) <= np.radians(
            g.brake_cone_deg
        )
        cone |= self._travel_cone
        nearest = np.min(np.where(cone, scan_m, np.inf), axis=-1)
        return np.sqrt(2.0 * self.world.a_max_mps2 * np.maximum(nearest - g.stop_margin_m, 0.0))
