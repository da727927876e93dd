"""``apf-controller``: a classical artificial potential field on the raw lidar.

Desired world velocity = the tracking law's velocity (attraction to the slot) + the sum over
beams with a return rho < d_influence of k_rep (1/rho - 1/d_influence) / rho^2 pointing away
from the return (Khatib 1986), capped at v_max.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from formation_control.controllers.tracking import (
    TrackingController,
    TrackingParams,
    velocity_to_inputs,
)
from sim_world.params import WorldParams, spec
from sim_world.sensing import Measurements


@dataclass(frozen=True)
class ApfParams:
    k_rep: float = spec(0.02, "Repulsive gain [m^3/s]", 0.0, 100.0)
    d_influence_m: float = spec(
        0.7, "Returns closer than this repel (default d_risk) [m]", 0.0, 100.0
    )
    min_ray_m: float = spec(0.05, "Floor on a return's range in the repulsion [m]", 1e-6, 10.0)


class ApfController:
    def __init__(
        self,
        world: WorldParams,
        slots_m: np.ndarray,
        angles_rad: np.ndarray,
        gains: ApfParams | None = None,
        tracking: TrackingParams | None = None,
        formation_slots_m: np.ndarray | None = None,
    ) -> None:
        self.world = world
        self.gains = gains or ApfParams()
        self.tracking = TrackingController(world, slots_m, tracking, formation_slots_m)
        self.angles_rad = np.asarray(angles_rad, dtype=float)

    def reset(self) -> None:
        self.tracking.reset()

    def act(self, m: Measurements) -> np.ndarray:
        g = self.gains
        desired, _ = self.tracking.desired_velocity(m)
        rho = np.maximum(m.scan_m, g.min_ray_m)  # (W, F, B)
        push = np.where(
            rho < g.d_influence_m, g.k_rep * (1.0 / rho - 1.0 / g.d_influence_m) / rho**2, 0.0
        )
        beam_world = m.heading_rad[..., None] + self.angles_rad  # (W, F, B)
        rep = -np.stack(
            [np.sum(push * np.cos(beam_world), -1), np.sum(push * np.sin(beam_world), -1)], axis=-1
        )
        vel = desired + rep
        norm = np.hypot(vel[..., 0], vel[..., 1])
        vel *= np.minimum(1.0, self.world.v_max_mps / np.maximum(norm, 1e-9))[..., None]
        return velocity_to_inputs(vel, m, self.world, self.tracking.gains)
