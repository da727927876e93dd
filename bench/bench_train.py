"""Training figures on this machine: env steps/s, time per DDPG update and updates/s with 1
and 2 torch threads, and the whole loop's rate. Run alone (nothing else on the cores)."""

from __future__ import annotations

import argparse
import copy
import json
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from formation_control.training.buffer import ReplayBuffer
from formation_control.training.config import DDPGConfig
from formation_control.training.env import FormationVecEnv
from formation_control.training.networks import Actor, Critic
from formation_control.training.train import ddpg_update, train
from sim_world.params import WorldParams
from sim_world.threads import set_kernel_threads


def env_rate(cfg: DDPGConfig, threads: int, steps: int) -> float:
    set_kernel_threads(threads)
    env = FormationVecEnv(WorldParams(), cfg.env, 0)
    env.reset()
    act = np.zeros((cfg.env.n_worlds, 4, 2))
    env.step(act)
    t0 = time.perf_counter()
    for _ in range(steps):
        env.step(act)
    return steps / (time.perf_counter() - t0)


def update_time_s(cfg: DDPGConfig, threads: int, n: int) -> float:
    torch.set_num_threads(threads)
    width = FormationVecEnv(WorldParams(), cfg.env, 0).obs_width
    actor, critic = Actor(width, cfg.hidden, cfg.head), Critic(width, cfg.hidden)
    actor_t, critic_t = copy.deepcopy(actor), copy.deepcopy(critic)
    opt_a, opt_c = torch.optim.Adam(actor.parameters()), torch.optim.Adam(critic.parameters())
    rng = np.random.default_rng(0)
    buf = ReplayBuffer(100_000, width, 2)
    buf.add(
        rng.normal(size=(100_000, width)).astype(np.float32),
        rng.uniform(-1, 1, (100_000, 2)),
        rng.normal(size=100_000),
        rng.normal(size=(100_000, width)).astype(np.float32),
        np.zeros(100_000),
    )

    def update() -> None:
        batch = buf.sample(rng, cfg.batch_size)
        ddpg_update(cfg, batch, actor, (critic,), actor_t, (critic_t,), opt_a, opt_c)

    for _ in range(20):  # warm-up
        update()
    t0 = time.perf_counter()
    for _ in range(n):
        update()
    return (time.perf_counter() - t0) / n


def loop_rate(cfg: DDPGConfig, threads: int, steps: int) -> float:
    with tempfile.TemporaryDirectory() as tmp:
        run = replace(
            cfg, total_env_steps=steps, learning_starts=50, actor_starts=50, threads=threads
        )
        t0 = time.perf_counter()
        train(run, Path(tmp), progress=False)
        return steps / (time.perf_counter() - t0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--json", help="write the figures to this file")
    args = parser.parse_args()
    cfg = DDPGConfig()
    per_step = cfg.env.n_worlds * WorldParams().n_followers
    figures = {}
    print(
        f"DDPG defaults: {cfg.env.n_worlds} worlds x 4 followers = {per_step} transitions "
        f"per env step, batch {cfg.batch_size}, {cfg.updates_per_step} update per env step"
    )
    for threads in (1, 2):
        env = env_rate(cfg, threads, 500)
        upd = update_time_s(cfg, threads, 300)
        loop = loop_rate(cfg, threads, 1500)
        figures[f"threads_{threads}"] = {
            "env_steps_per_s": env,
            "transitions_per_s": env * per_step,
            "update_ms": 1e3 * upd,
            "updates_per_s": 1 / upd,
            "loop_env_steps_per_s": loop,
        }
        print(
            f"threads {threads}: env {env:7.0f} steps/s ({env * per_step:8.0f} transitions/s)   "
            f"update {1e3 * upd:6.2f} ms ({1 / upd:5.0f} updates/s)   "
            f"whole loop {loop:5.1f} env steps/s"
        )
    if args.json:
        Path(args.json).write_text(json.dumps(figures, indent=2, sort_keys=True) + "\n")


if __name__ == "__main__":
    main()
