"""The trainer: ONNX == torch, a smoke run writes every artifact, determinism, the env's API."""

from __future__ import annotations

import csv
import json
import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch

from formation_control.avoidance.observation import obs_width
from formation_control.controllers.tracking import TrackingParams
from formation_control.methods import controller_factory
from formation_control.policy.gain import GainMapping
from formation_control.policy.onnx_policy import ModelError, OnnxPolicy, with_added_params
from formation_control.profiles import DENSITIES, NOISE_PROFILES
from formation_control.rollout import run_episodes
from formation_control.training.buffer import ReplayBuffer
from formation_control.training.config import DDPGConfig, EnvParams, recipe
from formation_control.training.env import (
    PRIVILEGED_WIDTH,
    FormationVecEnv,
    clearance_cost,
    train_world_seeds,
)
from formation_control.training.export import export_policy
from formation_control.training.networks import Actor
from formation_control.training.torch_policy import TorchPolicy
from formation_control.training.train import is_better, targets_met, train
from sim_world.dynamics import ALPHA, wrap_angle
from sim_world.params import WorldParams

LIMITS = WorldParams().a_max_mps2, WorldParams().beta_max_radps2
WIDTH = obs_width(3)  # a plain actor's observation
RESIDUAL_WIDTH = obs_width(3, base=True)  # the default (robust) recipe's
TINY = DDPGConfig(
    total_env_steps=120,
    learning_starts=20,
    actor_starts=20,
    batch_size=64,
    buffer_size=5000,
    env=EnvParams(n_worlds=2, episode_steps=40),
    checkpoint_every_episodes=1,
    val_every_episodes=1,
    val_worlds=2,
    val_steps=30,
)


def test_export_says_nothing_about_torch_itself(tmp_path, capfd):
    """torch's exporter logs a line per torchvision operator and a FutureWarning: silenced."""
    import warnings

    actor = Actor(WIDTH, (8,), "tanh")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        export_policy(actor, WorldParams(), tmp_path, {}, "test", np.random.default_rng(0))
    out, err = capfd.readouterr()
    assert "torchvision" not in out + err
    assert not [w for w in caught if "LeafSpec" in str(w.message)]


@pytest.mark.parametrize("head", ["softmax", "tanh"])
def test_onnx_runtime_equals_torch(tmp_path, head):
    torch.manual_seed(3)
    actor = Actor(WIDTH, (64, 128, 128), head)
    diff = export_policy(actor, WorldParams(), tmp_path, {}, "test", np.random.default_rng(0))
    assert diff < 1e-5
    obs = np.random.default_rng(1).normal(0, 3, (50, WIDTH)).astype(np.float32)
    out = OnnxPolicy(tmp_path, WorldParams().a_max_mps2, WorldParams().beta_max_radps2)(obs)
    assert np.all(np.abs(out[:, 0]) <= WorldParams().a_max_mps2 + 1e-6)
    assert np.all(np.abs(out[:, 1]) <= WorldParams().beta_max_radps2 + 1e-6)


@pytest.mark.parametrize(("head", "residual_scale"), [("softmax", 0.0), ("tanh", 0.5)])
def test_torch_runtime_equals_onnx_runtime(tmp_path, head, residual_scale):
    """actor.pt (the torch runtime's) is the actor of actor.onnx: same actions, same runs."""
    torch.manual_seed(4)
    width = RESIDUAL_WIDTH if residual_scale else WIDTH
    actor = Actor(width, (64, 128, 128), head, residual_scale=residual_scale)
    torch.nn.init.normal_(actor.net[-1].weight, std=0.1)  # a residual that does something
    export_policy(actor, WorldParams(), tmp_path, {}, "test", np.random.default_rng(0))
    limits = WorldParams().a_max_mps2, WorldParams().beta_max_radps2
    obs = np.random.default_rng(1).normal(0, 3, (200, width)).astype(np.float32)
    ours, ref = TorchPolicy(tmp_path, *limits)(obs), OnnxPolicy(tmp_path, *limits)(obs)
    assert np.max(np.abs(ref)) > 0.1 and np.allclose(ours, ref, atol=1e-5)
    params = WorldParams(noise_scale=0.0, lidar_noise_std_m=0.0)
    runs = [
        run_episodes(params, controller_factory(str(tmp_path), params, runtime=r), [3], 100)[0]
        for r in ("onnx", "torch")
    ]
    assert runs[0].result() == pytest.approx(runs[1].result(), rel=1e-3, abs=1e-6)


def test_a_model_records_its_observation_params_and_is_refused_where_they_differ(tmp_path):
    """Changing a gain of the avoidance, the tracking law or stream-controller changes what a
    policy sees (and a residual policy's base action): such a model must be retrained."""
    from formation_control.policy.observer import observation_params

    limits = WorldParams().a_max_mps2, WorldParams().beta_max_radps2
    export_policy(
        Actor(WIDTH, (8,), "tanh"), WorldParams(), tmp_path, {}, "test", np.random.default_rng(0)
    )
    config = json.loads((tmp_path / "policy.json").read_text())
    assert config["observation"]["params"] == observation_params()
    OnnxPolicy(tmp_path, *limits)  # as exported: loads
    config["observation"]["params"]["tracking"]["k_speed"] = 3.0
    (tmp_path / "policy.json").write_text(json.dumps(config))
    said = re.escape(
        f"{tmp_path}: model trained with tracking.k_speed = 3.0, this code has 5.0: the model"
    )
    for runtime in (OnnxPolicy, TorchPolicy):
        with pytest.raises(ModelError, match=said):
            runtime(tmp_path, *limits)
    config["observation"]["params"]["tracking"]["k_speed"] = 5.0
    config["observation"]["params"]["tracking"]["k_sped"] = 5.0  # a key this code lacks
    (tmp_path / "policy.json").write_text(json.dumps(config))
    with pytest.raises(ModelError, match="k_sped = 5.0, a parameter this code does not have"):
        OnnxPolicy(tmp_path, *limits)


def test_a_record_made_before_a_parameter_was_added_counts_it_at_its_old_value(tmp_path):
    """``tracking.k_along`` (session 23) and give way (session 24,
    ``stream_controller.give_way_*``) were added with the values that gave the code before
    them, 0.15 and off; a record without them counts them at those values. The defaults moved
    in session 25, so such a record is refused, each missing parameter by name, and a complete
    record loads."""
    limits = WorldParams().a_max_mps2, WorldParams().beta_max_radps2
    export_policy(
        Actor(WIDTH, (8,), "tanh"), WorldParams(), tmp_path, {}, "test", np.random.default_rng(0)
    )
    OnnxPolicy(tmp_path, *limits)
    config = json.loads((tmp_path / "policy.json").read_text())
    recorded = config["observation"]["params"]
    del recorded["tracking"]["k_along"]
    (tmp_path / "policy.json").write_text(json.dumps(config))
    assert with_added_params(recorded)["tracking"]["k_along"] == 0.15
    with pytest.raises(
        ModelError,
        match=r"predates tracking.k_along \(so was trained as with 0.15\), this code has 0.3",
    ):
        OnnxPolicy(tmp_path, *limits)
    recorded["tracking"]["k_along"] = TrackingParams().k_along
    base = recorded["stream_controller"]
    for name in [n for n in base if n.startswith("give_way") or n.startswith("neighbour")]:
        del base[name]
    (tmp_path / "policy.json").write_text(json.dumps(config))
    assert with_added_params(recorded)["stream_controller"]["give_way_range_m"] == 0.0
    with pytest.raises(
        ModelError, match=r"give_way_range_m \(so was trained as with 0.0\), this code has 1.5"
    ):
        OnnxPolicy(tmp_path, *limits)


def test_a_residual_model_without_the_record_is_refused(tmp_path):
    """Its base controller's gains are unknown; a plain policy's observation does not depend on
    them (the previous stream policy, test_shipped_models, still loads)."""
    limits = WorldParams().a_max_mps2, WorldParams().beta_max_radps2
    actor = Actor(RESIDUAL_WIDTH, (8,), "tanh", residual_scale=0.5)
    export_policy(actor, WorldParams(), tmp_path, {}, "test", np.random.default_rng(0))
    config = json.loads((tmp_path / "policy.json").read_text())
    del config["observation"]["params"]
    (tmp_path / "policy.json").write_text(json.dumps(config))
    for runtime in (OnnxPolicy, TorchPolicy):
        with pytest.raises(ModelError, match="base controller's gains are unknown"):
            runtime(tmp_path, *limits)


def test_torch_runtime_refuses_what_it_cannot_run(tmp_path):
    limits = WorldParams().a_max_mps2, WorldParams().beta_max_radps2
    previous = Path(__file__).resolve().parents[2] / "models" / "previous" / "stream"
    with pytest.raises(ModelError, match="no torch actor at .*use actor_runtime 'onnx'"):
        controller_factory(  # exported before actor.pt: ONNX only
            "ddpg-stream", WorldParams(), model_dir=previous, runtime="torch"
        )
    controller_factory("ddpg-stream", WorldParams(), runtime="torch")  # the shipped: both
    export_policy(
        Actor(WIDTH, (8,), "tanh"), WorldParams(), tmp_path, {}, "test", np.random.default_rng(0)
    )
    config = json.loads((tmp_path / "policy.json").read_text())
    config["action"]["head"] = "softmax"
    (tmp_path / "policy.json").write_text(json.dumps(config))
    with pytest.raises(ModelError, match="holds a tanh actor .* says softmax"):
        TorchPolicy(tmp_path, *limits)
    (tmp_path / "actor.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(ModelError, match="cannot load"):
        TorchPolicy(tmp_path, *limits)
    with pytest.raises(ValueError, match="actor runtime must be one of onnx, torch"):
        controller_factory("ddpg-stream", WorldParams(), runtime="tensorrt")


def test_smoke_training_writes_every_artifact(tmp_path):
    summary = train(TINY, tmp_path, progress=False, command="pytest smoke")
    artifacts = (
        "log.csv",
        "checkpoint.pt",
        "actor.onnx",
        "actor.pt",
        "policy.json",
        "config.json",
    )
    for name in artifacts:
        assert (tmp_path / name).is_file(), name
    rows = list(csv.DictReader(open(tmp_path / "log.csv")))
    assert len(rows) == 3 and int(rows[-1]["updates"]) == summary["updates"] == 100
    assert all(np.isfinite(float(r["tracking_error_m"])) for r in rows)
    assert np.isfinite(float(rows[-1]["critic_loss"]))
    val = [float(r["val_score"]) for r in rows if r["val_score"]]
    assert len(val) == 3  # every episode ends after learning started
    config = json.loads((tmp_path / "policy.json").read_text())
    selected = config["training"]["selected"]
    assert selected["val_score"] == max(val) and selected["episode"] == 1 + val.index(max(val))
    assert (
        config["training"]["reference_validation"]["val_score"] == -1.0
    )  # the untrained actor, its own unit
    assert config["command"] == "pytest smoke" and config["training"]["ddpg"]["batch_size"] == 64
    # the exported policy runs as an evaluation method, through ONNX Runtime
    metrics, _ = run_episodes(
        WorldParams(), controller_factory(str(tmp_path), WorldParams()), [0], 20
    )
    assert np.isfinite(metrics.result()["tracking_error_m"])


def test_actor_average_is_what_is_validated_and_exported(tmp_path):
    """actor_average 1 follows the actor exactly (the same validations as without it); a slow
    average is validated instead of the actor, and the selected average is exported."""

    def val_scores(run: Path) -> list[str]:
        return [r["val_score"] for r in csv.DictReader(open(run / "log.csv"))]

    train(TINY, tmp_path / "off", progress=False)
    train(replace(TINY, actor_average=1.0), tmp_path / "one", progress=False)
    summary = train(replace(TINY, actor_average=0.05), tmp_path / "slow", progress=False)
    assert val_scores(tmp_path / "one") == val_scores(tmp_path / "off")
    assert val_scores(tmp_path / "slow") != val_scores(tmp_path / "off")
    end = torch.load(tmp_path / "slow" / "checkpoint.pt", weights_only=True)
    online, average = end["actor"], end["actor_average"]
    assert not torch.equal(online["net.0.weight"], average["net.0.weight"])
    exported = torch.load(tmp_path / "slow" / "actor.pt", weights_only=True)["state_dict"]
    best = end["best"]["actor"]
    assert summary["selected"]["episode"] == end["best"]["episode"]
    for key in best:
        assert torch.equal(exported[key], best[key]), key


def test_targets_met_counts_profiles_within_the_bases_bounds():
    base = [
        {"collision_rate_pct": 0.1, "tracking_error_m": 1.0},
        {"collision_rate_pct": 0.0, "tracking_error_m": 0.5},
    ]
    same = [dict(p) for p in base]
    assert targets_met(same, base) == 2
    worse = [
        {"collision_rate_pct": 0.1, "tracking_error_m": 1.06},  # beyond 1.05 x
        {"collision_rate_pct": 0.0, "tracking_error_m": 0.525},  # at 1.05 x: met
    ]
    assert targets_met(worse, base) == 1
    assert targets_met([{"collision_rate_pct": 0.11, "tracking_error_m": 0.5}], base) == 0


def test_selection_by_targets_puts_targets_before_the_score():
    best = {"val_score": -0.9, "val_targets": 2}
    fewer_targets = {"val_score": -0.5, "val_targets": 1}
    more_targets = {"val_score": -1.2, "val_targets": 3}
    assert is_better("score", fewer_targets, best) and not is_better("score", more_targets, best)
    assert is_better("targets", more_targets, best)
    assert not is_better("targets", fewer_targets, best)
    assert is_better("targets", {"val_score": -0.8, "val_targets": 2}, best)
    assert is_better("targets", fewer_targets, {"val_score": -np.inf})  # the first validation


def test_a_run_selected_by_targets_exports_its_most_targets(tmp_path):
    summary = train(replace(TINY, selection="targets"), tmp_path, progress=False)
    rows = [r for r in csv.DictReader(open(tmp_path / "log.csv")) if r["val_score"]]
    key = [(int(r["val_targets"]), float(r["val_score"])) for r in rows]
    chosen = rows[key.index(max(key))]
    selected = summary["selected"]
    assert selected["episode"] == int(chosen["episode"])
    assert selected["val_targets"] == int(chosen["val_targets"])
    assert selected["of_profiles"] == len(TINY.val_profiles)
    with pytest.raises(ValueError, match="selection must be one of score, targets"):
        replace(TINY, selection="best")


def test_same_seed_same_first_updates(tmp_path):
    cfg = replace(TINY, total_env_steps=60)
    train(cfg, tmp_path / "a", progress=False)
    train(cfg, tmp_path / "b", progress=False)
    train(replace(cfg, seed=1), tmp_path / "c", progress=False)
    a, b, c = (torch.load(tmp_path / d / "checkpoint.pt") for d in "abc")
    assert a["updates"] == 40
    for net in ("actor", "critic"):
        for key in a[net]:
            assert torch.equal(a[net][key], b[net][key]), (net, key)
    assert not torch.equal(a["actor"]["net.0.weight"], c["actor"]["net.0.weight"])
    assert (tmp_path / "a" / "log.csv").read_text().splitlines()[1].split(",")[7:] == (
        tmp_path / "b" / "log.csv"
    ).read_text().splitlines()[1].split(",")[7:]


def test_td3_trains_twin_critics_delays_the_actor_and_repeats_itself(tmp_path):
    cfg = replace(TINY, total_env_steps=60, algorithm="td3", policy_delay=2)
    train(cfg, tmp_path / "a", progress=False)
    train(cfg, tmp_path / "b", progress=False)
    a, b = (torch.load(tmp_path / d / "checkpoint.pt") for d in "ab")
    assert a["updates"] == 40
    adam_steps = {
        name: {int(v["step"]) for v in a[name]["state"].values()}
        for name in ("critic_opt", "actor_opt")
    }
    assert adam_steps == {"critic_opt": {40}, "actor_opt": {20}}  # one actor step per two
    assert len(a["critic_opt"]["state"]) == 2 * len(a["critic"])  # both critics, one optimiser
    assert not torch.equal(a["critic"]["net.0.weight"], a["critic2"]["net.0.weight"])
    for net in ("actor", "critic", "critic2", "critic2_target"):
        for key in a[net]:
            assert torch.equal(a[net][key], b[net][key]), (net, key)
    with pytest.raises(ValueError, match="algorithm must be one of ddpg, td3"):
        replace(TINY, algorithm="sac")


def test_env_truncates_and_bootstraps_from_the_final_observation():
    env = FormationVecEnv(WorldParams(), EnvParams(n_worlds=2, episode_steps=5), seed=0)
    obs = env.reset()
    assert obs.shape == (2, 4, RESIDUAL_WIDTH) and obs.dtype == np.float32
    for k in range(5):
        nxt, reward, terminated, truncated, info = env.step(np.zeros((2, 4, 2)))
        assert reward.shape == (2, 4) and np.all(reward <= 0) and not terminated.any()
        assert truncated.all() == (k == 4)
    assert "final_obs" in info and not np.array_equal(info["final_obs"], nxt)
    assert env.episode == 1


def test_training_starts_off_the_slots_within_the_jitter_and_validation_at_them():
    env_params = EnvParams(n_worlds=8)
    for validation in (False, True):
        env = FormationVecEnv(WorldParams(), env_params, seed=0, validation=validation)
        env.reset()
        w = env.world
        off_m = np.linalg.norm(w.tracking_error(), axis=-1)  # (W, F)
        heading_off = np.abs(wrap_angle(w.state[..., ALPHA] - w.nav_state[:, None, ALPHA]))
        if validation:
            assert np.allclose(off_m, 0.0) and np.allclose(heading_off, 0.0)
        else:
            assert (
                off_m.max() <= env_params.start_jitter_m
                and off_m.max() > 0.5 * env_params.start_jitter_m
            )
            assert heading_off.max() <= np.radians(env_params.start_heading_jitter_deg) + 1e-12
            assert heading_off.max() > 0.5 * np.radians(env_params.start_heading_jitter_deg)


def test_training_worlds_never_evaluation_worlds():
    seeds = {s for seed in range(5) for ep in range(1000) for s in train_world_seeds(seed, ep, 16)}
    assert seeds.isdisjoint(range(0, 100_000))


def test_same_seed_same_environment():
    def run(seed):
        env = FormationVecEnv(WorldParams(), EnvParams(n_worlds=2), seed)
        env.reset()
        act = np.random.default_rng(0).uniform(-0.3, 0.3, (30, 2, 4, 2))
        return np.stack([env.step(a)[0] for a in act])

    assert np.array_equal(run(4), run(4))
    assert not np.array_equal(run(4), run(5))


def test_replay_buffer_wraps_around():
    buf = ReplayBuffer(5, 3, 2)
    for k in range(3):
        buf.add(
            np.full((2, 3), k, np.float32),
            np.zeros((2, 2)),
            np.full(2, k),
            np.zeros((2, 3)),
            np.zeros(2),
        )
    assert len(buf) == 5 and buf.pos == 1
    assert sorted(buf.reward.tolist()) == [0, 1, 1, 2, 2]
    o, a, r, o2, d = buf.sample(np.random.default_rng(0), 7)
    assert o.shape == (7, 3) and a.shape == (7, 2) and r.shape == (7,)


def test_pettingzoo_parallel_api():
    from pettingzoo.test import parallel_api_test

    from formation_control.training.pettingzoo_env import FormationParallelEnv

    parallel_api_test(FormationParallelEnv(env=EnvParams(episode_steps=30)), num_cycles=70)


def test_mismatched_model_is_refused(tmp_path):
    export_policy(
        Actor(WIDTH, (8,), "tanh"), WorldParams(), tmp_path, {}, "test", np.random.default_rng(0)
    )
    with pytest.raises(ModelError, match="a_max_mps2"):
        OnnxPolicy(tmp_path, 1.0, WorldParams().beta_max_radps2)
    config = json.loads((tmp_path / "policy.json").read_text())
    config["observation"]["layout_version"] = 1
    (tmp_path / "policy.json").write_text(json.dumps(config))
    with pytest.raises(ModelError, match="layout v1"):
        OnnxPolicy(tmp_path, WorldParams().a_max_mps2, WorldParams().beta_max_radps2)
    with pytest.raises(ModelError, match="no policy config"):
        OnnxPolicy(tmp_path / "missing", 1.0, 1.0)


@pytest.mark.parametrize(("key", "value"), [("head", "softmax"), ("residual_scale", 0.5)])
def test_a_policy_json_that_does_not_describe_its_actor_is_refused(tmp_path, key, value):
    limits = WorldParams().a_max_mps2, WorldParams().beta_max_radps2
    export_policy(
        Actor(WIDTH, (8,), "tanh"), WorldParams(), tmp_path, {}, "test", np.random.default_rng(0)
    )
    OnnxPolicy(tmp_path, *limits)  # as exported: loads
    config = json.loads((tmp_path / "policy.json").read_text())
    config["action"][key] = value  # a softmax-head policy.json beside a tanh actor.onnx
    (tmp_path / "policy.json").write_text(json.dumps(config))
    with pytest.raises(ModelError, match=f"exported with {key} .*says action.{key}"):
        OnnxPolicy(tmp_path, *limits)


def test_residual_actor_starts_as_its_base_controller(tmp_path):
    """Before training, the residual policy is stream-controller exactly (through ONNX too)."""
    actor = Actor(RESIDUAL_WIDTH, (64, 128, 128), "tanh", residual_scale=0.5)
    diff = export_policy(actor, WorldParams(), tmp_path, {}, "test", np.random.default_rng(0))
    assert diff < 1e-5
    config = json.loads((tmp_path / "policy.json").read_text())
    assert (
        config["observation"]["base"] == "stream-controller"
        and config["observation"]["width"] == RESIDUAL_WIDTH
    )
    params = WorldParams(noise_scale=0.0, lidar_noise_std_m=0.0)
    ours, _ = run_episodes(params, controller_factory(str(tmp_path), params), [3, 4], 150)
    base, _ = run_episodes(params, controller_factory("stream-controller", params), [3, 4], 150)
    assert ours.result() == pytest.approx(
        base.result(), rel=1e-6
    )  # the ONNX graph computes in float32
    with pytest.raises(ValueError, match="tanh"):
        Actor(RESIDUAL_WIDTH, (8,), "softmax", residual_scale=0.5)


def test_residual_is_bounded_around_the_base():
    torch.manual_seed(0)
    actor = Actor(RESIDUAL_WIDTH, (16,), "tanh", residual_scale=0.25)
    torch.nn.init.normal_(actor.net[-1].weight, std=10.0)
    obs = torch.zeros(200, RESIDUAL_WIDTH)
    obs[:, -2:] = torch.empty(200, 2).uniform_(-0.5, 0.5)
    obs[:, :-2] = torch.randn(200, RESIDUAL_WIDTH - 2)
    with torch.no_grad():
        act, residual = actor.act_and_residual(obs)
    assert torch.all((act - obs[:, -2:]).abs() <= 0.25 + 1e-6)
    assert torch.allclose(act, obs[:, -2:] + 0.25 * residual)


def test_recipes():
    paper = recipe("paper")
    assert paper.residual_scale == 0.0 and not paper.env.base and not paper.env.randomise
    assert paper.env.contact_cost == 0.0 and paper.val_profiles == ("paper/paper",)
    assert FormationVecEnv(WorldParams(), paper.env, 0).obs_width == WIDTH
    robust = recipe("robust")
    assert robust == DDPGConfig() and robust.env.base and robust.residual_scale > 0.0
    with pytest.raises(ValueError, match="go together"):
        replace(robust, residual_scale=0.0)


def test_randomised_profiles_follow_the_seed():
    def profiles(seed):
        env = FormationVecEnv(WorldParams(), EnvParams(n_worlds=1, episode_steps=1), seed)
        out = []
        for _ in range(12):
            env.reset()
            out.append((env.profile, env.world.params.noise_scale, env.world.params.obstacles_max))
        return out

    a = profiles(0)
    assert a == profiles(0) and a != profiles(1)
    assert {p for p, _, _ in a} >= {("paper", "dense"), ("noiseless", "paper")} or len(
        {p for p, _, _ in a}
    ) >= 4
    for (noise, density), scale, o_max in a:
        assert scale == NOISE_PROFILES[noise][0] and o_max == DENSITIES[density][1]


def test_contact_cost_is_charged():
    env_params = EnvParams(n_worlds=2, episode_steps=50, randomise=False)
    env = FormationVecEnv(WorldParams(noise_scale=0.0), env_params, 0)
    free = FormationVecEnv(WorldParams(noise_scale=0.0), replace(env_params, contact_cost=0.0), 0)
    env.reset(), free.reset()
    for w in (env.world, free.world):  # put follower 0 of world 0 inside an obstacle
        w.obs_centre_m[0, 0], w.obs_radius_m[0, 0] = w.state[0, 0, :2], 0.3
    act = np.zeros((2, 4, 2))
    _, r, _, _, info = env.step(act)
    _, r_free, _, _, _ = free.step(act)
    assert info["contact"][0, 0]
    assert r[0, 0] == pytest.approx(
        r_free[0, 0] - env_params.reward_scale * env_params.contact_cost
    )
    assert r[1, 1] == pytest.approx(r_free[1, 1])


def test_clearance_cost_grows_as_a_follower_closes_in():
    env_params = EnvParams(clearance_cost=8.0, clearance_margin_m=0.4)
    clearance_m = np.array([[np.inf, 0.5, 0.4, 0.2, 0.0, -0.1]])
    np.testing.assert_allclose(
        clearance_cost(clearance_m, env_params), [[0.0, 0.0, 0.0, 2.0, 8.0, 8.0]]
    )
    near = EnvParams(n_worlds=2, episode_steps=50, randomise=False, clearance_cost=8.0)
    env = FormationVecEnv(WorldParams(noise_scale=0.0), near, 0)
    free = FormationVecEnv(WorldParams(noise_scale=0.0), replace(near, clearance_cost=0.0), 0)
    env.reset(), free.reset()
    for w in (env.world, free.world):  # a disc 0.1 m beyond follower 0's footprint in world 0
        gap_m = 0.2 + w.params.body_radius_m + 0.1
        w.obs_centre_m[0, 0], w.obs_radius_m[0, 0] = w.state[0, 0, :2] + [0.0, gap_m], 0.2
    act = np.zeros((2, 4, 2))
    _, r, _, _, info = env.step(act)
    _, r_free, _, _, _ = free.step(act)
    d = env.world.clearance_m()[0, 0]
    assert not info["contact"][0, 0] and 0.0 < d < near.clearance_margin_m
    expected = near.clearance_cost * (1 - d / near.clearance_margin_m) ** 2
    assert r[0, 0] == pytest.approx(r_free[0, 0] - near.reward_scale * expected)
    assert r[1, 1] == pytest.approx(r_free[1, 1])


def test_privileged_inputs_are_the_world_s_truth():
    params = WorldParams(noise_scale=0.25, lidar_noise_std_m=0.05)
    env = FormationVecEnv(params, EnvParams(n_worlds=3, episode_steps=5, randomise=False), 0)
    env.reset()
    env.step(np.zeros((3, 4, 2)))
    priv = env.privileged()
    w = env.world
    assert priv.shape == (3, 4, PRIVILEGED_WIDTH) and priv.dtype == np.float32
    np.testing.assert_allclose(priv[..., 0], 0.25)
    np.testing.assert_allclose(priv[..., 1], 0.25, rtol=1e-6)
    n_obstacles = np.broadcast_to((w.obs_radius_m > 0).sum(1)[:, None], (3, 4))
    np.testing.assert_allclose(priv[..., 2], n_obstacles / 10, rtol=1e-6)
    np.testing.assert_allclose(priv[..., 3], np.minimum(w.clearance_m(), 2.0) / 2.0, rtol=1e-6)
    e = w.tracking_error()
    np.testing.assert_allclose(  # |e| in the follower's frame is |e| (below the 3 m clip)
        3.0 * np.linalg.norm(priv[..., 4:], axis=-1),
        np.minimum(np.linalg.norm(e, axis=-1), 3.0),
        rtol=1e-5,
    )
    assert "privileged" not in env.step(np.zeros((3, 4, 2)))[-1]  # only where asked for
    asking = FormationVecEnv(params, env.env, 0, privileged=True)
    asking.reset()
    asking.step(np.zeros((3, 4, 2)))
    *_, info = asking.step(np.zeros((3, 4, 2)))
    assert np.array_equal(info["privileged"], asking.privileged())


def test_an_asymmetric_critic_sees_more_than_the_actor(tmp_path):
    train(replace(TINY, total_env_steps=60, privileged_critic=True), tmp_path, progress=False)
    saved = torch.load(tmp_path / "checkpoint.pt")
    obs_in = saved["actor"]["net.0.weight"].shape[1]
    assert obs_in == RESIDUAL_WIDTH  # deployment's observation only
    assert saved["critic"]["net.0.weight"].shape[1] == obs_in + PRIVILEGED_WIDTH + 2
    metrics, _ = run_episodes(
        WorldParams(), controller_factory(str(tmp_path), WorldParams()), [0], 20
    )
    assert np.isfinite(metrics.result()["tracking_error_m"])


@pytest.mark.parametrize("channel", ["only", "add"])
def test_gain_policy_starts_as_its_base_controller(tmp_path, channel):
    """u = 0 is stream-controller's own k_stream (and no residual): exactly the base."""
    actor = Actor(RESIDUAL_WIDTH, (64, 128, 128), "tanh", 0.5, gain_channel=channel)
    gain = GainMapping(channel, 1.5, 0.5)
    export_policy(actor, WorldParams(), tmp_path, {}, "test", np.random.default_rng(0), gain)
    config = json.loads((tmp_path / "policy.json").read_text())
    assert config["action"]["gain_channel"] == channel and config["action"]["gain_octaves"] == 1.5
    assert len(config["action"]["outputs"]) == (1 if channel == "only" else 3)
    params = WorldParams(noise_scale=0.0, lidar_noise_std_m=0.0)
    ours, _ = run_episodes(params, controller_factory(str(tmp_path), params), [3, 4], 150)
    base, _ = run_episodes(params, controller_factory("stream-controller", params), [3, 4], 150)
    assert ours.result() == pytest.approx(base.result(), rel=1e-6)


def test_gain_policy_runs_the_same_through_onnx_and_torch_and_moves_k(tmp_path):
    torch.manual_seed(5)
    actor = Actor(RESIDUAL_WIDTH, (64, 128, 128), "tanh", 0.5, gain_channel="only")
    torch.nn.init.normal_(actor.net[-1].weight, std=0.1)
    torch.nn.init.constant_(actor.net[-1].bias, 0.8)  # k_stream well above the default
    diff = export_policy(actor, WorldParams(), tmp_path, {}, "test", np.random.default_rng(0))
    assert diff < 1e-5
    limits = WorldParams().a_max_mps2, WorldParams().beta_max_radps2
    obs = np.random.default_rng(1).normal(0, 3, (100, RESIDUAL_WIDTH)).astype(np.float32)
    u_onnx, u_torch = OnnxPolicy(tmp_path, *limits)(obs), TorchPolicy(tmp_path, *limits)(obs)
    assert u_onnx.shape == (100, 1) and np.allclose(u_onnx, u_torch, atol=1e-5)
    params = WorldParams()
    runs = [
        run_episodes(params, controller_factory(str(tmp_path), params, runtime=r), [3], 300)[0]
        for r in ("onnx", "torch")
    ]
    assert runs[0].result() == pytest.approx(runs[1].result(), rel=1e-3, abs=1e-6)
    base, _ = run_episodes(params, controller_factory("stream-controller", params), [3], 300)
    assert runs[0].result()["tracking_error_m"] != base.result()["tracking_error_m"]


def test_smoke_gain_training_exports_a_gain_policy(tmp_path):
    cfg = replace(TINY, gain_channel="only", gain_octaves=1.5, gain_one_sided=True)
    train(cfg, tmp_path, progress=False)
    config = json.loads((tmp_path / "policy.json").read_text())
    assert config["action"]["gain_channel"] == "only" and config["onnx"]["output"] == "u"
    assert config["action"]["gain_octaves"] == 1.5 and config["action"]["gain_one_sided"]
    assert OnnxPolicy(tmp_path, *LIMITS).gain == GainMapping("only", 1.5, cfg.residual_scale, True)
    saved = torch.load(tmp_path / "checkpoint.pt")
    assert saved["critic"]["net.0.weight"].shape[1] == RESIDUAL_WIDTH + 1  # scores u
    metrics, _ = run_episodes(
        WorldParams(), controller_factory(str(tmp_path), WorldParams()), [0], 20
    )
    assert np.isfinite(metrics.result()["tracking_error_m"])


def test_gain_channel_is_checked():
    with pytest.raises(ValueError, match="gain channel must be one of none, add, only"):
        replace(TINY, gain_channel="k")
    with pytest.raises(ValueError, match="train it with the robust recipe .*drop --recipe paper"):
        replace(recipe("paper"), gain_channel="only")
    with pytest.raises(ValueError, match="train it with the robust recipe"):
        replace(TINY, gain_channel="only", residual_scale=0.0)
    for shape in ({"gain_octaves": 1.5}, {"gain_one_sided": True}):
        with pytest.raises(ValueError, match="give them with --gain-channel only or add"):
            replace(TINY, **shape)


def test_a_one_sided_gain_never_weakens_the_base_push(tmp_path):
    """gain_one_sided: u < 0 is the base controller itself; u > 0 a larger k_stream."""
    from formation_control.controllers.stream import StreamController
    from formation_control.formation import FormationSetup
    from formation_control.policy.gain import GainMapping
    from sim_world.world import World

    params = WorldParams(obstacles_min=6, obstacles_max=10)
    world = World(params, [11, 12])
    setup = FormationSetup.of_world(world)
    base = StreamController(params, setup.slots_m, setup.beam_angles_rad)
    limits = np.array([params.a_max_mps2, params.beta_max_radps2])
    one, two = GainMapping("only", 1.0, 0.5, True), GainMapping("only", 1.0, 0.5, False)
    differs = 0
    for _ in range(200):
        u = base.act(world.measure())
        within = np.clip(u / limits, -1.0, 1.0) * limits  # what the world would take
        neg, pos = np.full((*u.shape[:2], 1), -0.7), np.full((*u.shape[:2], 1), 0.7)
        assert np.allclose(one.inputs(neg, base, limits), within)
        assert np.allclose(one.inputs(pos, base, limits), two.inputs(pos, base, limits))
        differs += int(not np.allclose(two.inputs(neg, base, limits), within))
        world.step(u)
    assert differs > 10
