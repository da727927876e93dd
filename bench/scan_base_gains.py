"""Held-out scan of ``stream-controller``'s gains (the residual policies' base): each gain set
in each robustness cell, on worlds no evaluation or training uses.

    python bench/scan_base_gains.py --sets '[{}, {"tracking": {"k_speed": 3.0}}]'

A set overrides fields of ``TrackingParams`` ("tracking") and ``StreamControllerParams``
("stream"); {} is the defaults. Prints one line per set: tracking error [m] and collision rate
[%] per cell; with ``--worst N`` a line per cell with the set's N worst worlds by tracking
error (seed: metres) and, for every set after the first, the paired difference of its tracking
error to the first set's over the same worlds, with its 95 % bootstrap interval; with
``--encounters`` a line: each canonical encounter's closest approach [m] and final error [m]
(FAIL where the encounter test would fail). Defaults: seeds
5000.. (held out: the evaluations use 0..99, training 10^6 and up, validation 900000..), 32
worlds x 1000 steps. A changed default means retraining every shipped policy
(docs/TRAINING.md): this script only measures.
"""

from __future__ import annotations

import argparse
import json
from typing import Callable

import numpy as np

from formation_control.comparison import difference_text, paired_difference
from formation_control.controllers.stream import StreamController, StreamControllerParams
from formation_control.controllers.tracking import TrackingParams
from formation_control.encounters import run_encounters
from formation_control.formation import FormationSetup
from formation_control.profiles import cell_params, parse_cell
from formation_control.robustness import ROBUSTNESS_CELLS
from formation_control.rollout import run_episodes
from sim_world.params import WorldParams, from_mapping, range_problem

HELD_OUT_SEED0 = 5000
GROUPS = {"tracking": TrackingParams, "stream": StreamControllerParams}


def checked_gains(gains: object) -> tuple[TrackingParams, StreamControllerParams]:
    """A gain set's parameters; ValueError with a one-line reason for a set that is not an
    object of known groups and fields, or a value outside its range."""
    if not isinstance(gains, dict):
        raise ValueError("is not a JSON object")
    unknown = sorted(set(gains) - set(GROUPS))
    if unknown:
        raise ValueError(f"unknown group(s) {', '.join(unknown)} (known: {', '.join(GROUPS)})")
    out = []
    for group, cls in GROUPS.items():
        values = gains.get(group, {})
        if not isinstance(values, dict):
            raise ValueError(f"{group} is not a JSON object")
        params = from_mapping(cls, values, group)
        problem = range_problem(params, values)
        if problem:
            raise ValueError(f"{group}: {problem}")
        out.append(params)
    return out[0], out[1]


def factory(gains: dict, params: WorldParams) -> Callable[[FormationSetup], StreamController]:
    """``stream-controller`` with ``gains``, for ``run_episodes`` or an encounter."""
    tracking, stream = checked_gains(gains)

    def make(setup: FormationSetup) -> StreamController:
        return StreamController(
            params,
            setup.slots_m,
            setup.beam_angles_rad,
            gains=stream,
            tracking=tracking,
            formation_slots_m=setup.formation_slots_m,
        )

    return make


def scan(
    gains: dict, cell: str, seed0: int, n_worlds: int, steps: int
) -> tuple[dict[str, float], np.ndarray]:
    """Metrics of ``stream-controller`` with ``gains`` in ``cell``, and each world's tracking
    error [m] (n_worlds,)."""
    params = cell_params(WorldParams(), cell)
    seeds = range(seed0, seed0 + n_worlds)
    metrics, _ = run_episodes(params, factory(gains, params), seeds, steps)
    return metrics.result(), metrics.per_episode()["tracking_error_m"]


def worst_line(
    cell: str, errors_m: np.ndarray, first_m: np.ndarray | None, seed0: int, n: int
) -> str:
    """A cell's ``n`` worst worlds (seed: error) and the paired difference to the first set."""
    worst = np.argsort(errors_m)[::-1][:n]
    line = f"  {cell} worst " + ", ".join(f"{seed0 + k}: {errors_m[k]:.2f}" for k in worst)
    if first_m is not None:
        line += "; against the first set: " + difference_text(
            paired_difference(errors_m, first_m), "m"
        )
    return line


def encounters(gains: dict) -> str:
    """Each canonical encounter's closest approach and final error with ``gains``."""
    out = run_encounters(WorldParams(), ["stream-controller"], lambda _, p: factory(gains, p))
    return " | ".join(
        f"{scene} {r['clearance_min_m']:.3f} m / {r['final_error_m']:.2f} m"
        + ("" if r["passed"] else " FAIL")
        for scene, by_method in out.items()
        for r in by_method.values()
    )


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawTextHelpFormatter
    )
    parser.add_argument("--sets", default="[{}]", help="JSON list of gain sets (default: [{}])")
    parser.add_argument(
        "--cells", default=",".join(ROBUSTNESS_CELLS), help="comma-separated cells"
    )
    parser.add_argument("--seed0", type=int, default=HELD_OUT_SEED0, help="first world seed")
    parser.add_argument("--worlds", type=int, default=32, help="worlds per cell (default 32)")
    parser.add_argument("--steps", type=int, default=1000, help="steps per world (default 1000)")
    parser.add_argument(
        "--worst",
        type=int,
        default=0,
        help="print each cell's N worst worlds and the paired difference to the first set",
    )
    parser.add_argument(
        "--encounters", action="store_true", help="also run the canonical encounters per set"
    )
    args = parser.parse_args()
    try:
        sets = json.loads(args.sets)
    except json.JSONDecodeError as exc:
        parser.error(f"--sets is not JSON: {exc.msg}")
    if not isinstance(sets, list):
        parser.error("--sets is not a JSON list of gain sets")
    for gains in sets:  # every set and cell checked before the first runs
        try:
            checked_gains(gains)
        except ValueError as exc:
            parser.error(f"gain set {json.dumps(gains)}: {exc}")
    if args.worst < 0:
        parser.error(f"--worst must be 0 or more, got {args.worst}")
    cells = [c.strip() for c in args.cells.split(",")]
    for cell in cells:
        try:
            parse_cell(cell)
        except ValueError as exc:
            parser.error(str(exc))
    first: dict[str, np.ndarray] = {}  # the first set's per-world errors, by cell
    for k, gains in enumerate(sets):
        row, worst = [], []
        for cell in cells:
            r, errors_m = scan(gains, cell, args.seed0, args.worlds, args.steps)
            row.append(f"{cell} {r['tracking_error_m']:.3f} m {r['collision_rate_pct']:.3f} %")
            if args.worst > 0:  # the bootstrap only when asked
                first.setdefault(cell, errors_m)
                ref = first[cell] if k else None
                worst.append(worst_line(cell, errors_m, ref, args.seed0, args.worst))
        print(json.dumps(gains), "|", " | ".join(row), flush=True)
        if worst:
            print("\n".join(worst), flush=True)
        if args.encounters:
            print("  encounters |", encounters(gains), flush=True)


if __name__ == "__main__":
    main()
