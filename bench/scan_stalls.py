"""Held-out census of stalled followers: how much of a method's tracking error comes from
followers stopped off their slots (docs/TRAINING.md, session 14: in the dense cells, followers
caught between two obstacles inside the stop margin).

    python bench/scan_stalls.py --method stream-controller --cells noiseless/dense,low/dense

A follower-step is stalled while the follower moves below ``--speed`` and is more than
``--off`` from its slot; an episode "has a stall" when one follower stays stalled for
``--steps-stalled`` steps in a row. Prints per cell: the mean tracking error (over followers
and steps), how many episodes have a stall (and of 150 steps or more), and the mean of the
episodes with and without one. Worlds: seeds 5000.. (held out, as bench/scan_base_gains.py).
"""

from __future__ import annotations

import argparse

import numpy as np
from tqdm import tqdm

from formation_control.methods import controller_factory, is_method
from formation_control.profiles import cell_params
from formation_control.robustness import ROBUSTNESS_CELLS
from formation_control.rollout import FormationSetup
from sim_world.params import WorldParams
from sim_world.world import World

HELD_OUT_SEED0 = 5000
LONG_STALL_STEPS = 150


def census(
    method: str, cell: str, seeds: range, steps: int, speed_mps: float, off_m: float
) -> tuple[np.ndarray, np.ndarray]:
    """Per episode: the mean tracking error [m] and the longest stall [steps]. (W,) each."""
    params = cell_params(WorldParams(), cell)
    world = World(params, seeds)
    controller = controller_factory(method, params)(FormationSetup.of_world(world))
    controller.reset()
    m = world.measure()
    run = np.zeros((world.n_worlds, world.n_followers), dtype=int)  # (W, F) current stall
    longest = np.zeros_like(run)
    err_sum = np.zeros(world.n_worlds)
    for _ in tqdm(range(steps), desc=f"{method} {cell}", leave=False):
        world.step(controller.act(m))
        m = world.measure()
        err = np.linalg.norm(world.tracking_error(), axis=-1)  # (W, F)
        stalled = (world.state[..., 2] < speed_mps) & (err > off_m)
        run = np.where(stalled, run + 1, 0)
        longest = np.maximum(longest, run)
        err_sum += err.mean(axis=-1)
    return err_sum / steps, longest.max(axis=-1)


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawTextHelpFormatter
    )
    parser.add_argument("--method", default="stream-controller", help="a method or model dir")
    parser.add_argument(
        "--cells", default="noiseless/dense,low/dense", help="comma-separated robustness cells"
    )
    parser.add_argument("--seed0", type=int, default=HELD_OUT_SEED0, help="first world seed")
    parser.add_argument("--worlds", type=int, default=48, help="worlds per cell (default 48)")
    parser.add_argument("--steps", type=int, default=2500, help="steps per world (default 2500)")
    parser.add_argument("--speed", type=float, default=0.02, help="stalled below [m/s]")
    parser.add_argument("--off", type=float, default=0.5, help="... and this far off [m]")
    parser.add_argument(
        "--steps-stalled", type=int, default=50, help="steps in a row that make a stall"
    )
    args = parser.parse_args()
    if not is_method(args.method):
        parser.error(f"unknown method or model dir '{args.method}'")
    cells = args.cells.split(",")
    bad = [c for c in cells if c not in ROBUSTNESS_CELLS]
    if bad:
        parser.error(f"unknown cell '{bad[0]}': one of {', '.join(ROBUSTNESS_CELLS)}")
    seeds = range(args.seed0, args.seed0 + args.worlds)
    for cell in cells:
        mean, longest = census(args.method, cell, seeds, args.steps, args.speed, args.off)
        has = longest >= args.steps_stalled
        with_, without = (mean[has].mean() if has.any() else float("nan")), mean[~has].mean()
        print(
            f"{cell:16s} {args.method}: mean {mean.mean():.3f} m | {has.sum()} of {len(mean)} "
            f"episodes with a stall ({(longest >= LONG_STALL_STEPS).sum()} of "
            f">= {LONG_STALL_STEPS} steps) | with {with_:.3f} m, without {without:.3f} m",
            flush=True,
        )


if __name__ == "__main__":
    main()
