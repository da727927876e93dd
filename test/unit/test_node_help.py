"""``<node> --help`` describes the node and its parameters and starts nothing."""

from __future__ import annotations

import ast
import importlib.util
import subprocess
import sys
from pathlib import Path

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


@pytest.mark.parametrize("node", sorted(MODULES))
def test_help_names_the_classes_the_node_declares(node: str) -> None:
    """PARAMS (what --help lists) against the node's own ``declare(self, Class)`` calls."""
    spec = importlib.util.find_spec(f"formation_control.nodes.{MODULES[node]}")
    tree = ast.parse(Path(spec.origin).read_text())
    declared = {
        call.args[1].id
        for call in ast.walk(tree)
        if isinstance(call, ast.Call)
        and getattr(call.func, "id", None) == "declare"
        and isinstance(call.args[1], ast.Name)
    }
    assert declared == {name for _, name in PARAMS[node]}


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
