"""A stand-in for the simulator around one follower_controller: feeds it scan, odom, relative
measurements and the navigator broadcast, and collects its commands. Used by the node tests
and ``bench/bench_nodes.py``; also handy to check a controller on a robot's bench."""

from __future__ import annotations

import math
import time

import numpy as np
import rclpy
from geometry_msgs.msg import AccelStamped
from nav_msgs.msg import Odometry
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import LaserScan, PointCloud2

from formation_control.nodes.conversions import (
    ranges_to_scan,
    stamp,
    stamp_ns,
    state_to_odometry,
    to_cloud,
)
from formation_control.nodes.runner import RELIABLE, make_executor
from formation_control.wire import bearings, relative
from sim_world.beams import BeamGeometry
from sim_world.params import WorldParams

INPUT_ORDER = ("odom", "relative", "bearings", "scan")  # the scan last: scan -> cmd latency


class ControllerProbe:
    """Talks to the controller in namespace ``ns``: robot 0, navigator 5 m ahead, slot beyond
    it."""

    def __init__(self, ns: str = "/robot_0") -> None:
        self.node = rclpy.create_node("controller_probe")
        # its own EventsExecutor, as the controller's: on 2 cores the probe's executor work
        # competes with the controller it measures
        self.executor = make_executor("events")
        self.executor.add_node(self.node)
        n = self.node
        self.ns = ns
        self.pubs = {
            "scan": n.create_publisher(LaserScan, f"{ns}/scan", qos_profile_sensor_data),
            "odom": n.create_publisher(Odometry, f"{ns}/odom", RELIABLE),
            "relative": n.create_publisher(PointCloud2, f"{ns}/relative_agents", RELIABLE),
            "bearings": n.create_publisher(PointCloud2, "/navigator/bearings", RELIABLE),
        }
        self.commands: list[tuple[float, AccelStamped]] = []  # (perf_counter at receipt, message)
        self.sent_s: dict[
            int, float
        ] = {}  # input stamp [ns] -> perf_counter when its scan was published
        self.sub = n.create_subscription(
            AccelStamped,
            f"{ns}/cmd_accel",
            lambda m: self.commands.append((time.perf_counter(), m)),
            RELIABLE,
        )
        self.geom = BeamGeometry.from_params(WorldParams())  # the simulator's lidar
        self.frame = f"{ns.strip('/')}/base_link"
        self.scan_m = np.full(self.geom.n_beams, np.inf)

    def wait_matched(self, timeout_s: float = 30.0) -> None:
        t0 = time.monotonic()
        while not (
            all(p.get_subscription_count() > 0 for p in self.pubs.values())
            and self.sub.get_publisher_count() > 0
        ):
            if time.monotonic() - t0 > timeout_s:
                raise TimeoutError("controller node not discovered")
            self.executor.spin_once(timeout_sec=0.05)

    def publish(self, skip: str | None = None) -> None:
        """One set of inputs, all stamped with the node clock's now."""
        t_ns = self.node.get_clock().now().nanoseconds
        t = t_ns * 1e-9
        msgs = {
            "odom": state_to_odometry(np.zeros(5), t, "odom", self.frame),
            "relative": to_cloud(
                relative.encode(np.array([0]), np.array([5.0]), np.array([0.0])),
                stamp(t),
                self.frame,
            ),
            "bearings": to_cloud(
                bearings.encode(np.array([1]), np.array([math.pi])), stamp(t), "map"
            ),
            "scan": ranges_to_scan(self.scan_m, self.geom, t, self.frame, 0.1),
        }
        for name in INPUT_ORDER:
            if name != skip:
                if name == "scan":
                    self.sent_s[stamp_ns(msgs["scan"].header.stamp)] = time.perf_counter()
                self.pubs[name].publish(msgs[name])

    def run(
        self, seconds: float, rate_hz: float = 10.0, skip: str | None = None
    ) -> list[AccelStamped]:
        """Publish at ``rate_hz`` for ``seconds``; return the commands received meanwhile."""
        start = len(self.commands)
        t_end = time.monotonic() + seconds
        next_pub = 0.0
        while (now := time.monotonic()) < t_end:
            if now >= next_pub:
                self.publish(skip)
                next_pub = now + 1.0 / rate_hz
            # block until a command arrives or the next publish is due: a polling loop would take
            # a core from the controller on a 2-core machine and inflate the latency it measures
            self.executor.spin_once(timeout_sec=max(min(next_pub, t_end) - time.monotonic(), 0.0))
        return [m for _, m in self.commands[start:]]

    def latencies_s(self) -> np.ndarray:
        """Scan publish -> matching command receipt, for every computed command."""
        out = []
        for t_rx, m in self.commands:
            key = stamp_ns(m.header.stamp)
            if m.header.frame_id and key in self.sent_s:
                out.append(t_rx - self.sent_s[key])
        return np.array(out)

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
