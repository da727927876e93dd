"""launch/formation.launch.py without a ROS install: the launch packages are replaced by
recording stand-ins, so the file's own logic (nodes, namespaces, parameter files) is checked."""

from __future__ import annotations

import importlib.util
import sys
import types
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[2]


class Recorded:
    def __init__(self, *args, **kwargs) -> None:
        self.args, self.kwargs = args, kwargs


class Argument:
    def __init__(self, name: str) -> None:
        self.name = name

    def perform(self, context: dict) -> str:
        return context[self.name]


@pytest.fixture
def launch_module(monkeypatch):
    stubs = {
        "launch": {"LaunchDescription": Recorded},
        "launch.actions": {"DeclareLaunchArgument": Recorded, "OpaqueFunction": Recorded},
        "launch.substitutions": {"LaunchConfiguration": Argument},
        "launch_ros": {},
        "launch_ros.actions": {"Node": Recorded},
        "ament_index_python": {},
        "ament_index_python.packages": {"get_package_share_directory": lambda package: str(ROOT)},
    }
    for name, attrs in stubs.items():
        monkeypatch.setitem(sys.modules, name, types.SimpleNamespace(**attrs))
    spec = importlib.util.spec_from_file_location(
        "formation_launch", ROOT / "launch" / "formation.launch.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_launch_starts_one_controller_per_follower_with_the_params_files(launch_module):
    description = launch_module.generate_launch_description()
    declared = {
        a.args[0]: a.kwargs["default_value"]
        for a in description.args[0]
        if a.kwargs.get("default_value")
    }
    assert declared == {"followers": "4", "seed": "0", "steps": "0", "controller": "ddpg-stream"}
    nodes = launch_module.nodes(
        {"followers": "3", "seed": "5", "steps": "100", "controller": "stream-controller"}
    )
    executables = [n.kwargs["executable"] for n in nodes]
    assert executables == ["sim_world", "navigator"] + ["follower_controller"] * 3
    setup = (ROOT / "setup.py").read_text()
    assert all(f"{exe} =" in setup or f"{exe}=" in setup for exe in set(executables))
    for i, node in enumerate(nodes[2:]):
        assert node.kwargs["namespace"] == f"robot_{i}"
        world_file, params_file, overrides = node.kwargs["parameters"]
        assert Path(world_file) == ROOT / "params" / "world.yaml"
        assert Path(params_file) == ROOT / "params" / "follower_controller.yaml"
        assert "/**/follower_controller" in yaml.safe_load(Path(params_file).read_text())
        assert overrides["robot_index"] == i and overrides["controller"] == "stream-controller"
        assert overrides["slot_angles_deg"] == pytest.approx([0.0, 120.0, 240.0])
    for node in nodes[:2]:
        world_file, params_file, overrides = node.kwargs["parameters"]
        assert Path(world_file) == ROOT / "params" / "world.yaml"
        assert node.kwargs["name"] in yaml.safe_load(Path(params_file).read_text())
        assert overrides["n_followers"] == 3 and overrides["world_seed"] == 5
