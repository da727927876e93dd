"""The nodes' console scripts (``ros2 run formation_control <node>``).

Each takes SIGINT and SIGTERM as a stop request before it imports its node's module (numpy,
numba, onnxruntime, rclpy: seconds on a cold start), so that Ctrl-C while a node starts ends
it as quietly as Ctrl-C later. Left before it: Python's own start-up and the script wrapper
(colcon's setuptools wrapper imports importlib.metadata first, ~0.1 s).
``python -m formation_control.nodes.entry <node> --ros-args ...`` does the same.
"""

from __future__ import annotations

import importlib
import sys

from formation_control.nodes.stop import STOP

MODULES = {
    "sim_world": "sim_world_node",
    "navigator": "navigator_node",
    "follower_controller": "follower_controller_node",
    "trial_recorder": "trial_recorder_node",
}


def run(node: str) -> None:
    STOP.install()
    importlib.import_module(f"formation_control.nodes.{MODULES[node]}").main()


def sim_world() -> None:
    run("sim_world")


def navigator() -> None:
    run("navigator")


def follower_controller() -> None:
    run("follower_controller")


def trial_recorder() -> None:
    run("trial_recorder")


if __name__ == "__main__":
    if len(sys.argv) < 2 or sys.argv[1] not in MODULES:
        raise SystemExit(f"usage: python -m formation_control.nodes.entry {{{','.join(MODULES)}}}")
    run(sys.argv.pop(1))
