"""Measurements -> the observation of ``avoidance/observation.py``, with the per-robot state it needs.

One class for the training environment, the evaluation and the follower node, so the three
can never build different observations. The state carried from step to step: the stream
avoidance (avoid flags, cylinders, c_desired), the dead-reckoned tracking error and the
navigator velocity estimate (both from ``TrackingController``).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from formation_control.avoidance.cylinder import Cylinders
from formation_control.avoidance.observation import build_observation, nearest_neighbours
from formation_control.avoidance.params import AvoidanceParams
from formation_control.avoidance.stream import StreamAvoidance
from formation_control.controllers.tracking import TrackingController, TrackingParams
from sim_world.params import WorldParams
from sim_world.sensing import Measurements

N_NEIGHBOURS = 3  # K of the observation layout


@dataclass
class Observation:
    """One step's observation and the avoidance quantities the costs need."""

    obs: np.ndarray  # (W, F, D) float32
    e_m: np.ndarray  # (W, F, 2) estimated tracking error, world frame
    cylinders: Cylinders
    c: np.ndarray  # (W, F, 2) stream value per side
    c_desired: np.ndarray  # (W, F, 2)
    avoid: np.ndarray  # (W, F, 2) bool


class Observer:
    def __init__(self, world: WorldParams, slots_m: np.ndarray, angles_rad: np.ndarray,
                 avoidance: AvoidanceParams | None = None, tracking: TrackingParams | None = None,
                 n_neighbours: int = N_NEIGHBOURS, backend: str = "numba",
                 formation_slots_m: np.ndarray | None = None) -> None:
        self.world = world
        self.avoidance_params = avoidance or AvoidanceParams()
        self.tracking = TrackingController(world, slots_m, tracking, formation_slots_m)
        self.avoidance = StreamAvoidance(self.avoidance_params, angles_rad, backend)
        self.n_neighbours = n_neighbours

    def reset(self) -> None:
        self.tracking.reset()
        self.avoidance.reset()

    def observe(self, m: Measurements) -> Observation:
        e = self.tracking.estimate_error(m)
        _, cyl, c = self.avoidance.update(m.scan_m)
        av = self.avoidance
        nb = nearest_neighbours(m.range_m, m.bearing_rad, m.in_range, self.n_neighbours, self.world.connection_zone_m)
        obs = build_observation(e, self.tracking.nav_velocity.estimate_mps, m.heading_rad, m.speed_mps,
                                m.yaw_rate_radps, nb, cyl, av.avoid, c - av.c_desired,
                                self.avoidance_params.detect_range_m)
        return Observation(obs, e, cyl, c, av.c_desired, av.avoid)
