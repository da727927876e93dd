"""World steps with lidar (4 followers, 5 obstacles, 120 beams) at n_worlds = 1, 64, 512, 4096.

Prints a table and, with --json FILE, writes
{"agent_steps_per_s": {"1": ..., "64": ..., "512": ..., "4096": ...}} (and "vmas_agent_steps_per_s"
when VMAS is installed: ``pip install -e '.[vmas]'``).
One agent-step = one follower advanced one dt with its full measurement (lidar + range/bearing).
VMAS, for comparison in the same run: its navigation scenario with 4 agents and the same lidar
(120 rays, the same range), random continuous actions, on the CPU.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np

from sim_world.params import WorldParams
from sim_world.world import World

SIZES = (1, 64, 512, 4096)
PARAMS = WorldParams(obstacles_min=5, obstacles_max=5)


def duration(text: str) -> float:
    """An argparse type: a length of time in seconds, finite and more than 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"a time in seconds is needed, got '{text}'") from None
    if not 0.0 < value < math.inf:
        raise argparse.ArgumentTypeError(f"more than 0 s (and finite) is needed, got {value}")
    return value


def bench(n_worlds: int, seconds: float) -> float:
    """Agent-steps per second of ``World.step`` + ``World.measure``."""
    world = World(PARAMS, range(n_worlds))
    rng = np.random.default_rng(0)
    accel = rng.uniform(-0.3, 0.3, size=(n_worlds, PARAMS.n_followers, 2))
    world.step(accel)
    world.measure()  # compile / warm up
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        world.step(accel)
        world.measure()
        steps += 1
    return steps * n_worlds * PARAMS.n_followers / (time.perf_counter() - start)


def bench_vmas(n_worlds: int, seconds: float) -> float:
    """Agent-steps per second of VMAS's navigation scenario with the same lidar."""
    import torch
    import vmas

    env = vmas.make_env(
        "navigation",
        num_envs=n_worlds,
        device="cpu",
        continuous_actions=True,
        seed=0,
        n_agents=PARAMS.n_followers,
        n_lidar_rays=PARAMS.lidar_n_beams,
        lidar_range=PARAMS.lidar_range_max_m,
    )
    env.reset()
    actions = [torch.zeros((n_worlds, 2)) for _ in range(PARAMS.n_followers)]
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        for a in actions:
            a.uniform_(-1.0, 1.0)
        env.step(actions)
        steps += 1
    return steps * n_worlds * PARAMS.n_followers / (time.perf_counter() - start)


def vmas_installed() -> bool:
    try:
        import vmas  # noqa: F401
    except ImportError:
        return False
    return True


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--json", help="write the figures to this file")
    parser.add_argument(
        "--seconds", type=duration, default=3.0, help="time per batch size (default 3 s)"
    )
    parser.add_argument(
        "--worlds", type=int, nargs="+", default=SIZES, help="batch sizes (default 1 64 512 4096)"
    )
    parser.add_argument("--no-vmas", action="store_true", help="skip VMAS even if installed")
    args = parser.parse_args()
    if min(args.worlds) < 1:
        parser.error(f"--worlds need at least 1 world each, got {args.worlds}")
    if args.json and not Path(args.json).resolve().parent.is_dir():
        parser.error(f"--json {args.json}: no directory {Path(args.json).resolve().parent}")
    with_vmas = vmas_installed() and not args.no_vmas
    rates = {str(n): bench(n, args.seconds) for n in args.worlds}
    vmas_rates = {str(n): bench_vmas(n, args.seconds) for n in args.worlds} if with_vmas else {}
    print(f"{'n_worlds':>9} {'agent-steps/s':>15}" + (f" {'VMAS':>12} {'ratio':>7}" * with_vmas))
    for n, r in rates.items():
        row = f"{n:>9} {r:>15,.0f}"
        if with_vmas:
            row += f" {vmas_rates[n]:>12,.0f} {r / vmas_rates[n]:>6.1f}x"
        print(row)
    if not vmas_installed():
        print("(VMAS not installed: pip install -e '.[vmas]' for the comparison)")
    if args.json:
        out = {"agent_steps_per_s": rates}
        if with_vmas:
            out["vmas_agent_steps_per_s"] = vmas_rates
        with open(args.json, "w") as f:
            json.dump(out, f, indent=2)


if __name__ == "__main__":
    main()
