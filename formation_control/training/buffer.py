"""Preallocated replay buffer (as Stable-Baselines3's): a ring of numpy arrays, one row per
follower transition, sampled uniformly with the trainer's seeded Generator."""

from __future__ import annotations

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
