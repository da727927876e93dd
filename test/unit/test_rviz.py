"""rviz/formation.rviz is its generator's output and names only what the suite has: each topic
exists in the trial with the message type its display reads, each frame is one the simulator
broadcasts (test_ros_trial checks the broadcast against the same list)."""

from pathlib import Path

import pytest
import yaml

pytest.importorskip("rclpy")

from formation_control.nodes.trial_recorder_node import trial_topics  # noqa: E402
from formation_control.rviz_config import frames as frames_broadcast  # noqa: E402
from formation_control.rviz_config import render  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
DISPLAY_TYPE = {  # RViz display class -> the message type it reads
    "rviz_default_plugins/LaserScan": "LaserScan",
    "rviz_default_plugins/Odometry": "Odometry",
    "rviz_default_plugins/MarkerArray": "MarkerArray",
    "rviz_default_plugins/PointCloud2": "PointCloud2",
}


def displays(items: list) -> list[dict]:
    out = []
    for d in items:
        out += displays(d["Displays"]) if d["Class"] == "rviz_common/Group" else [d]
    return out


def tree_frames(tree: dict) -> set[str]:
    return set(tree) | {f for sub in tree.values() for f in tree_frames(sub or {})}


def test_shipped_config_is_the_generators_output():
    assert (ROOT / "rviz/formation.rviz").read_text() == render(4)


def test_every_topic_and_frame_exists_in_the_suite():
    cfg = yaml.safe_load((ROOT / "rviz/formation.rviz").read_text())
    types = {name: cls.__name__ for name, cls, _ in trial_topics(4)}
    shown = displays(cfg["Visualization Manager"]["Displays"])
    named = [d for d in shown if "Topic" in d]
    assert len(named) == 3 + 4 * 4  # markers, contacts, navigator; scan, odom, cylinders, relative
    for d in named:
        topic = d["Topic"]["Value"]
        assert topic in types, f"{d['Name']}: {topic} is no topic of the trial"
        assert types[topic] == DISPLAY_TYPE[d["Class"]], f"{topic} is a {types[topic]}"
    frames = set(frames_broadcast(4))
    tf = next(d for d in shown if d["Class"] == "rviz_default_plugins/TF")
    assert tree_frames(tf["Tree"]) == frames
    assert set(tf["Frames"]) - {"All Enabled"} == frames
    views = cfg["Visualization Manager"]
    assert {views["Global Options"]["Fixed Frame"], views["Views"]["Current"]["Target Frame"]} <= (
        frames
    )
