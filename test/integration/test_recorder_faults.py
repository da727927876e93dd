"""The trial_recorder under faults: SIGKILL mid-recording loses at most the last flush period
(bag-repair closes the bag), and two SIGINTs 2 ms apart never truncate it."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")

from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from rosbags.highlevel import AnyReader  # noqa: E402
from rosbags.typesys import Stores, get_typestore  # noqa: E402
from sensor_msgs.msg import PointCloud2  # noqa: E402

from formation_control.nodes.conversions import stamp, to_cloud  # noqa: E402
from formation_control.wire import contacts  # noqa: E402

BIN = Path(sys.executable).parent
RATE_HZ = 50.0


def record(bag: Path, seconds: float, stop) -> tuple[list[float], int, str]:
    """Start a recorder, publish /world/contacts at 50 Hz for ``seconds``, wait 0.3 s (the
    last ones arrive), then ``stop(proc)``: the wall times of the messages published, the
    recorder's exit code and output."""
    proc = subprocess.Popen(
        [
            str(BIN / "trial_recorder"),
            "--ros-args",
            "-p",
            "n_followers:=1",
            "-p",
            f"bag_path:={bag}",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    rclpy.init()
    node = rclpy.create_node("contacts_source")
    pub = node.create_publisher(
        PointCloud2,
        "/world/contacts",
        QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE),
    )
    sent = []
    try:
        t0 = time.monotonic()
        while pub.get_subscription_count() == 0:
            assert time.monotonic() - t0 < 30, "recorder not discovered"
            rclpy.spin_once(node, timeout_sec=0.05)
        t_end = time.monotonic() + seconds
        while time.monotonic() < t_end:
            rows = contacts.encode(np.zeros((1, 2)), np.array([len(sent) % 4], np.uint8))
            pub.publish(to_cloud(rows, stamp(0.02 * len(sent)), "map"))
            sent.append(time.monotonic())
            rclpy.spin_once(node, timeout_sec=1.0 / RATE_HZ)
        time.sleep(0.3)
        stop(proc)
        out, _ = proc.communicate(timeout=30)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return sent, proc.returncode, out


def contacts_in(bag: Path) -> int:
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        conns = [c for c in reader.connections if c.topic == "/world/contacts"]
        return sum(1 for _ in reader.messages(connections=conns))


def test_sigkill_loses_at_most_the_last_second_and_bag_repair_closes_the_bag(tmp_path):
    bag = tmp_path / "bag"
    sent, code, _ = record(bag, 4.0, lambda p: p.send_signal(signal.SIGKILL))
    t_kill = sent[-1] + 0.3
    assert code == -signal.SIGKILL
    report = subprocess.run(
        [str(BIN / "formation-control"), "bag-report", str(bag)], capture_output=True, text=True
    )
    assert report.returncode == 2 and "bag-repair" in report.stderr, report.stderr
    repair = subprocess.run(
        [str(BIN / "formation-control"), "bag-repair", str(bag)], capture_output=True, text=True
    )
    assert repair.returncode == 0, repair.stderr
    recovered = contacts_in(bag)
    assert recovered >= sum(t < t_kill - 1.0 for t in sent), (recovered, len(sent))
    assert recovered <= len(sent)


def two_sigints(proc):
    proc.send_signal(signal.SIGINT)
    time.sleep(0.002)
    proc.send_signal(signal.SIGINT)


@pytest.mark.parametrize(
    "stop",
    [two_sigints, lambda proc: proc.send_signal(signal.SIGTERM)],
    ids=["2xSIGINT", "SIGTERM"],
)
def test_a_stopped_recorder_leaves_a_closed_bag_with_every_message(tmp_path, stop):
    bag = tmp_path / "bag"
    sent, code, out = record(bag, 2.0, stop)
    assert code == 0 and "Traceback" not in out, out
    counts = json.loads((bag / "counts.json").read_text())
    assert counts["written"] == counts["received"] == contacts_in(bag) == len(sent)
