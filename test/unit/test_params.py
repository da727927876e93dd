from pathlib import Path

import pytest
import yaml

from formation_control.nodes.params import (
    ControllerNodeParams,
    NavigatorNodeParams,
    RecorderNodeParams,
    SimNodeParams,
)
from sim_world.params import WorldParams, field_names, from_mapping, param_specs

ROOT = Path(__file__).resolve().parents[2]
PARAMS_DIR = ROOT / "params"


KEYS = {  # else the node's name
    "world": "/**",
    "follower_controller": "/**/follower_controller",
    "turtlebot3": "/**/follower_controller",
}
NODE_PARAMS = {
    "sim_world": SimNodeParams,
    "follower_controller": ControllerNodeParams,
    "navigator": NavigatorNodeParams,
    "trial_recorder": RecorderNodeParams,
}
WORLD = field_names(WorldParams)
ROBOT_FILES = {"turtlebot3": ControllerNodeParams}  # example files for real robots


def yaml_section(name):
    """A file's ros__parameters: world.yaml's reach every node (/**), the controller's every
    namespace (/**/follower_controller)."""
    doc = yaml.safe_load((PARAMS_DIR / f"{name}.yaml").read_text())
    return doc[KEYS.get(name, name)]["ros__parameters"]


def test_yaml_keys_match_dataclasses():
    """world.yaml holds the world; each node's file only what is its own, so that every value
    the ROS trial uses has one place (the node files name no world key)."""
    assert set(yaml_section("world")) == WORLD
    for name, cls in NODE_PARAMS.items():
        assert set(yaml_section(name)) == field_names(cls) - WORLD, name
    files = sorted(p.stem for p in PARAMS_DIR.glob("*.yaml"))
    assert files == sorted(["world", *NODE_PARAMS, *ROBOT_FILES])


@pytest.mark.parametrize("name", ROBOT_FILES)
def test_robot_files_set_valid_values_of_the_node_only(name):
    cls = ROBOT_FILES[name]
    section = yaml_section(name)
    assert set(section) <= field_names(cls) - WORLD, name
    for key, value in section.items():  # in range, and the node's own checks pass
        s = param_specs(cls)[key][1]
        assert not isinstance(value, (int, float)) or s.allows(value), key
    from_mapping(cls, section)


def test_yaml_values_are_the_defaults():
    assert from_mapping(WorldParams, yaml_section("world")) == WorldParams()
    defaults = {k: v for k, v in yaml_section("world").items()}
    for name, cls in NODE_PARAMS.items():
        shared = {k: defaults[k] for k in field_names(cls) & WORLD}
        assert from_mapping(cls, {**yaml_section(name), **shared}) == cls(), name


def test_every_parameter_has_a_description_and_a_sane_range():
    """Every parameter the nodes declare or the trainer takes: a description of its own (not
    its name) and, for numbers, a range that holds its default."""
    from formation_control.avoidance.params import AvoidanceParams
    from formation_control.controllers.stream import StreamControllerParams
    from formation_control.controllers.tracking import TrackingParams
    from formation_control.training.config import DDPGConfig, EnvParams

    classes = [
        WorldParams,
        *NODE_PARAMS.values(),
        AvoidanceParams,
        StreamControllerParams,
        TrackingParams,
        DDPGConfig,
        EnvParams,
    ]
    seen = 0
    for cls in classes:
        for name, (default, s) in param_specs(cls).items():
            seen += 1
            assert len(s.description) > 10 and s.description != name, (cls.__name__, name)
            if isinstance(default, (int, float)) and not isinstance(default, bool):
                assert s.min is not None and s.max is not None, (cls.__name__, name)
                assert s.min <= default <= s.max, (cls.__name__, name)
    assert seen > 100


def test_unknown_key_is_rejected_with_its_name():
    with pytest.raises(ValueError, match="unknown parameter.*lidar_beams"):
        from_mapping(WorldParams, {"lidar_beams": 3})


def test_out_of_range_is_rejected():
    with pytest.raises(ValueError, match="v_max_mps"):
        WorldParams(v_max_mps=-1.0)


def test_slot_count_must_match_followers():
    with pytest.raises(ValueError, match="slot_angles_deg"):
        WorldParams(n_followers=3)
    assert len(WorldParams(n_followers=3, slot_angles_deg=()).slot_angles_rad) == 3


def test_controller_needs_a_slot_for_its_robot_index():
    with pytest.raises(ValueError, match="robot_index 4 has no entry in slot_angles_deg"):
        ControllerNodeParams(robot_index=4)
    assert (
        ControllerNodeParams(robot_index=2, slot_angles_deg=(0.0, 120.0, 240.0)).slot_angles_deg[2]
        == 240.0
    )


def test_docs_list_every_parameter():
    """docs/INTERFACES.md and docs/TRAINING.md carry the tables docs/make_parameter_tables.py
    generates today."""
    import importlib.util

    spec = importlib.util.spec_from_file_location(
        "tables", ROOT / "docs" / "make_parameter_tables.py"
    )
    tables = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tables)
    for name, make in tables.TABLES.items():
        assert make() in (ROOT / "docs" / name).read_text(), (
            f"{name}: run python docs/make_parameter_tables.py"
        )


def test_world_keys_a_node_declares_have_the_worlds_default_and_range():
    world = param_specs(WorldParams)
    for cls in NODE_PARAMS.values():
        for name, (default, s) in param_specs(cls).items():
            if name in world:
                w_default, w = world[name]
                assert (default, s.min, s.max) == (w_default, w.min, w.max), (cls.__name__, name)
