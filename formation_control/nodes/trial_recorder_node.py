"""``trial_recorder``: records a trial's topics to a rosbag2 bag (MCAP) with ``rosbags``.

Messages are written as received: raw subscriptions hand over the CDR bytes, which go into the
bag untouched (never deserialised and serialised again), stamped with the receive time in the
node clock. Every ``flush_every_s`` the pending MCAP chunk is closed and the file flushed, so
a killed recorder loses at most that much (``formation-control bag-repair`` closes its bag).
The bag is closed on SIGINT/SIGTERM and at shutdown; the count received and written is logged and
stored beside the bag (``counts.json``) so a test can check nothing was lost. Once every
subscription has matched a publisher it says so on ``/trial_recorder/ready`` (std_msgs/Bool,
transient local), so that a lockstep simulator can wait and the bag misses no step.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import AccelStamped, PoseStamped, Twist
from nav_msgs.msg import Odometry
from rclpy.clock import Clock as RosClock
from rclpy.clock import ClockType
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import LaserScan, PointCloud2
from std_msgs.msg import Bool
from visualization_msgs.msg import MarkerArray

from formation_control.bag_repair import flush
from formation_control.nodes.params import RecorderNodeParams
from formation_control.nodes.ros_params import declare, refuse_unknown_overrides
from formation_control.nodes.runner import LATCHED, make_executor, run_node
from formation_control.nodes.tf import TF_QOS, TF_STATIC_QOS, tf_message_type

RELIABLE = QoSProfile(depth=200, reliability=ReliabilityPolicy.RELIABLE)


# Recorded but not waited for: a user's goal may never come; TF is for display only.
OPTIONAL_TOPICS = ("/navigator/goal", "/tf", "/tf_static")


def trial_topics(n_followers: int) -> list[tuple[str, type, QoSProfile]]:
    """Every topic of the trial (docs/INTERFACES.md), with the QoS it is subscribed with."""
    topics = [
        ("/clock", Clock, RELIABLE),
        ("/navigator/odom", Odometry, RELIABLE),
        ("/navigator/bearings", PointCloud2, RELIABLE),
        ("/navigator/antenna", PointCloud2, RELIABLE),
        ("/navigator/goal", PoseStamped, RELIABLE),
        ("/world/contacts", PointCloud2, RELIABLE),
        ("/world/markers", MarkerArray, RELIABLE),
        ("/sim_world/published", DiagnosticArray, RELIABLE),
    ]
    for i in range(n_followers):
        topics += [
            (f"/robot_{i}/scan", LaserScan, RELIABLE),  # the simulator's scans are reliable
            (f"/robot_{i}/odom", Odometry, RELIABLE),
            (f"/robot_{i}/cmd_accel", AccelStamped, RELIABLE),
            (f"/robot_{i}/cmd_vel", Twist, RELIABLE),
            (f"/robot_{i}/relative_agents", PointCloud2, RELIABLE),
            (f"/robot_{i}/cylinders", MarkerArray, RELIABLE),
        ]
    tf = tf_message_type()
    if tf is not None:  # recorded where tf2_msgs is installed
        topics += [("/tf", tf, TF_QOS), ("/tf_static", tf, TF_STATIC_QOS)]
    return topics


def default_bag_path() -> Path:
    """``trial_YYYY_MM_DD-HH_MM_SS`` in the working directory, as ``ros2 bag record`` names
    its bags."""
    return Path(time.strftime("trial_%Y_%m_%d-%H_%M_%S"))


def ros_type_name(cls: type) -> str:
    module = cls.__module__.split(".")[0]
    return f"{module}/msg/{cls.__name__}"


class TrialRecorder(Node):
    def __init__(self) -> None:
        super().__init__("trial_recorder")
        self.p = declare(self, RecorderNodeParams)
        refuse_unknown_overrides(self)
        path = Path(self.p.bag_path) if self.p.bag_path else default_bag_path()
        if path.exists():
            raise ValueError(f"bag path {path} already exists")
        typestore = get_typestore(Stores.ROS2_JAZZY)
        self.writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
        self.writer.open()
        self.path = path
        self.received = self.written = 0
        self.closed = False
        self.required = []  # the subscriptions the trial must match before it starts
        for topic, cls, qos in trial_topics(self.p.n_followers):
            conn = self.writer.add_connection(topic, ros_type_name(cls), typestore=typestore)
            sub = self.create_subscription(
                cls, topic, lambda data, c=conn: self.on_msg(c, data), qos, raw=True
            )
            if topic not in OPTIONAL_TOPICS:
                self.required.append(sub)
        self.pub_ready = self.create_publisher(Bool, "/trial_recorder/ready", LATCHED)
        # wall clock: with use_sim_time, sim time stands still until the simulator starts
        self.ready_timer = self.create_timer(
            0.05, self.check_ready, clock=RosClock(clock_type=ClockType.STEADY_TIME)
        )
        self.flush_timer = self.create_timer(
            self.p.flush_every_s,
            lambda: flush(self.writer),
            clock=RosClock(clock_type=ClockType.STEADY_TIME),
        )
        self.get_logger().info(f"recording to {path}")

    def check_ready(self) -> None:
        if all(sub.get_publisher_count() > 0 for sub in self.required):
            self.pub_ready.publish(Bool(data=True))
            self.ready_timer.cancel()
            self.get_logger().info("every trial topic matched")

    def on_msg(self, conn, data: bytes) -> None:
        self.received += 1
        if self.closed:
            return
        self.writer.write(conn, self.get_clock().now().nanoseconds, data)
        self.written += 1

    def close(self) -> None:
        if self.closed:
            return
        self.closed = True
        self.flush_timer.cancel()
        self.writer.close()
        (self.path / "counts.json").write_text(
            json.dumps({"received": self.received, "written": self.written})
        )
        self.get_logger().info(
            f"closed {self.path}: {self.written} of {self.received} messages written"
        )


def main(args: list[str] | None = None) -> None:
    run_node(
        TrialRecorder,
        "trial_recorder",
        args,
        before_destroy=TrialRecorder.close,
        executor_of=lambda node: make_executor(node.p.executor),
    )


if __name__ == "__main__":
    main()
