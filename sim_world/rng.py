"""Per-world random streams.

Every world owns a ``numpy.random.SeedSequence(world_seed)`` spawned into independent
streams (scenario, process noise, lidar noise, sensing noise, navigator). The navigator's
own stream lets the ROS navigator node reproduce world ``s``'s navigator from the seed alone.
World ``s`` therefore sees the same obstacles, goals and noise whether it runs alone or in a
batch of 512, which is what makes "seed s" mean one world in evaluation, training and the ROS
simulator alike. numpy only: the ROS navigator node takes its generator from here
(the world's noise draws, jitted, are ``sim_world/noise.py``).
"""

from __future__ import annotations

import numpy as np

STREAMS = ("scenario", "process", "lidar", "sensing", "navigator")


def world_generators(seed: int) -> dict[str, np.random.Generator]:
    """The named generators of one world, all derived from its seed."""
    children = np.random.SeedSequence(seed).spawn(len(STREAMS))
    return {name: np.random.Generator(np.random.PCG64(c)) for name, c in zip(STREAMS, children)}
