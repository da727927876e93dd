"""formation-control demo supervising its trial: a follower SIGKILLed mid-trial is restarted
and the trial goes on (metrics.json says which robot missed which steps); Ctrl-C stops every
node, closes the bag and exits 130 without a traceback."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("rclpy")

DEMO = [str(Path(sys.executable).with_name("formation-control")), "demo", "--followers", "2"]


def start_demo(out: Path, steps: int) -> subprocess.Popen:
    return subprocess.Popen(
        [*DEMO, "--steps", str(steps), "--out", str(out), "--controller", "stream-controller"],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        start_new_session=True,  # its own process group, as a terminal's job
    )


def wait_for_step(out: Path, step: int, proc: subprocess.Popen, timeout_s: float = 180) -> None:
    log = out / "logs" / "sim_world.log"
    t0 = time.monotonic()
    while not (log.exists() and f"step {step} done" in log.read_text()):
        assert proc.poll() is None, proc.stdout.read()
        assert time.monotonic() - t0 < timeout_s
        time.sleep(0.2)


def child_with(parent: int, text: str) -> int:
    """The pid of ``parent``'s child whose command line contains ``text``."""
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            ppid = int(stat.read_text().rsplit(")", 1)[1].split()[1])
            cmdline = (stat.parent / "cmdline").read_bytes().replace(b"\0", b" ").decode()
        except (FileNotFoundError, ProcessLookupError):
            continue
        if ppid == parent and text in cmdline:
            return int(stat.parent.name)
    raise LookupError(text)


def test_a_killed_follower_is_restarted_and_the_trial_goes_on(tmp_path):
    out = tmp_path / "demo"
    proc = start_demo(out, 400)
    wait_for_step(out, 100, proc)
    os.kill(child_with(proc.pid, "__ns:=/robot_1"), signal.SIGKILL)
    text, _ = proc.communicate(timeout=300)
    assert proc.returncode == 0, text
    metrics = json.loads((out / "metrics.json").read_text())
    (restart,) = metrics["restarts"]
    assert restart["node"] == "robot_1" and restart["exit_code"] == -signal.SIGKILL
    gaps = metrics["steps_without_command"]
    assert set(gaps) == {"robot_1"}, gaps  # robot_0 answered every step
    missed = sum(b - a + 1 for a, b in gaps["robot_1"])
    assert 1 <= missed < 300 and gaps["robot_1"][0][0] >= 100, gaps  # down, then back


def test_ctrl_c_stops_the_demo_quietly_with_a_closed_bag(tmp_path):
    out = tmp_path / "demo"
    proc = start_demo(out, 5000)
    wait_for_step(out, 100, proc)
    os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C: the demo and every node get it
    text, _ = proc.communicate(timeout=60)
    assert proc.returncode == 130, text
    assert "Traceback" not in text, text
    assert (out / "bag" / "metadata.yaml").exists()
    for log in (out / "logs").iterdir():
        assert "Traceback" not in log.read_text(), log


def test_a_simulator_left_alone_gives_up_with_exit_1_and_one_error():
    """No controllers, no navigator: after discovery_timeout_s it says why and exits 1, from a
    timer callback without an exception (the EventsExecutor would log one as FATAL)."""
    sim = Path(sys.executable).with_name("sim_world")
    proc = subprocess.run(
        [str(sim), "--ros-args", "-p", "discovery_timeout_s:=1.0"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    out = proc.stdout + proc.stderr
    assert proc.returncode == 1, out
    assert "timed out waiting for controllers / navigator" in out
    assert "FATAL" not in out and "Traceback" not in out, out
