"""formation-control sweep: two tiny training runs through Ray on this machine, both outputs
and the summary; run again, the finished runs are skipped."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("ray")

CLI = Path(sys.executable).with_name("formation-control")
TINY = [
    "--option", "steps=60",
    "--option", "learning-starts=20",
    "--option", "actor-starts=20",
    "--option", "batch-size=32",
    "--option", "buffer-size=2000",
    "--option", "worlds=2",
    "--option", "episode-steps=30",
    "--option", "val-worlds=2",
    "--option", "val-steps=20",
    "--option", "val-every-episodes=1",
]  # fmt: skip


def sweep(out: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [str(CLI), "sweep", "--costs", "stream", "--seeds", "0,1", *TINY, "--out", str(out),
         "--cpus", "2", "--eval-episodes", "2", "--eval-steps", "30"],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip


def test_a_two_run_sweep_trains_both_evaluates_them_and_resumes(tmp_path):
    done = sweep(tmp_path)
    assert done.returncode == 0, done.stdout + done.stderr
    names = sorted(p.name for p in tmp_path.iterdir() if p.is_dir())
    assert names == ["stream-seed0", "stream-seed1"]  # named by what differs
    for name in names:
        for f in ("log.csv", "actor.onnx", "policy.json", "config.json", "sweep.json"):
            assert (tmp_path / name / f).is_file(), (name, f)
        run = json.loads((tmp_path / name / "sweep.json").read_text())
        assert run["returncode"] == 0 and "--steps 60" in run["command"]
        policy = json.loads((tmp_path / name / "policy.json").read_text())
        assert run["wall_s"] == policy["training"]["wall_s"]  # the trainer's, resumed or not
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert [r["run"] for r in summary["runs"]] == names and not summary["failed"]
    for r in summary["runs"]:
        assert r["tracking_error_m"] > 0.0 and 0.0 <= r["collision_rate_pct"] <= 100.0
    assert "| stream-seed0" in (tmp_path / "summary.md").read_text()
    actors = {n: (tmp_path / n / "actor.onnx").read_bytes() for n in names}
    assert actors[names[0]] != actors[names[1]]  # two seeds, two policies

    (tmp_path / names[1] / "sweep.json").unlink()  # as if interrupted during the second run
    again = sweep(tmp_path)
    assert again.returncode == 0, again.stdout + again.stderr
    assert json.loads((tmp_path / "summary.json").read_text())["skipped_finished"] == 1
    assert "1 of 2 runs finished before: skipped" in again.stdout
    assert (tmp_path / names[0] / "actor.onnx").read_bytes() == actors[names[0]]  # untouched
    assert (tmp_path / names[1] / "sweep.json").is_file()


@pytest.mark.parametrize(
    ("options", "said"),
    [
        (["steps=-5"], "its train options are refused"),
        (
            ["steps=10"],
            "learning_starts (--learning-starts, 1000) must be below total_env_steps "
            "(--total-env-steps, 10)",
        ),  # two clash
        (["seed=3"], "--option seed: the sweep sets it"),
        (["steps=100", "steps=200"], "--option steps given twice"),
    ],
)
def test_a_bad_option_is_refused_before_anything_runs(tmp_path, options, said):
    done = subprocess.run(
        [str(CLI), "sweep", "--costs", "stream", "--out", str(tmp_path)]
        + [arg for o in options for arg in ("--option", o)],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert done.returncode == 2 and said in done.stderr, done.stderr
    assert not any(tmp_path.iterdir())


def test_an_interrupted_run_is_continued_with_resume(tmp_path):
    """A run directory with a checkpoint and its replay (a run killed midway: test_train_resume)
    is continued with ``train --resume``; one without is started again with ``--overwrite``."""
    from formation_control.sweep import grid_runs, resumable

    (run,) = grid_runs(["stream"], [0], ["steps=60"])
    assert run.train_args(tmp_path)[-1] == "--overwrite"
    assert run.train_args(tmp_path, resume=True)[-2:] == [str(tmp_path / run.name), "--resume"]
    (tmp_path / run.name).mkdir()
    (tmp_path / run.name / "checkpoint.pt").write_bytes(b"")
    assert not resumable(tmp_path / run.name)  # a finished run keeps no replay
    (tmp_path / run.name / "replay.npz").write_bytes(b"")
    assert resumable(tmp_path / run.name)
