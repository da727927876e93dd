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


def yaml_section(name):
    """The node's ros__parameters; the controller's key matches every namespace (/**/name)."""
    doc = yaml.safe_load((PARAMS_DIR / f"{name}.yaml").read_text())
    return doc["/**/" + name if name == "follower_controller" else name]["ros__parameters"]


def test_yaml_keys_match_dataclasses():
    assert set(yaml_section("sim_world")) == field_names(WorldParams, SimNodeParams)
    assert set(yaml_section("follower_controller")) == field_names(ControllerNodeParams)
    assert set(yaml_section("navigator")) == field_names(NavigatorNodeParams)
    assert set(yaml_section("trial_recorder")) == field_names(RecorderNodeParams)


def test_yaml_values_are_the_defaults():
    world = {k: v for k, v in yaml_section("sim_world").items() if k in field_names(WorldParams)}
    assert from_mapping(WorldParams, world) == WorldParams()
    sim = {k: v for k, v in yaml_section("sim_world").items() if k in field_names(SimNodeParams)}
    assert from_mapping(SimNodeParams, sim) == SimNodeParams()
    assert (
        from_mapping(ControllerNodeParams, yaml_section("follower_controller"))
        == ControllerNodeParams()
    )
    assert from_mapping(NavigatorNodeParams, yaml_section("navigator")) == NavigatorNodeParams()
    assert from_mapping(RecorderNodeParams, yaml_section("trial_recorder")) == RecorderNodeParams()


def test_every_parameter_has_a_description():
    for name, (_, s) in param_specs(WorldParams).items():
        assert s.description, name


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
