"""Training sweeps on Ray: a grid of ``formation-control train`` runs (costs x seeds x chosen
options), one CPU each, on this machine or on a Ray cluster, then every finished policy
evaluated on held-out worlds and a summary table.

Each run is the ``train`` command itself, in its own directory ``<out>/<run name>`` with the
usual files, so a sweep's run is the same as one started by hand. A run is finished when its
``sweep.json`` exists (written after ``train`` exited 0); running the same sweep again skips
finished runs, continues interrupted ones from their last checkpoint (``train --resume``) and
starts the others afresh. On a cluster, ``--out`` must be a directory every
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
# train options the sweep sets itself (the grid's axes and the run directory)
OWN_OPTIONS = {"cost", "seed", "out", "overwrite"}


@dataclass(frozen=True)
class Run:
    """One training run of the grid."""

    name: str  # directory under the sweep's --out
    cost: str
    seed: int
    options: tuple[tuple[str, str], ...]  # (train option without --, value)

    def train_args(self, out: Path, resume: bool = False) -> list[str]:
        """The ``formation-control train`` arguments of this run (``resume``: continue it from
        its checkpoint); ``true``/``false`` give a boolean option's ``--name`` / ``--no-name``."""
        args = ["train", "--cost", self.cost, "--seed", str(self.seed)]
        for key, value in self.options:
            if value.lower() in ("true", "false"):
                args.append(f"--{key}" if value.lower() == "true" else f"--no-{key}")
            else:
                args += [f"--{key}", *value.split()]
        return [*args, "--out", str(out / self.name), "--resume" if resume else "--overwrite"]

    def command(self, out: Path) -> str:
        return " ".join(["formation-control", *self.train_args(out)])


def parse_options(texts: list[str]) -> list[tuple[str, list[str]]]:
    """``["total_env_steps=2e4,4e4"]`` -> ``[("total-env-steps", ["2e4", "4e4"])]``; a
    value with spaces is several values of one option (``hidden=64 64``)."""
    grid: list[tuple[str, list[str]]] = []
    for text in texts:
        key, sep, values = text.partition("=")
        key = key.strip().lstrip("-").replace("_", "-")
        choices = [v.strip() for v in values.split(",") if v.strip()]
        if not sep or not key or not choices:
            raise ValueError(f"--option takes NAME=V1[,V2...], got '{text}'")
        if key in OWN_OPTIONS:
            raise ValueError(f"--option {key}: the sweep sets it (use --costs, --seeds, --out)")
        if key in (k for k, _ in grid):
            raise ValueError(f"--option {key} given twice: give its values as {key}=V1,V2")
        grid.append((key, choices))
    return grid


def grid_runs(costs: list[str], seeds: list[int], options: list[str]) -> list[Run]:
    """Every combination, named ``<cost>-seed<seed>[-<option>=<value>...]`` by the options
    with more than one value (the others are the same in every run)."""
    grid = parse_options(options)
    keys = [k for k, _ in grid]
    swept = {k for k, v in grid if len(v) > 1}
    runs = []
    for cost, seed, *values in itertools.product(costs, seeds, *(v for _, v in grid)):
        chosen = tuple(zip(keys, values))
        tags = [f"{k}={v.replace(' ', '_')}" for k, v in chosen if k in swept]
        runs.append(Run("-".join([f"{cost}-seed{seed}", *tags]), cost, seed, chosen))
    if len({r.name for r in runs}) != len(runs):
        raise ValueError("the grid names a run twice (a cost, seed or value given twice)")
    return runs


def check_runs(runs: list[Run], out: Path) -> None:
    """Build every run's training config as ``train`` would, so that a bad option, or options
    that clash, fail now and not on a worker an hour in; and refuse a finished run in ``out``
    that was made by another command."""
    from formation_control.cli import build_parser, train_config, world_params

    parser = build_parser()
    for run in runs:
        try:
            args = parser.parse_args(run.train_args(out))
        except SystemExit as exc:
            raise ValueError(f"run {run.name}: its train options are refused (above)") from exc
        try:
            train_config(args), world_params(args.params)
        except ValueError as exc:
            raise ValueError(f"run {run.name}: {exc}") from None
        done = out / run.name / DONE
        if done.is_file() and json.loads(done.read_text())["command"] != run.command(out):
            raise ValueError(
                f"{out / run.name} holds a finished run of another command "
                f"({done}): choose another --out"
            )


def train_run(args: list[str], out_dir: str, command: str) -> dict:
    """One run as a subprocess (the train command, its output as a log in the run directory);
    writes ``sweep.json`` (with the run's ``command``) when it succeeds. Returns what it wrote,
    or the failure."""
    run_dir = Path(out_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    command_text, command = command, [sys.executable, "-m", "formation_control.cli", *args]
    t0 = time.perf_counter()
    with open(run_dir / "train.log", "a") as log:  # a resumed run's log goes on
        rc = subprocess.call(command, stdout=log, stderr=subprocess.STDOUT)
    result = {
        "command": command_text,
        "wall_s": round(time.perf_counter() - t0, 1),
        "returncode": rc,
    }
    if rc == 0:  # the trainer's own wall time: over every process of a resumed run
        result["wall_s"] = json.loads((run_dir / "policy.json").read_text())["training"]["wall_s"]
        (run_dir / DONE).write_text(json.dumps(result, indent=2) + "\n")
    return result


def evaluate_run(
    run_dir: str, params: str | None, episodes: int, steps: int, seed0: int
) -> dict[str, float]:
    """The run's policy on held-out worlds (``evaluate``'s metrics), in the world it was
    trained for (its ``params`` file, else the paper's), on the one CPU its task holds."""
    from formation_control.cli import evaluate_method, world_params
    from sim_world.threads import set_kernel_threads

    set_kernel_threads(1)

    proto = {"episodes": episodes, "steps": steps, "seed0": seed0}
    return evaluate_method(world_params(params), run_dir, proto)[0]


def resumable(run_dir: Path) -> bool:
    """An interrupted run with a checkpoint to continue from (``train --resume``)."""
    return (run_dir / "checkpoint.pt").is_file() and (run_dir / "replay.npz").is_file()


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
    if skipped:
        print(f"{skipped} of {len(runs)} runs finished before: skipped")
    resumed = {r.name for r in todo if resumable(out / r.name)}
    if resumed:
        print(
            f"{len(resumed)} interrupted runs continue from their checkpoints"
            if len(resumed) > 1
            else "1 interrupted run continues from its checkpoint"
        )
    ray.init(
        address=address,
        num_cpus=None if address else cpus,
        include_dashboard=False,
        logging_level="WARNING",
        log_to_driver=False,
    )
    try:
        train_task = ray.remote(num_cpus=1)(train_run)
        pending = {
            train_task.remote(
                r.train_args(out, resume=r.name in resumed), str(out / r.name), r.command(out)
            ): r.name
            for r in todo
        }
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
            [
                eval_task.remote(
                    str(out / r.name), dict(r.options).get("params"), *eval_protocol.values()
                )
                for r in finished
            ]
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
