"""World steps with lidar (4 followers, 5 obstacles) at n_worlds = 1, 64, 512.

Prints a table and, with --json FILE, writes
{"agent_steps_per_s": {"1": ..., "64": ..., "512": ...}}.
One agent-step = one follower advanced one dt with its full measurement (lidar + range/bearing).
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from sim_world.params import WorldParams
from sim_world.world import World


def bench(n_worlds: int, seconds: float) -> float:
    params = WorldParams(obstacles_min=5, obstacles_max=5)
    world = World(params, range(n_worlds))
    rng = np.random.default_rng(0)
    accel = rng.uniform(-0.3, 0.3, size=(n_worlds, params.n_followers, 2))
    world.step(accel)
    world.measure()  # compile / warm up
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        world.step(accel)
        world.measure()
        steps += 1
    return steps * n_worlds * params.n_followers / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--json", help="write the figures to this file")
    parser.add_argument(
        "--seconds", type=float, default=3.0, help="time per batch size (default 3 s)"
    )
    args = parser.parse_args()
    rates = {str(n): bench(n, args.seconds) for n in (1, 64, 512)}
    print(f"{'n_worlds':>9} {'agent-steps/s':>15}")
    for n, r in rates.items():
        print(f"{n:>9} {r:>15,.0f}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"agent_steps_per_s": rates}, f, indent=2)


if __name__ == "__main__":
    main()
