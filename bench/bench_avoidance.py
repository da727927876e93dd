"""Time per step of stream avoidance + observation for 512 worlds x 4 followers, beside the
world step itself (world step + measurement), both printed in ms."""

from __future__ import annotations

import time

import numpy as np

from formation_control.avoidance.observation import build_observation, nearest_neighbours
from formation_control.avoidance.params import AvoidanceParams
from formation_control.avoidance.stream import StreamAvoidance
from sim_world.params import WorldParams
from sim_world.world import World


def main(n_worlds: int = 512, steps: int = 100) -> None:
    params = WorldParams(obstacles_min=5, obstacles_max=5)
    world = World(params, range(n_worlds))
    av_params = AvoidanceParams()
    av = StreamAvoidance(av_params, world.geom.angles_rad)
    accel = np.zeros((n_worlds, params.n_followers, 2))
    m = world.measure()
    scans = []
    t0 = time.perf_counter()
    for _ in range(steps):
        world.step(accel)
        m = world.measure()
        scans.append(m)
    t_world = (time.perf_counter() - t0) / steps
    t0 = time.perf_counter()
    for m in scans:
        _, cyl, c = av.update(m.scan_m)
        e = m.relative_to_navigator() - world.slots_m
        nb = nearest_neighbours(m.range_m, m.bearing_rad, m.in_range, 3, params.connection_zone_m)
        build_observation(
            e,
            np.zeros_like(e),
            m.heading_rad,
            m.speed_mps,
            m.yaw_rate_radps,
            nb,
            cyl,
            av.avoid,
            c - av.c_desired,
            av_params.detect_range_m,
        )
    t_av = (time.perf_counter() - t0) / steps
    print(f"{n_worlds} worlds x {params.n_followers} followers")
    print(f"world step + measurement   {1e3 * t_world:8.2f} ms/step")
    print(
        f"avoidance + observation    {1e3 * t_av:8.2f} ms/step  "
        f"({t_av / t_world:.2f} x the world step)"
    )


if __name__ == "__main__":
    main()
