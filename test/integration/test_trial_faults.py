"""Faults in a real-time trial of separate processes (simulator, navigator, two followers in
timer mode): the simulator SIGKILLed, and one follower frozen by SIGSTOP for 2 s. A probe in
this process records every follower command with its arrival time."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

rclpy = pytest.importorskip("rclpy")

from geometry_msgs.msg import AccelStamped  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402

from formation_control import resources  # noqa: E402

FOLLOWERS = 2
SLOTS = [0.0, 180.0]


def start(tmp: Path, node: str, full_name: str, values: dict, *ros: str) -> subprocess.Popen:
    """A node with world.yaml, its own file and this trial's values keyed by its full name
    (as the demo and the launch file pass them)."""
    params = resources.params_dir()
    override = tmp / f"{full_name.strip('/').replace('/', '_')}.yaml"
    override.write_text(yaml.safe_dump({full_name: {"ros__parameters": values}}))
    files = [params / "world.yaml", params / f"{node}.yaml", override]
    cmd = [sys.executable, "-m", "formation_control.nodes.entry", node, "--ros-args", *ros]
    cmd += [arg for f in files for arg in ("--params-file", str(f))]
    log = (tmp / f"{full_name.strip('/').replace('/', '_')}.log").open("w")
    return subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT)


class Commands:
    """Every follower's cmd_accel: (arrival time [monotonic s], a, beta) per robot."""

    def __init__(self) -> None:
        self.node = rclpy.create_node("command_probe")
        qos = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
        self.got: dict[int, list[tuple[float, float, float]]] = {i: [] for i in range(FOLLOWERS)}
        self.subs = [
            self.node.create_subscription(
                AccelStamped,
                f"/robot_{i}/cmd_accel",
                lambda m, i=i: self.got[i].append(
                    (time.monotonic(), m.accel.linear.x, m.accel.angular.z)
                ),
                qos,
            )
            for i in range(FOLLOWERS)
        ]

    def spin(self, seconds: float) -> None:
        t_end = time.monotonic() + seconds
        while time.monotonic() < t_end:
            rclpy.spin_once(self.node, timeout_sec=0.02)

    def moving_after(self, i: int, t: float) -> list[tuple[float, float, float]]:
        return [c for c in self.got[i] if c[0] > t and (c[1] != 0.0 or c[2] != 0.0)]


@pytest.fixture
def trial(tmp_path):
    """Simulator (real time), navigator and two timer-mode followers on world seed 0."""
    world = {"n_followers": FOLLOWERS, "slot_angles_deg": SLOTS}
    procs = {
        "navigator": start(tmp_path, "navigator", "/navigator", {**world, "use_sim_time": True}),
        "sim_world": start(
            tmp_path,
            "sim_world",
            "/sim_world",
            {**world, "mode": "realtime", "min_scan_subscribers": 1},
        ),
    }
    for i in range(FOLLOWERS):
        name = f"/robot_{i}/follower_controller"
        values = {"robot_index": i, "slot_angles_deg": SLOTS, "use_sim_time": True}
        values["controller"] = "stream-controller"
        procs[f"robot_{i}"] = start(
            tmp_path, "follower_controller", name, values, "-r", f"__ns:=/robot_{i}"
        )
    rclpy.init()
    probe = Commands()
    try:
        t0 = time.monotonic()
        while not all(probe.moving_after(i, 0.0) for i in range(FOLLOWERS)):
            assert time.monotonic() - t0 < 90, "the trial did not start"
            probe.spin(0.2)
        yield procs, probe
    finally:
        probe.node.destroy_node()
        rclpy.try_shutdown()
        for p in procs.values():
            if p.poll() is None:
                p.send_signal(signal.SIGCONT)
                p.send_signal(signal.SIGINT)
        for p in procs.values():
            p.wait(timeout=30)


def test_followers_stop_when_the_simulator_dies(trial):
    procs, probe = trial
    probe.spin(2.0)
    procs["sim_world"].send_signal(signal.SIGKILL)
    t_kill = time.monotonic()
    probe.spin(3.0)
    for i in range(FOLLOWERS):
        late = [c for c in probe.got[i] if c[0] > t_kill + 0.7]
        assert len(late) >= 15, len(late)  # still at ~10 Hz ...
        assert not probe.moving_after(i, t_kill + 0.7)  # ... and zero 0.7 s after the kill
        assert procs[f"robot_{i}"].poll() is None


def test_a_follower_frozen_for_2_s_comes_back_and_the_other_goes_on(trial):
    procs, probe = trial
    probe.spin(1.0)
    procs["robot_1"].send_signal(signal.SIGSTOP)
    t_stop = time.monotonic()
    probe.spin(2.0)
    procs["robot_1"].send_signal(signal.SIGCONT)
    t_cont = time.monotonic()
    probe.spin(3.0)
    frozen = [c for c in probe.got[1] if t_stop + 0.2 < c[0] < t_cont]
    assert not frozen  # a stopped process publishes nothing ...
    assert probe.moving_after(1, t_cont + 1.0)  # ... and drives again within 1 s of SIGCONT
    other = [c for c in probe.got[0] if t_stop < c[0] < t_cont]
    assert len(other) >= 15 and probe.moving_after(0, t_stop)  # the other kept driving
    assert all(p.poll() is None for p in procs.values())
