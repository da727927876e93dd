"""``<node> --help`` describes the node and its parameters and starts nothing."""

from __future__ import annotations

import subprocess
import sys

import pytest

from formation_control.nodes.entry import MODULES, PARAMS, node_help, wants_help
from formation_control.nodes.params import ControllerNodeParams
from sim_world.params import field_names, param_specs


def test_help_only_before_ros_args() -> None:
    assert wants_help(["--help"])
    assert wants_help(["-h", "--ros-args", "-p", "a:=1"])
    assert not wants_help([])
    assert not wants_help(["--ros-args", "-r", "__node:=--help"])


@pytest.mark.parametrize("node", sorted(MODULES))
def test_help_lists_every_declared_parameter(node: str) -> None:
    text = node_help(node)
    assert text.startswith(f"usage: ros2 run formation_control {node}")
    names = field_names(*(getattr(__import__(m, fromlist=[c]), c) for m, c in PARAMS[node]))
    for name in names:
        assert f"\n  {name} = " in text


def test_help_gives_defaults_and_ranges() -> None:
    text = node_help("follower_controller")
    default, s = param_specs(ControllerNodeParams)["formation_radius_m"]
    assert f"formation_radius_m = {default!r} [{s.min:g}, {s.max:g}]: {s.description}" in text


def test_help_exits_without_starting_the_node() -> None:
    out = subprocess.run(
        [sys.executable, "-m", "formation_control.nodes.entry", "follower_controller", "--help"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert out.returncode == 0, out.stderr
    assert "parameters (default [range]" in out.stdout


def test_help_imports_no_ros() -> None:
    code = (
        "import sys; sys.argv = ['follower_controller', '--help']\n"
        "from formation_control.nodes import entry\n"
        "try:\n    entry.run('follower_controller')\nexcept SystemExit:\n    pass\n"
        "print('rclpy' in sys.modules, 'onnxruntime' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().splitlines()[-1] == "False False"
