"""Canonical encounters (issue 12): the shipped stream policy and the stream controller pass
every scripted scene with clearance to spare and are back on their slots afterwards."""

import pytest

from formation_control.encounters import MIN_CLEARANCE_M, SCENES, SLOT_TOLERANCE_M, run_encounters
from formation_control.methods import controller_factory
from sim_world.params import WorldParams


@pytest.mark.parametrize("method", ["ddpg-stream", "stream-controller"])
@pytest.mark.parametrize("scene", SCENES, ids=[s.name for s in SCENES])
def test_scene_passed(method, scene):
    result = run_encounters(WorldParams(), [method], controller_factory, scenes=(scene,))[
        scene.name
    ][method]
    assert result["clearance_min_m"] >= MIN_CLEARANCE_M, result
    assert result["final_error_m"] <= SLOT_TOLERANCE_M, result


def test_scenes_are_encounters():
    """Each obstacle scene is one: without avoidance the follower touches or scrapes (the gap
    scene excepted: going straight through is right there)."""
    base = WorldParams()
    for scene in SCENES:
        result = run_encounters(base, ["tracking"], controller_factory, scenes=(scene,))[
            scene.name
        ]["tracking"]
        if scene.name == "gap":
            assert result["passed"], result
        else:
            assert result["clearance_min_m"] < MIN_CLEARANCE_M, (scene.name, result)
