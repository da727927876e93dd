"""`formation-control train --resume`: a run killed (SIGKILL) after a checkpoint continues where
it stopped, with the same transitions, updates and losses as the run that was never
interrupted; what cannot be resumed is refused with one line."""

from __future__ import annotations

import csv
import shlex
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

torch = pytest.importorskip("torch")

CLI = [sys.executable, "-m", "formation_control.cli"]
RUN = shlex.split(
    "train --cost stream --steps 280 --learning-starts 20 --actor-starts 20 --batch-size 64 "
    "--buffer-size 1500 --worlds 2 --episode-steps 40 --checkpoint-every-episodes 1 "
    "--val-every-episodes 2 --val-worlds 2 --val-steps 20 --log-every-episodes 1"
)  # 7 episodes; the buffer wraps round (1500 < 280 x 2 x 4)


def log_rows(run: Path) -> list[dict]:
    with open(run / "log.csv", newline="") as f:
        return [{k: v for k, v in row.items() if k != "wall_s"} for row in csv.DictReader(f)]


def kill_after_a_checkpoint(out: Path, episodes: int, run: list[str]) -> None:
    """Start ``run``, SIGKILL it once a checkpoint of at least ``episodes`` episodes is on
    disk."""
    proc = subprocess.Popen([*CLI, *run, "--out", str(out)], stderr=subprocess.DEVNULL)
    try:
        t_end = time.monotonic() + 300
        while time.monotonic() < t_end and proc.poll() is None:
            path = out / "checkpoint.pt"
            if path.is_file() and torch.load(path, weights_only=True)["episode"] >= episodes:
                break
            time.sleep(0.05)  # polling a file the run writes, not waiting on a guess
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL, "the run ended before it could be killed"


def fails(*args: str) -> str:
    """The one-line error of a train command that must fail."""
    done = subprocess.run([*CLI, *args], capture_output=True, text=True)
    assert done.returncode != 0
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1, done.stderr
    return lines[0]


@pytest.mark.parametrize(
    "options",
    [["--algorithm", "ddpg"], ["--algorithm", "td3"], ["--actor-average", "0.05"]],
    ids=["ddpg", "td3", "actor-average"],
)
def test_a_killed_run_resumes_where_it_stopped(tmp_path, options):
    run = [*RUN, *options]  # TD3 keeps two more networks to resume, an averaged actor one
    straight, killed = tmp_path / "straight", tmp_path / "killed"
    subprocess.run([*CLI, *run, "--out", str(straight)], check=True, capture_output=True)
    kill_after_a_checkpoint(killed, episodes=3, run=run)
    at = torch.load(killed / "checkpoint.pt", weights_only=True)
    assert not at["finished"] and (killed / "replay.npz").is_file()
    assert 3 <= at["episode"] < 7
    # what cannot be resumed, or would replace the run, is refused first
    other = [a if a != "1500" else "2000" for a in run]
    assert "another ddpg (buffer_size: 1500 there, 2000 here)" in fails(
        *other, "--out", str(killed), "--resume"
    )
    assert "pick one" in fails(*run, "--out", str(killed), "--resume", "--overwrite")
    assert "--resume to continue it" in fails(*run, "--out", str(killed))
    subprocess.run([*CLI, *run, "--out", str(killed), "--resume"], check=True, capture_output=True)
    ours, ref = log_rows(killed), log_rows(straight)
    assert [r["episode"] for r in ours] == [str(k) for k in range(1, 8)]  # none twice
    for a, b in zip(ours, ref):
        for key in b:
            if key == "profile" or b[key] == "":  # no validation in this episode: empty
                assert a[key] == b[key], (a["episode"], key)
            else:
                assert np.isclose(float(a[key]), float(b[key]), rtol=1e-6, equal_nan=True), (
                    a["episode"],
                    key,
                )
    end_a, end_b = (torch.load(r / "checkpoint.pt", weights_only=True) for r in (killed, straight))
    assert end_a["finished"] and end_a["updates"] == end_b["updates"]
    for net in ("actor", "actor_average") if "actor_average" in end_b else ("actor",):
        for key in end_b[net]:
            assert torch.allclose(end_a[net][key], end_b[net][key], atol=1e-6), (net, key)
    assert end_a["best"]["episode"] == end_b["best"]["episode"]
    assert not (killed / "replay.npz").exists()  # a finished run keeps no replay
    assert "finished run: nothing to resume" in fails(*run, "--out", str(killed), "--resume")
    assert "no checkpoint.pt" in fails(*run, "--out", str(tmp_path / "none"), "--resume")
