"""What a controller needs to know of the formation, whoever builds it: the offline world
(every follower of a batch), the training env, or a follower_controller node (one robot).

numpy only. Controller factories (``methods.controller_factory``) take a ``FormationSetup``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from sim_world.world import World


@dataclass(frozen=True)
class FormationSetup:
    slots_m: np.ndarray  # (F, 2) the slots of the followers this controller drives
    formation_slots_m: np.ndarray  # (K, 2) every follower's slot by robot index (row j: robot_j)
    beam_angles_rad: np.ndarray  # (B,) the lidar beam angles the scans arrive on

    @classmethod
    def of_world(cls, world: World) -> FormationSetup:
        """Every follower of a batched ``sim_world.world.World``: they are the whole formation."""
        return cls(world.slots_m, world.slots_m, world.geom.angles_rad)

    @classmethod
    def one_robot(
        cls, robot_index: int, formation_slots_m: np.ndarray, beam_angles_rad: np.ndarray
    ) -> FormationSetup:
        """Robot ``robot_index`` of the formation, alone (a follower_controller node)."""
        slots = np.asarray(formation_slots_m, dtype=float)
        return cls(slots[robot_index : robot_index + 1], slots, np.asarray(beam_angles_rad))
