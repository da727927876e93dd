"""Lidar beam geometry, apart from the numba ray caster so that a controller can use it
without importing numba (the controller node's memory)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class BeamGeometry:
    """Beam angles in the robot frame (x forward, y left; REP 103)."""

    n_beams: int
    angle_min_rad: float
    angle_increment_rad: float
    range_min_m: float
    range_max_m: float

    @property
    def angles_rad(self) -> np.ndarray:
        """(n_beams,)"""
        return self.angle_min_rad + self.angle_increment_rad * np.arange(self.n_beams)
