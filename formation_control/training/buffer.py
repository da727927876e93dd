"""Preallocated replay buffer (as Stable-Baselines3's): a ring of numpy arrays, one row per
follower transition, sampled uniformly with the trainer's seeded Generator; saved with the
checkpoints of a run that may be resumed."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np


class ReplayBuffer:
    def __init__(self, capacity: int, obs_width: int, act_width: int) -> None:
        self.capacity = capacity
        self.obs = np.zeros((capacity, obs_width), dtype=np.float32)  # (N, D)
        self.next_obs = np.zeros((capacity, obs_width), dtype=np.float32)  # (N, D)
        self.action = np.zeros(
            (capacity, act_width), dtype=np.float32
        )  # (N, 2) normalised to [-1, 1]
        self.reward = np.zeros(capacity, dtype=np.float32)  # (N,)
        self.terminated = np.zeros(capacity, dtype=np.float32)  # (N,) 1 = no bootstrap
        self.pos = 0
        self.full = False

    def __len__(self) -> int:
        return self.capacity if self.full else self.pos

    def add(
        self,
        obs: np.ndarray,
        action: np.ndarray,
        reward: np.ndarray,
        next_obs: np.ndarray,
        terminated: np.ndarray,
    ) -> None:
        """Add n rows: obs/next_obs (n, D), action (n, 2), reward and terminated (n,)."""
        n = len(obs)
        idx = (self.pos + np.arange(n)) % self.capacity
        self.obs[idx], self.action[idx], self.reward[idx] = obs, action, reward
        self.next_obs[idx], self.terminated[idx] = next_obs, terminated
        self.full = self.full or self.pos + n >= self.capacity
        self.pos = (self.pos + n) % self.capacity

    def sample(self, rng: np.random.Generator, batch: int) -> tuple[np.ndarray, ...]:
        idx = rng.integers(0, len(self), size=batch)
        return (
            self.obs[idx],
            self.action[idx],
            self.reward[idx],
            self.next_obs[idx],
            self.terminated[idx],
        )

    def save(self, path: Path) -> None:
        """The filled rows and the ring's position, uncompressed (``.npz``), atomically."""
        n = len(self)
        tmp = path.with_name(path.name + ".tmp.npz")
        np.savez(
            tmp,
            obs=self.obs[:n],
            next_obs=self.next_obs[:n],
            action=self.action[:n],
            reward=self.reward[:n],
            terminated=self.terminated[:n],
            pos=self.pos,
            full=self.full,
        )
        os.replace(tmp, path)

    def load(self, path: Path) -> None:
        """Refill from ``save``'s file (same capacity and widths)."""
        with np.load(path) as saved:
            n = len(saved["obs"])
            if n > self.capacity or saved["obs"].shape[1:] != self.obs.shape[1:]:
                raise ValueError(f"{path}: {saved['obs'].shape} rows do not fit this buffer")
            for name in ("obs", "next_obs", "action", "reward", "terminated"):
                getattr(self, name)[:n] = saved[name]
            self.pos, self.full = int(saved["pos"]), bool(saved["full"])
