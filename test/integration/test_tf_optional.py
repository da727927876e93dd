"""TF needs tf2_msgs, which no wheel carries: without it the nodes still run, the recorder
leaves /tf out and the simulator's broadcaster sends nothing."""

import subprocess
import sys

import pytest

pytest.importorskip("rclpy")

CODE = """
import sys
sys.modules["tf2_msgs"] = None
import rclpy
from formation_control.nodes.tf import TFBroadcaster, tf_message_type
from formation_control.nodes.trial_recorder_node import trial_topics
assert tf_message_type() is None
assert not {"/tf", "/tf_static"} & {t for t, _, _ in trial_topics(2)}
rclpy.init()
node = rclpy.create_node("tf_probe")
tf = TFBroadcaster(node)
tf.send([])
tf.send_static([])
assert not [n for n, _ in node.get_topic_names_and_types() if n.startswith("/tf")]
node.destroy_node()
rclpy.shutdown()
"""


def test_without_tf2_msgs_nothing_is_broadcast_and_nothing_breaks():
    out = subprocess.run([sys.executable, "-c", CODE], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert "tf2_msgs is not installed: no TF is broadcast" in out.stderr
