"""Training sweeps on Ray: a grid of ``formation-control train`` runs (costs x seeds x chosen
options), one CPU each, on this machine or on a Ray cluster, then every finished policy
evaluated on held-out worlds and a summary table.

Each run is the ``train`` command itself, in its own directory ``<out>/<run name>`` with the
usual files, so a sweep's run is the same as one started by hand. A run is finished when its
``sweep.json`` exists (written after ``train`` exited 0); running the same sweep again skips
finished runs and starts the others afresh. On a cluster, ``--out`` must be a directory every
node sees (a shared filesystem).
"""

from __future__ import annotations

import itertools
import json
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

DONE = "sweep.json"  # written in a run directory once its train command has exited 0


@dataclass(frozen=True)
class Run:
    """One training run of the grid."""

    name: str  # directory under the sweep's --out
    cost: str
    seed: int
    options: tuple[tuple[str, str], ...]  # (train option without --, value)

    def train_args(self, out: Path) -> list[str]:
        """The ``formation-control train`` arguments of this run."""
        args = ["train", "--cost", self.cost, "--seed", str(self.seed)]
        for key, value in self.options:
            args += [f"--{key}", value]
        return [*args, "--out", str(out / self.name), "--overwrite"]


def parse_options(texts: list[str]) -> list[tuple[str, list[str]]]:
    """``["total_env_steps=2e4,4e4"]`` -> ``[("total-env-steps", ["2e4", "4e4"])]``."""
    grid = []
    for text in texts:
        key, sep, values = text.partition("=")
        choices = [v.strip() for v in values.split(",") if v.strip()]
        if not sep or not key.strip() or not choices:
            raise ValueError(f"--option takes NAME=V1[,V2...], got '{text}'")
        grid.append((key.strip().lstrip("-").replace("_", "-"), choices))
    return grid


def grid_runs(costs: list[str], seeds: list[int], options: list[str]) -> list[Run]:
    """Every combination, named ``<cost>-seed<seed>[-<option>=<value>...]``."""
    grid = parse_options(options)
    keys = [k for k, _ in grid]
    runs = []
    for cost, seed, *values in itertools.product(costs, seeds, *(v for _, v in grid)):
        chosen = tuple(zip(keys, values))
        name = "-".join([f"{cost}-seed{seed}", *(f"{k}={v}" for k, v in chosen)])
        runs.append(Run(name, cost, seed, chosen))
    if len({r.name for r in runs}) != len(runs):
        raise ValueError("the grid names a run twice (a cost, seed or value given twice)")
    return runs


def check_runs(runs: list[Run], out: Path) -> None:
    """Parse every run's train command as the CLI would, so a bad option fails now, not on a
    worker an hour in."""
    from formation_control.cli import build_parser

    parser = build_parser()
    for run in runs:
        try:
            parser.parse_args(run.train_args(out))
        except SystemExit as exc:
            raise ValueError(f"run {run.name}: its train options are refused (above)") from exc


def train_run(args: list[str], out_dir: str) -> dict:
    """One run as a subprocess (the train command, its output as a log in the run directory);
    writes ``sweep.json`` when it succeeds. Returns what it wrote, or the failure."""
    run_dir = Path(out_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    command = [sys.executable, "-m", "formation_control.cli", *args]
    t0 = time.perf_counter()
    with open(run_dir / "train.log", "w") as log:
        rc = subprocess.call(command, stdout=log, stderr=subprocess.STDOUT)
    result = {
        "command": " ".join(["formation-control", *args]),
        "wall_s": round(time.perf_counter() - t0, 1),
        "returncode": rc,
    }
    if rc == 0:
        (run_dir / DONE).write_text(json.dumps(result, indent=2) + "\n")
    return result


def evaluate_run(run_dir: str, episodes: int, steps: int, seed0: int) -> dict[str, float]:
    """The run's policy on held-out worlds (``evaluate``'s metrics)."""
    from formation_control.cli import evaluate_method
    from sim_world.params import WorldParams

    proto = {"episodes": episodes, "steps": steps, "seed0": seed0}
    return evaluate_method(WorldParams(), run_dir, proto)[0]


def run_sweep(
    runs: list[Run],
    out: Path,
    address: str | None,
    cpus: int | None,
    eval_protocol: dict[str, int],
) -> dict:
    """Train the unfinished runs as Ray tasks (one CPU each), evaluate every finished run, and
    write ``summary.json`` and ``summary.md`` in ``out``. Returns the summary."""
    import ray
    from tqdm import tqdm

    out.mkdir(parents=True, exist_ok=True)
    todo = [r for r in runs if not (out / r.name / DONE).is_file()]
    skipped = len(runs) - len(todo)
    ray.init(
        address=address,
        num_cpus=None if address else cpus,
        include_dashboard=False,
        logging_level="WARNING",
        log_to_driver=False,
    )
    try:
        train_task = ray.remote(num_cpus=1)(train_run)
        pending = {train_task.remote(r.train_args(out), str(out / r.name)): r.name for r in todo}
        failed = {}
        desc = f"training ({skipped} finished before)" if skipped else "training"
        with tqdm(total=len(todo), desc=desc, unit="run", disable=None) as bar:
            while pending:
                ready, _ = ray.wait(list(pending), num_returns=1)
                name = pending.pop(ready[0])
                result = ray.get(ready[0])
                if result["returncode"] != 0:
                    failed[name] = result["returncode"]
                bar.update()
        finished = [r for r in runs if (out / r.name / DONE).is_file()]
        eval_task = ray.remote(num_cpus=1)(evaluate_run)
        metrics = ray.get(
            [eval_task.remote(str(out / r.name), *eval_protocol.values()) for r in finished]
        )
    finally:
        ray.shutdown()
    rows = []
    for run, m in zip(finished, metrics):
        done = json.loads((out / run.name / DONE).read_text())
        rows.append(
            {
                "run": run.name,
                "cost": run.cost,
                "seed": run.seed,
                "options": dict(run.options),
                "wall_s": done["wall_s"],
                **m,
            }
        )
    summary = {
        "runs": rows,
        "failed": failed,
        "skipped_finished": skipped,
        "evaluation": eval_protocol,
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    (out / "summary.md").write_text(summary_table(summary) + "\n")
    return summary


def summary_table(summary: dict) -> str:
    """The runs as a Markdown table, with the failures below it."""
    rows = summary["runs"]
    metric_keys = (
        [k for k in rows[0] if k not in ("run", "cost", "seed", "options")] if rows else []
    )
    lines = [
        "| run | " + " | ".join(metric_keys) + " |",
        "|---|" + "---:|" * len(metric_keys),
    ]
    for r in rows:
        cells = [f"{r[k]:.4f}" if isinstance(r[k], float) else str(r[k]) for k in metric_keys]
        lines.append(f"| {r['run']} | " + " | ".join(cells) + " |")
    ev = summary["evaluation"]
    lines.append(
        f"\nEvaluated on {ev['episodes']} held-out worlds from seed {ev['seed0']}, "
        f"{ev['steps']} steps each."
    )
    for name, rc in summary["failed"].items():
        lines.append(f"- {name}: train exited {rc} (see {name}/train.log)")
    return "\n".join(lines)
