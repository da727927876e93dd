"""The four shipped policies load through ONNX Runtime, fit the code's observation layout, and
were trained by one recipe (only the avoidance cost differs); so were the other seeds."""

import json
from pathlib import Path

import numpy as np
import pytest

from formation_control.avoidance.costs import COSTS
from formation_control.avoidance.observation import OBS_LAYOUT_VERSION, obs_layout, obs_width
from formation_control.policy.models import shipped_model_dir
from formation_control.policy.observer import N_NEIGHBOURS
from formation_control.policy.onnx_policy import OnnxPolicy
from sim_world.params import WorldParams

ROOT = Path(__file__).resolve().parents[2]


MODEL_DIRS = sorted(
    str(d.parent.relative_to(ROOT)) for d in (ROOT / "models").rglob("policy.json")
)


@pytest.mark.parametrize("model", MODEL_DIRS)
def test_every_model_in_the_repository_loads_and_acts(model):
    """Shipped, other seeds and the previous policy alike: what docs/RESULTS.md evaluates (a
    policy.json from before residual policies has no residual_scale, and must still load)."""
    p = WorldParams()
    policy = OnnxPolicy(ROOT / model, p.a_max_mps2, p.beta_max_radps2)
    out = policy(np.zeros((2, policy.width), np.float32))
    assert out.shape == (2, 2) and np.all(np.isfinite(out))


# What shaped the observation of the one model from before policy.json recorded it
# (``models/previous/stream``, commit 591e5f3; read from that commit's dataclasses): it is not a
# residual policy, so only the avoidance's parameters and the navigator velocity filter reach
# its observation. A change to one of these means it no longer sees what it was trained on.
PREVIOUS_TRAINED_WITH = {
    "avoidance": {
        "circle_fit": "lsq",
        "d_risk_m": 0.7,
        "d_stop_m": 0.4,
        "default_radius_m": 0.1,
        "detect_range_m": 0.7,
        "flow_speed": 1.0,
        "gap_beams": 1,
        "max_radius_m": 1.0,
        "min_ray_m": 0.05,
        "same_tolerance_deg": 3.0,
    },
    "nav_velocity_filter": 0.02,
}


@pytest.mark.parametrize("model", MODEL_DIRS)
def test_every_model_was_trained_on_the_observation_this_code_builds(model):
    from formation_control.policy.observer import observation_params
    from formation_control.policy.onnx_policy import with_added_params

    obs = json.loads((ROOT / model / "policy.json").read_text())["observation"]
    ours = observation_params()
    if "params" in obs:
        # what OnnxPolicy refuses otherwise, in one line
        assert with_added_params(obs["params"]) == ours
        return
    assert model == "models/previous/stream" and obs.get("base") is None
    assert ours["avoidance"] == PREVIOUS_TRAINED_WITH["avoidance"]
    assert ours["tracking"]["nav_velocity_filter"] == PREVIOUS_TRAINED_WITH["nav_velocity_filter"]


@pytest.mark.parametrize("cost", COSTS)
def test_shipped_model_matches_the_code(cost):
    model = shipped_model_dir(f"ddpg-{cost}")
    config = json.loads((model / "policy.json").read_text())
    obs = config["observation"]
    assert obs["layout_version"] == OBS_LAYOUT_VERSION
    assert obs["base"] == "stream-controller"  # the robust recipe's residual policy
    assert (
        obs["width"] == obs_width(N_NEIGHBOURS, base=True) and obs["n_neighbours"] == N_NEIGHBOURS
    )
    assert [tuple(b) for b in obs["blocks"]] == obs_layout(N_NEIGHBOURS, base=True)
    assert config["training"]["ddpg"]["env"]["cost"] == cost
    assert config["command"].startswith(f"formation-control train --cost {cost} --seed 0 ")
    p = WorldParams()
    out = OnnxPolicy(model, p.a_max_mps2, p.beta_max_radps2)(
        np.zeros((3, obs["width"]), np.float32)
    )
    assert out.shape == (3, 2) and np.all(np.isfinite(out))
    size = sum(f.stat().st_size for f in model.iterdir() if f.is_file())
    assert size < 5 * 2**20, f"{model} holds {size / 2**20:.1f} MB"
    for name in (
        "log.csv",
        "config.json",
        "checkpoint.pt",
        "actor.onnx",
        "actor.pt",
        "policy.json",
    ):
        assert (model / name).is_file(), name


@pytest.mark.parametrize("cost", COSTS)
def test_the_recorded_command_gives_the_recorded_config(cost):
    """Running a shipped policy's own command today trains with exactly its config."""
    import shlex

    from formation_control.cli import build_parser, train_config

    config = json.loads((shipped_model_dir(f"ddpg-{cost}") / "policy.json").read_text())
    argv = shlex.split(config["command"])[1:]  # without "formation-control"
    cfg = train_config(build_parser().parse_args(argv))
    recorded = config["training"]["ddpg"]
    assert json.loads(json.dumps(cfg.to_dict())) == {
        **ADDED_SINCE,
        **recorded,
        "env": {**ENV_ADDED_SINCE, **recorded["env"]},
    }


# Settings added after the shipped policies were trained, at the defaults that reproduce the
# loop they ran (DDPG, no gain channel, the actor itself validated and selected by its score;
# the other three are TD3's alone, the octaves a gain channel's)
ADDED_SINCE = {
    "algorithm": "ddpg",
    "actor_average": 0.0,
    "selection": "score",
    "privileged_critic": False,
    "gain_channel": "none",
    "gain_octaves": 1.0,
    "gain_one_sided": False,
    "policy_delay": 2,
    "target_noise_std": 0.2,
    "target_noise_clip": 0.5,
}
ENV_ADDED_SINCE = {"clearance_cost": 0.0, "clearance_margin_m": 0.3, "park_fraction": 0.0}


def recipe_of(model) -> dict:
    """The training config without what may differ between runs of one recipe."""
    ddpg = json.loads((model / "policy.json").read_text())["training"]["ddpg"]
    return {**ddpg, "seed": None, "env": {**ddpg["env"], "cost": None}}


def test_every_shipped_policy_and_seed_has_the_same_recipe():
    models = [shipped_model_dir(f"ddpg-{cost}") for cost in COSTS]
    seeds = sorted((models[0].parent / "seeds").glob("*-seed*"))
    assert seeds and {s.name.rsplit("-seed", 1)[0] for s in seeds} <= set(COSTS), seeds
    recipe = recipe_of(models[0])
    for model in models + seeds:
        assert recipe_of(model) == recipe, model
    for model in seeds:
        config = json.loads((model / "policy.json").read_text())
        cost, seed = model.name.rsplit("-seed", 1)
        assert (
            config["training"]["ddpg"]["seed"] == int(seed)
            and config["training"]["ddpg"]["env"]["cost"] == cost
        )
        assert {f.name for f in model.iterdir()} == {  # no checkpoint
            "actor.onnx",
            "actor.pt",
            "policy.json",
            "config.json",
            "log.csv",
        }


@pytest.mark.parametrize(
    "edit, reason",
    [
        (lambda c: c.pop("observation"), "missing key 'observation'"),
        (lambda c: c["observation"].pop("width"), "missing key 'observation.width'"),
        (lambda c: c["action"].update(a_max_mps2="fast"), "'action.a_max_mps2' is 'fast'"),
        (
            lambda c: c["observation"].update(width=36.5),
            "'observation.width' is 36.5, expected an integer",
        ),
        (lambda c: c["action"].update(head="relu"), "action.head 'relu' is not one of"),
        (lambda c: c.update(format="other/2"), "format 'other/2' is not"),
    ],
)
def test_a_malformed_policy_config_is_refused_in_one_line(tmp_path, edit, reason):
    from formation_control.policy.onnx_policy import ModelError, read_policy_config

    config = json.loads((shipped_model_dir("ddpg-stream") / "policy.json").read_text())
    edit(config)
    (tmp_path / "policy.json").write_text(json.dumps(config))
    with pytest.raises(ModelError, match=reason.replace("(", r"\(").replace(".", r"\.")) as err:
        read_policy_config(tmp_path)
    assert "\n" not in str(err.value)


def test_training_doc_lists_every_shipped_policy_and_seed_from_its_record():
    """docs/TRAINING.md's table is what docs/make_model_table.py makes of the models today."""
    import importlib.util

    spec = importlib.util.spec_from_file_location(
        "model_table", ROOT / "docs" / "make_model_table.py"
    )
    table = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(table)
    assert len(table.model_dirs()) == 12
    assert table.table() in (ROOT / "docs" / "TRAINING.md").read_text(), (
        "run python docs/make_model_table.py"
    )
