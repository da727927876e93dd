"""The DDPG (or TD3) loop, top to bottom (in the manner of CleanRL's ddpg_continuous_action.py and
td3_continuous_action.py).

Every follower of every world is one sample of the shared actor and critic. Per vector step:
act (random before ``learning_starts``, then actor + Gaussian noise), step the worlds, store
one transition per follower (the true next observation at a truncation, so the critic
bootstraps through it), then ``updates_per_step`` critic + actor updates and a Polyak update of
both targets (``algorithm = td3``: twin critics and the smaller of their targets, a clipped
noise on the target action, and the actor and the targets updated every ``policy_delay`` critic
updates). Every ``val_every_episodes`` the actor (with ``actor_average``, the running average
of its weights) runs without noise on fixed validation worlds (never the evaluation's); the
actor with the best validation score (``validation_row``; with ``selection = targets``, with
the most profiles meeting issue 12's targets against the untrained actor, ``targets_met``) is
the one exported (as Stable-Baselines3's EvalCallback keeps its best model): DDPG's last actor
is often not its best. Writes log.csv (one row per episode), checkpoint.pt (with replay.npz
while the run is unfinished: ``checkpoint``), actor.onnx, actor.pt and policy.json (the
selected actor) and config.json. ``resume`` continues an interrupted run from its last
checkpoint exactly as it would have gone on (same transitions, updates and losses).
"""

from __future__ import annotations

import copy
import csv
import json
import sys
import time
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np
import torch
from torch import nn
from tqdm import tqdm

from formation_control.policy.gain import GainMapping, actor_outputs
from formation_control.profiles import cell_params
from formation_control.robustness import TRACKING_MARGIN
from formation_control.training import checkpoint
from formation_control.training.buffer import ReplayBuffer
from formation_control.training.config import DDPGConfig
from formation_control.training.env import PRIVILEGED_WIDTH, FormationVecEnv
from formation_control.training.export import export_policy
from formation_control.training.networks import Actor, Critic
from sim_world.params import WorldParams
from sim_world.threads import set_kernel_threads

LOG_FIELDS = (
    "episode",
    "profile",
    "world_episodes",
    "env_steps",
    "transitions",
    "updates",
    "wall_s",
    "tracking_error_m",
    "collision_rate_pct",
    "reward_mean",
    "critic_loss",
    "actor_loss",
    "q_mean",
    "val_reward",
    "val_score",
    "val_tracking_error_m",
    "val_collision_rate_pct",
    "val_targets",
)


def polyak(target: nn.Module, source: nn.Module, tau: float) -> None:
    with torch.no_grad():
        for t, s in zip(target.parameters(), source.parameters()):
            t.lerp_(s, tau)


def actor_step(
    cfg: DDPGConfig,
    obs: torch.Tensor,
    actor: Actor,
    critic: Critic,
    opt_a: torch.optim.Optimizer,
    update: bool,
) -> torch.Tensor:
    """The actor's loss, -Q plus ``residual_penalty`` x the residual's mean square (0 for a
    plain actor), and (if ``update``) one gradient step on it."""
    action, residual = actor.act_and_residual(obs[..., : actor.obs_width])
    loss = -critic(obs, action).mean() + cfg.residual_penalty * residual.pow(2).sum(-1).mean()
    if update:
        opt_a.zero_grad()
        loss.backward()
        nn.utils.clip_grad_norm_(actor.parameters(), cfg.grad_clip)
        opt_a.step()
    return loss


def ddpg_update(
    cfg: DDPGConfig,
    batch: tuple[np.ndarray, ...],
    actor: Actor,
    critics: tuple[Critic],
    actor_t: Actor,
    critics_t: tuple[Critic],
    opt_a: torch.optim.Optimizer,
    opt_c: torch.optim.Optimizer,
    update_actor: bool = True,
) -> tuple[float, float, float]:
    """One critic step and (if ``update_actor``) one actor step (``actor_step``) on a
    minibatch; returns (critic loss, actor loss, mean Q). ``critics`` and ``critics_t`` hold
    the one critic and its target (``td3_update``'s signature)."""
    (critic,), (critic_t,) = critics, critics_t
    obs, act, rew, next_obs, term = (torch.from_numpy(x) for x in batch)
    with torch.no_grad():
        next_act = actor_t(next_obs[..., : actor_t.obs_width])
        target = rew + cfg.gamma * (1.0 - term) * critic_t(next_obs, next_act)
    q = critic(obs, act)
    critic_loss = nn.functional.mse_loss(q, target)
    opt_c.zero_grad()
    critic_loss.backward()
    nn.utils.clip_grad_norm_(critic.parameters(), cfg.grad_clip)
    opt_c.step()
    actor_loss = actor_step(cfg, obs, actor, critic, opt_a, update_actor)
    if update_actor:
        polyak(actor_t, actor, cfg.tau)
    polyak(critic_t, critic, cfg.tau)
    return critic_loss.item(), actor_loss.item(), q.mean().item()


def td3_update(
    cfg: DDPGConfig,
    batch: tuple[np.ndarray, ...],
    actor: Actor,
    critics: tuple[Critic, Critic],
    actor_t: Actor,
    critics_t: tuple[Critic, Critic],
    opt_a: torch.optim.Optimizer,
    opt_c: torch.optim.Optimizer,
    update_actor: bool,
) -> tuple[float, float, float]:
    """TD3's step on a minibatch: both critics toward r + gamma min(Q1', Q2') at the target
    actor's action plus clipped noise, then (if ``update_actor``, every ``policy_delay``-th
    call) the actor on Q1 and a Polyak update of every target. Returns (critic loss, actor
    loss, mean Q1)."""
    obs, act, rew, next_obs, term = (torch.from_numpy(x) for x in batch)
    with torch.no_grad():
        noise = (torch.randn_like(act) * cfg.target_noise_std).clamp(
            -cfg.target_noise_clip, cfg.target_noise_clip
        )
        next_act = (actor_t(next_obs[..., : actor_t.obs_width]) + noise).clamp(-1.0, 1.0)
        q_next = torch.min(critics_t[0](next_obs, next_act), critics_t[1](next_obs, next_act))
        target = rew + cfg.gamma * (1.0 - term) * q_next
    q1 = critics[0](obs, act)
    critic_loss = nn.functional.mse_loss(q1, target) + nn.functional.mse_loss(
        critics[1](obs, act), target
    )
    opt_c.zero_grad()
    critic_loss.backward()
    for critic in critics:
        nn.utils.clip_grad_norm_(critic.parameters(), cfg.grad_clip)
    opt_c.step()
    actor_loss = actor_step(cfg, obs, actor, critics[0], opt_a, update_actor)
    if update_actor:
        polyak(actor_t, actor, cfg.tau)
        for target_net, critic in zip(critics_t, critics):
            polyak(target_net, critic, cfg.tau)
    return critic_loss.item(), actor_loss.item(), q1.mean().item()


def action_width(cfg: DDPGConfig) -> int:
    """What the actor outputs, the replay stores and the critic scores: the normalised action,
    or a gain actor's u."""
    return 2 if cfg.gain_channel == "none" else actor_outputs(cfg.gain_channel, cfg.head)


def gain_mapping(cfg: DDPGConfig) -> GainMapping:
    """How the run's actor outputs become [a, beta] (policy/gain.py), as its export records it."""
    return GainMapping(cfg.gain_channel, cfg.gain_octaves, cfg.residual_scale, cfg.gain_one_sided)


def to_inputs(
    gain: GainMapping, env: FormationVecEnv, act: np.ndarray, limits: np.ndarray
) -> np.ndarray:
    """The actor's output (W, F, n) -> [a, beta] in SI units (W, F, 2); a gain actor's through
    the base controller that made this step's observation."""
    if gain.channel == "none":
        return act * limits
    return gain.inputs(act, env.observer.base, limits)


def episode_stats(env: FormationVecEnv) -> dict:
    """Fresh sums of one training episode, for its log row (its profile: what reset drew)."""
    return {
        "err": 0.0,
        "contact": 0.0,
        "reward": 0.0,
        "n": 0,
        "losses": [],
        "profile": "/".join(env.profile),
    }


def validate(cfg: DDPGConfig, actor: Actor, world: WorldParams) -> list[dict[str, float]]:
    """Mean reward, tracking error and collision rate of the noiseless actor on the validation
    worlds, per validation profile (each the same worlds every time)."""
    env_params = replace(
        cfg.env, n_worlds=cfg.val_worlds, episode_steps=cfg.val_steps
    )  # starts at the slots
    limits = np.array([world.a_max_mps2, world.beta_max_radps2])
    gain = gain_mapping(cfg)
    out = []
    for cell in cfg.val_profiles:
        env = FormationVecEnv(cell_params(world, cell), env_params, cfg.seed, validation=True)
        obs = env.reset()
        reward_sum = err_sum = contact_sum = 0.0
        for _ in range(cfg.val_steps):
            with torch.no_grad():
                act = actor(torch.from_numpy(obs)).numpy().astype(np.float64)
            obs, reward, _, _, info = env.step(to_inputs(gain, env, act, limits))
            reward_sum += reward.mean()
            err_sum += info["tracking_error_m"].mean()
            contact_sum += info["contact"].mean()
        n = cfg.val_steps
        out.append(
            {
                "reward": reward_sum / n,
                "tracking_error_m": err_sum / n,
                "collision_rate_pct": 100 * contact_sum / n,
            }
        )
    return out


def validation_row(
    per_profile: list[dict[str, float]], reference: list[dict[str, float]]
) -> dict[str, float]:
    """The log's validation columns: means over the profiles, and the selection score, the mean
    over profiles of reward / |reference reward| (the actor before training: for a residual
    actor, its base controller), so that every profile counts alike (the paper's noise gives
    rewards 3-4x those of the others)."""
    score = np.mean(
        [p["reward"] / max(abs(r["reward"]), 1e-9) for p, r in zip(per_profile, reference)]
    )
    return {
        "val_reward": round(float(np.mean([p["reward"] for p in per_profile])), 5),
        "val_score": round(float(score), 5),
        "val_tracking_error_m": round(
            float(np.mean([p["tracking_error_m"] for p in per_profile])), 5
        ),
        "val_collision_rate_pct": round(
            float(np.mean([p["collision_rate_pct"] for p in per_profile])), 4
        ),
    }


def targets_met(per_profile: list[dict[str, float]], reference: list[dict[str, float]]) -> int:
    """Validation profiles where the actor collides at most as often as the untrained actor
    (for a residual or gain actor: its base controller) and tracks within
    ``TRACKING_MARGIN`` x its error: issue 12's targets, on the validation worlds."""
    return sum(
        bool(
            p["collision_rate_pct"] <= r["collision_rate_pct"]
            and p["tracking_error_m"] <= TRACKING_MARGIN * r["tracking_error_m"]
        )
        for p, r in zip(per_profile, reference)
    )


def is_better(selection: str, row: dict, best: dict) -> bool:
    """Whether the validated actor of ``row`` replaces ``best`` as the one to export."""
    if selection == "targets":
        return (row["val_targets"], row["val_score"]) > (
            best.get("val_targets", -1),
            best["val_score"],
        )
    return row["val_score"] > best["val_score"]


def keep_log_rows(path: Path, last_episode: int) -> None:
    """Drop the log rows after ``last_episode`` (written after the checkpoint a run resumes
    from: the resumed run writes them again)."""
    with open(path, newline="") as f:
        rows = [r for r in csv.DictReader(f) if int(r["episode"]) <= last_episode]
    with open(path, "w", newline="") as f:
        log = csv.DictWriter(f, LOG_FIELDS)
        log.writeheader()
        log.writerows(rows)


def train(
    cfg: DDPGConfig,
    out: Path,
    world: WorldParams | None = None,
    command: str = "",
    progress: bool = True,
    resume: bool = False,
) -> dict:
    """Train (or, with ``resume``, continue the unfinished run in ``out``), export and return a
    summary {wall_s, updates, export_max_abs_diff, ...}."""
    world = world or WorldParams()
    torch.set_num_threads(cfg.threads)
    set_kernel_threads(cfg.threads)
    torch.manual_seed(cfg.seed)
    rng = np.random.default_rng(
        [cfg.seed, 1]
    )  # exploration noise, random warm-up actions, minibatches
    run_config = {"ddpg": cfg.to_dict(), "world": asdict(world), "command": command}
    saved = checkpoint.load(out, json.loads(json.dumps(run_config))) if resume else None
    out.mkdir(parents=True, exist_ok=True)  # after the resume checks: a refused one writes nothing
    if saved is None:
        (out / "config.json").write_text(json.dumps(run_config, indent=2) + "\n")

    env = FormationVecEnv(world, cfg.env, cfg.seed, privileged=cfg.privileged_critic)
    n_act = action_width(cfg)
    width, shape = env.obs_width, (env.n_worlds, env.n_followers, n_act)
    row_width = width + (PRIVILEGED_WIDTH if cfg.privileged_critic else 0)  # replay, critic
    actor, critic = (
        Actor(width, cfg.hidden, cfg.head, cfg.residual_scale, cfg.gain_channel),
        Critic(row_width, cfg.hidden, n_act),
    )
    critics = (
        (critic, Critic(row_width, cfg.hidden, n_act)) if cfg.algorithm == "td3" else (critic,)
    )
    actor_t, critics_t = copy.deepcopy(actor), tuple(copy.deepcopy(c) for c in critics)
    # what is validated and exported: the actor, or the running average of its weights
    shown = copy.deepcopy(actor) if cfg.actor_average > 0.0 else actor
    opt_a = torch.optim.Adam(actor.parameters(), lr=cfg.actor_lr)
    opt_c = torch.optim.Adam([p for c in critics for p in c.parameters()], lr=cfg.critic_lr)
    buffer = ReplayBuffer(cfg.buffer_size, row_width, n_act)
    limits = np.array([world.a_max_mps2, world.beta_max_radps2])
    gain = gain_mapping(cfg)
    modules = {
        "actor": actor,
        "critic": critic,
        "actor_target": actor_t,
        "critic_target": critics_t[0],
        "actor_opt": opt_a,
        "critic_opt": opt_c,
    }
    if cfg.algorithm == "td3":
        modules |= {"critic2": critics[1], "critic2_target": critics_t[1]}
    if shown is not actor:
        modules["actor_average"] = shown
    update, actor_every = (
        (td3_update, cfg.policy_delay) if cfg.algorithm == "td3" else (ddpg_update, 1)
    )  # the actor learns every actor_every-th update

    def state(env_steps: int, finished: bool) -> dict:
        """What ``resume`` needs, after ``env_steps`` vector steps (at an episode boundary)."""
        return {
            **{name: m.state_dict() for name, m in modules.items()},
            "env_steps": env_steps,
            "updates": updates,
            "episode": episode,
            "wall_s": time.perf_counter() - t0,
            "rng": json.dumps(rng.bit_generator.state),
            "torch_rng": torch.get_rng_state(),
            "env": json.dumps(env.reset_state()),
            "best": best,
            "reference": json.dumps(reference),
            "finished": finished,
        }

    if saved is None:
        start, updates, episode, wall_before_s = 0, 0, 0, 0.0
        best = {
            "val_score": -np.inf,
            "val_reward": None,
            "episode": 0,
            "actor": copy.deepcopy(actor.state_dict()),
        }
        reference = validate(
            cfg, actor, world
        )  # the actor before training: the selection score's unit
        obs = env.reset()  # (W, F, D)
    else:
        for name, m in modules.items():
            m.load_state_dict(saved[name])
        start, updates, episode = saved["env_steps"], saved["updates"], saved["episode"]
        wall_before_s, best = saved["wall_s"], saved["best"]
        rng.bit_generator.state = json.loads(saved["rng"])
        torch.set_rng_state(saved["torch_rng"])
        reference = json.loads(saved["reference"])
        buffer.load(out / checkpoint.REPLAY)
        stored = start * env.n_worlds * env.n_followers
        if buffer.pos != stored % cfg.buffer_size or len(buffer) != min(stored, cfg.buffer_size):
            raise ValueError(f"{out}: {checkpoint.REPLAY} does not belong to its checkpoint")
        obs = env.replay_reset(json.loads(saved["env"]))
        keep_log_rows(out / "log.csv", episode)
        print(f"resuming {out} after episode {episode} (env step {start})", flush=True)
    privileged = env.privileged() if cfg.privileged_critic else None  # of obs
    t0 = time.perf_counter() - wall_before_s
    with open(out / "log.csv", "a" if saved else "w", newline="") as log_file:
        log = csv.DictWriter(log_file, LOG_FIELDS)
        if saved is None:
            log.writeheader()
        ep = episode_stats(env)
        validates_from = max(cfg.learning_starts, cfg.actor_starts)  # the actor is learning
        bar = tqdm(
            range(start, cfg.total_env_steps),
            desc=f"train {cfg.env.cost}",
            unit="step",
            initial=start,
            total=cfg.total_env_steps,
            disable=not progress,
        )
        for step in bar:
            if (
                step < cfg.learning_starts
            ):  # random actions (a residual actor: random residuals on its base; a gain actor: u)
                act = rng.uniform(-1.0, 1.0, shape)
                if cfg.residual_scale > 0.0 and cfg.gain_channel == "none":
                    act = np.clip(obs[..., -2:] + cfg.residual_scale * act, -1.0, 1.0)
            else:
                with torch.no_grad():
                    act = actor(torch.from_numpy(obs)).numpy().astype(np.float64)
                act = np.clip(act + rng.normal(0.0, cfg.exploration_std, shape), -1.0, 1.0)
            next_obs, reward, terminated, truncated, info = env.step(
                to_inputs(gain, env, act, limits)
            )
            stored, stored_next = obs, info.get("final_obs", next_obs)
            if cfg.privileged_critic:
                stored = np.concatenate([obs, privileged], axis=-1)
                stored_next = np.concatenate([stored_next, info["privileged"]], axis=-1)
                privileged = (  # of next_obs: after a reset, the new episode's
                    env.privileged() if "final_obs" in info else info["privileged"]
                )
            buffer.add(
                stored.reshape(-1, row_width),
                act.reshape(-1, n_act),
                reward.ravel(),
                stored_next.reshape(-1, row_width),
                terminated.ravel(),
            )
            obs = next_obs
            ep["err"] += info["tracking_error_m"].mean()
            ep["contact"] += info["contact"].mean()
            ep["reward"] += reward.mean()
            ep["n"] += 1
            if step >= cfg.learning_starts:
                for _ in range(cfg.updates_per_step):
                    actor_learns = step >= cfg.actor_starts and (updates + 1) % actor_every == 0
                    ep["losses"].append(
                        update(
                            cfg,
                            buffer.sample(rng, cfg.batch_size),
                            actor,
                            critics,
                            actor_t,
                            critics_t,
                            opt_a,
                            opt_c,
                            actor_learns,
                        )
                    )
                    if actor_learns and shown is not actor:
                        polyak(shown, actor, cfg.actor_average)
                    updates += 1
            if truncated.all():
                episode += 1
                losses = np.mean(ep["losses"], axis=0) if ep["losses"] else np.full(3, np.nan)
                row = {
                    "episode": episode,
                    "profile": ep["profile"],
                    "world_episodes": episode * env.n_worlds,
                    "env_steps": step + 1,
                    "transitions": (step + 1) * env.n_worlds * env.n_followers,
                    "updates": updates,
                    "wall_s": round(time.perf_counter() - t0, 2),
                    "tracking_error_m": round(ep["err"] / ep["n"], 5),
                    "collision_rate_pct": round(100 * ep["contact"] / ep["n"], 4),
                    "reward_mean": round(ep["reward"] / ep["n"], 5),
                    "critic_loss": round(losses[0], 6),
                    "actor_loss": round(losses[1], 6),
                    "q_mean": round(losses[2], 5),
                }
                if episode % cfg.val_every_episodes == 0 and step >= validates_from:
                    per_profile = validate(cfg, shown, world)
                    row.update(validation_row(per_profile, reference))
                    row["val_targets"] = targets_met(per_profile, reference)
                    if is_better(cfg.selection, row, best):
                        best = {
                            "val_score": row["val_score"],
                            "val_reward": row["val_reward"],
                            "val_targets": row["val_targets"],
                            "episode": episode,
                            "actor": copy.deepcopy(shown.state_dict()),
                        }
                if episode % cfg.log_every_episodes == 0:
                    log.writerow(row)
                    log_file.flush()
                bar.set_postfix(err=row["tracking_error_m"], coll=row["collision_rate_pct"])
                if episode % cfg.checkpoint_every_episodes == 0 and step + 1 < cfg.total_env_steps:
                    checkpoint.save(out, state(step + 1, finished=False), buffer)
                ep = episode_stats(env)
        bar.close()
    wall_s = time.perf_counter() - t0
    checkpoint.save(out, state(cfg.total_env_steps, finished=True))
    training = {
        "ddpg": cfg.to_dict(),
        "wall_s": round(wall_s, 1),
        "updates": updates,
        "episodes": episode,
        "transitions": cfg.total_env_steps * env.n_worlds * env.n_followers,
        "selected": {
            "episode": best["episode"],
            "val_score": best["val_score"],
            "val_reward": best["val_reward"],
            "val_targets": best.get("val_targets"),
            "of_profiles": len(cfg.val_profiles),
        },
        "reference_validation": validation_row(reference, reference),
    }
    if best["episode"] > 0:
        actor.load_state_dict(best["actor"])
    else:
        print(
            f"warning: no validation ran in {episode} episodes (every {cfg.val_every_episodes} "
            f"from step {validates_from}): the last actor is "
            "exported unselected",
            file=sys.stderr,
            flush=True,
        )
    diff = export_policy(
        actor,
        world,
        out,
        training,
        command,
        np.random.default_rng([cfg.seed, 2]),
        gain,
    )
    return {**training, "export_max_abs_diff": diff}
