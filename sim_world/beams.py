"""Lidar beam geometry, apart from the numba ray caster so that a controller can use it
without importing numba (the controller node's memory)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from sim_world.params import WorldParams


@dataclass(frozen=True)
class BeamGeometry:
    """Beam angles in the robot frame (x forward, y left; REP 103)."""

    n_beams: int
    angle_min_rad: float
    angle_increment_rad: float
    range_min_m: float
    range_max_m: float

    @classmethod
    def from_params(cls, params: WorldParams) -> BeamGeometry:
        """The simulated lidar of ``params`` (its lidar_* fields)."""
        return cls(
            params.lidar_n_beams,
            math.radians(params.lidar_angle_min_deg),
            math.radians(params.lidar_angle_increment_deg),
            params.lidar_range_min_m,
            params.lidar_range_max_m,
        )

    @property
    def angles_rad(self) -> np.ndarray:
        """(n_beams,)"""
        return self.angle_min_rad + self.angle_increment_rad * np.arange(self.n_beams)

    @cached_property
    def directions(self) -> np.ndarray:
        """(2, n_beams): cos and sin of each beam's angle, which the ray caster rotates by the
        robot's heading instead of taking two functions per beam."""
        return np.stack([np.cos(self.angles_rad), np.sin(self.angles_rad)])
