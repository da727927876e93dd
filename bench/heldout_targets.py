"""Issue 12's robustness targets and the canonical encounters for candidate policies, on held-out
worlds: how a training recipe is chosen without looking at the evaluation's seeds.

    python bench/heldout_targets.py --json base.json        # stream-controller alone, once
    python bench/heldout_targets.py runs/candidate-a runs/candidate-b --base base.json

Each model directory is put in ``ddpg-stream``'s place and checked against ``stream-controller``
(run once) in every robustness cell, on world seeds 5000.. (the evaluations use 0..99,
training 10^6 and up, validation 900000..), 48 worlds x 2500 steps by default. Prints, per
candidate, the targets met, as ``robustness_targets`` words them for docs/RESULTS.md: each
cell's collision rate beside the base's, its tracking error beside the bound 1.05 x the
base's, each with the paired difference (to the base's rate, to the bound) and its 95 %
interval over the worlds; then the encounters' closest approach. This script only measures:
the protocol's own figures come from ``formation-control evaluate --protocol robustness``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Callable

from formation_control.cli import PAPER_PROTOCOL, evaluate_method, positive, seed
from formation_control.encounters import run_encounters
from formation_control.methods import controller_factory, is_model_dir
from formation_control.policy.onnx_policy import CONFIG_FILE
from formation_control.profiles import parse_cell
from formation_control.robustness import (
    FLOOR,
    ROBUSTNESS_CELLS,
    ROBUSTNESS_PROTOCOL,
    SUBJECT,
    robustness_targets,
    run_robustness,
)
from formation_control.training.env import VALIDATION_SEED0
from sim_world.params import WorldParams
from sim_world.threads import set_kernel_threads

HELD_OUT_SEED0 = 5000
EVALUATION_SEED_LAST = max(  # the protocols' worlds are seeds 0.. this
    p["seed0"] + p["episodes"] - 1 for p in (PAPER_PROTOCOL, ROBUSTNESS_PROTOCOL)
)


def candidate_report(base_report: dict, candidate: str) -> dict:
    """The base's report with ``candidate``'s cells added as the targets' subject."""
    cells = {}
    for cell, data in base_report["cells"].items():
        cells[cell] = {
            "methods": {FLOOR: data["methods"][FLOOR], SUBJECT: data["methods"][candidate]},
            "per_episode": {
                FLOOR: data["per_episode"][FLOOR],
                SUBJECT: data["per_episode"][candidate],
            },
            "protocol": data["protocol"],
        }
    return {"cells": cells}


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawTextHelpFormatter
    )
    parser.add_argument(
        "models",
        nargs="*",
        help="candidate model directories (none: run the base alone, for --base)",
    )
    parser.add_argument(
        "--seed0",
        type=seed,
        default=HELD_OUT_SEED0,
        help=f"first world seed (default {HELD_OUT_SEED0}; held out from "
        f"{EVALUATION_SEED_LAST + 1} to {VALIDATION_SEED0 - 1})",
    )
    parser.add_argument("--worlds", type=positive, default=48, help="worlds per cell (default 48)")
    parser.add_argument(
        "--steps", type=positive, default=2500, help="steps per world (default 2500)"
    )
    parser.add_argument(
        "--cells",
        default=",".join(ROBUSTNESS_CELLS),
        help=f"comma-separated cells (default: all seven, {','.join(ROBUSTNESS_CELLS)})",
    )
    parser.add_argument("--no-encounters", action="store_true", help="skip the encounters")
    parser.add_argument(
        "--base",
        help="take stream-controller's cells from this earlier --json of the same worlds "
        "(it is deterministic: no need to run it again)",
    )
    parser.add_argument("--json", help="write every cell's metrics and the encounters here")
    parser.add_argument("--threads", type=positive, default=1, help="kernel threads (default 1)")
    args = parser.parse_args()
    for model in args.models:
        if not is_model_dir(model):
            parser.error(f"{model} is not a model directory (no {CONFIG_FILE})")
    set_kernel_threads(args.threads)
    base = WorldParams()
    methods = [FLOOR, *args.models]
    cells = tuple(c.strip() for c in args.cells.split(","))
    try:
        for m in methods:
            controller_factory(m, base)  # fail fast on a model that does not load
        for cell in cells:
            parse_cell(cell)
    except ValueError as exc:  # ModelError among them
        parser.error(str(exc))
    proto = {"episodes": args.worlds, "steps": args.steps, "seed0": args.seed0}
    earlier = json.loads(Path(args.base).read_text()) if args.base else None
    if earlier is not None:
        for cell in cells:
            got = earlier["cells"].get(cell, {}).get("protocol", {})
            if {k: got.get(k) for k in proto} != proto:
                parser.error(f"--base {args.base} has no {cell} on these worlds ({proto})")

    def run_cell(cell: str) -> Callable[[WorldParams, str], tuple[dict, dict]]:
        def run(params: WorldParams, method: str) -> tuple[dict, dict]:
            if earlier is not None and method == FLOOR:
                data = earlier["cells"][cell]
                return data["methods"][FLOOR], data["per_episode"][FLOOR]
            return evaluate_method(params, method, proto, label=f"{cell} {method}")[:2]

        return run

    last = args.seed0 + args.worlds - 1
    # held out: none of the protocols' (0..99), validation's (900000..), training's (10^6..) worlds
    held_out = args.seed0 > EVALUATION_SEED_LAST and last < VALIDATION_SEED0
    worlds = f"{'held out' if held_out else 'NOT held out'}, seeds {args.seed0}..{last}"
    report: dict = {"cells": {}}
    for cell in cells:
        one = run_robustness(base, methods, run_cell(cell), proto, (cell,))
        report["cells"].update(one["cells"])
    if not args.no_encounters:
        candidates = run_encounters(base, args.models, controller_factory)
        floor = (
            earlier["encounters"]
            if earlier is not None and "encounters" in earlier
            else run_encounters(base, [FLOOR], controller_factory)
        )
        report["encounters"] = {
            scene: {FLOOR: floor[scene][FLOOR], **candidates[scene]} for scene in candidates
        }
    for cell, data in report["cells"].items():
        b = data["methods"][FLOOR]
        print(
            f"{FLOOR} {cell}: {b['tracking_error_m']:.4f} m, {b['collision_rate_pct']:.4f} %",
            flush=True,
        )
    for model in args.models:
        checks = robustness_targets(candidate_report(report, model))
        met = sum(ok for _, ok in checks)
        print(f"\n{model}: {met} of {len(checks)} targets met ({worlds})")
        for text, ok in checks:
            print(f"  [{'x' if ok else ' '}] {text}")
        for scene, results in report.get("encounters", {}).items():
            r = results[model]
            verdict = "passed" if r["passed"] else "FAILED"
            print(
                f"  encounter {scene}: closest {r['clearance_min_m']:.3f} m, final error "
                f"{r['final_error_m']:.3f} m, {verdict}"
            )
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(report, indent=1) + "\n")
        print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
