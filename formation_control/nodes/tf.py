"""TF broadcasting without the tf2 Python packages (no wheels): TFMessage on ``/tf`` and, with
transient-local durability as tf2_ros's StaticTransformBroadcaster, on ``/tf_static``.

``tf2_msgs`` is the one message package here that no wheel carries: interfaces/install.sh
builds it into the venv (a ROS install has its own). Without it the node says so once and
broadcasts nothing; TF is for display, no node of the suite reads it.
"""

from __future__ import annotations

from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

TF_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)  # tf2_ros's
TF_STATIC_QOS = QoSProfile(
    depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)


def tf_message_type() -> type | None:
    """tf2_msgs/msg/TFMessage, or None where tf2_msgs is not installed."""
    try:
        from tf2_msgs.msg import TFMessage
    except ImportError:
        return None
    return TFMessage


class TFBroadcaster:
    def __init__(self, node: Node) -> None:
        self.message = tf_message_type()
        if self.message is None:
            node.get_logger().warning(
                "tf2_msgs is not installed: no TF is broadcast (bash interfaces/install.sh VENV)"
            )
            return
        self.pub = node.create_publisher(self.message, "/tf", TF_QOS)
        self.pub_static = node.create_publisher(self.message, "/tf_static", TF_STATIC_QOS)

    def send(self, transforms: list) -> None:
        if self.message is not None:
            self.pub.publish(self.message(transforms=transforms))

    def send_static(self, transforms: list) -> None:
        """All static transforms at once: a late subscriber gets the last message only."""
        if self.message is not None:
            self.pub_static.publish(self.message(transforms=transforms))
