"""``stream-controller``: slot tracking, and while a side avoids, follow the stream of its
virtual cylinder toward c_desired (no training needed; the floor every learned policy must beat).

Heading law: the desired heading offset is the direction of the flow (u, v) = (dpsi/dy,
-dpsi/dx) at the robot (flow along its heading), plus ``k_stream * (c_desired - c)`` (psi grows
to the robot's left); with both sides avoiding, the side with the nearer shortest ray wins.
Speed law: the tracking speed, capped so the robot can brake before ``stop_margin`` from the
nearest return within ``brake_cone`` of its heading: v <= sqrt(2 a_max (rho - stop_margin)).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from formation_control.avoidance.params import AvoidanceParams
from formation_control.avoidance.stream import StreamAvoidance
from formation_control.controllers.tracking import TrackingController, TrackingParams, velocity_to_inputs
from sim_world.dynamics import wrap_angle
from sim_world.params import WorldParams, spec
from sim_world.sensing import Measurements


@dataclass(frozen=True)
class StreamControllerParams:
    k_stream: float = spec(0.5, "Heading offset per unit of stream-value error (c_desired - c) [rad/(m^2/s)]", 0.0, 100.0)
    max_offset_rad: float = spec(1.2, "Largest heading offset while avoiding [rad]", 0.0, 3.2)
    stop_margin_m: float = spec(0.2, "Braking target: distance kept from the nearest return ahead [m]", 0.0, 10.0)
    min_avoid_speed_mps: float = spec(0.05, "Speed kept while avoiding, so the robot can get round [m/s]", 0.0, 10.0)
    brake_cone_deg: float = spec(30.0, "Returns within +/- this angle of the heading cap the speed [deg]", 0.0, 180.0)


def flow_direction(centre_m: np.ndarray, radius_m: np.ndarray) -> np.ndarray:
    """Angle of the flow velocity at the robot (at -p_cyl, flow along +x), per side. (..., 2)"""
    x, y = -centre_m[..., 0], -centre_m[..., 1]
    rho2 = np.maximum(x * x + y * y, np.maximum(radius_m * radius_m, 1e-12))
    r2 = radius_m * radius_m
    u = 1.0 - r2 * (x * x - y * y) / rho2**2  # dpsi/dy / U
    v = -2.0 * r2 * x * y / rho2**2  # -dpsi/dx / U
    return np.arctan2(v, u)


class StreamController:
    def __init__(self, world: WorldParams, slots_m: np.ndarray, angles_rad: np.ndarray,
                 avoidance: AvoidanceParams | None = None, gains: StreamControllerParams | None = None,
                 tracking: TrackingParams | None = None, backend: str = "numba") -> None:
        self.world = world
        self.gains = gains or StreamControllerParams()
        self.tracking = TrackingController(world, slots_m, tracking)
        self.avoidance = StreamAvoidance(avoidance or AvoidanceParams(), angles_rad, backend)
        self._ahead = np.abs(np.asarray(angles_rad)) <= np.radians(self.gains.brake_cone_deg)  # (B,)
        self.cylinders = None  # the last step's (Cylinders, avoid flags (W, F, 2)), for display

    def reset(self) -> None:
        self.tracking.reset()
        self.avoidance.reset()

    def act(self, m: Measurements) -> np.ndarray:
        g, w = self.gains, self.world
        desired, _ = self.tracking.desired_velocity(m)
        _, cyl, c = self.avoidance.update(m.scan_m)
        avoid = self.avoidance.avoid  # (W, F, 2)
        self.cylinders = (cyl, avoid)
        offset = flow_direction(cyl.centre_m, cyl.radius_m) + g.k_stream * (self.avoidance.c_desired - c)
        offset = np.clip(offset, -g.max_offset_rad, g.max_offset_rad)
        pm = np.where(avoid, cyl.shortest_m, np.inf)
        side = np.argmin(pm, axis=-1)[..., None]
        any_avoid = avoid.any(axis=-1)
        chosen = np.take_along_axis(offset, side, axis=-1)[..., 0]
        nearest = np.min(m.scan_m[..., self._ahead], axis=-1)
        speed = np.hypot(desired[..., 0], desired[..., 1])
        cap = np.sqrt(2.0 * w.a_max_mps2 * np.maximum(nearest - g.stop_margin_m, 0.0))
        speed_avoid = np.clip(np.minimum(speed, cap), np.minimum(g.min_avoid_speed_mps, cap), None)
        heading = wrap_angle(m.heading_rad + chosen)
        avoid_vel = speed_avoid[..., None] * np.stack([np.cos(heading), np.sin(heading)], axis=-1)
        return velocity_to_inputs(np.where(any_avoid[..., None], avoid_vel, desired), m, w, self.tracking.gains)
