"""The paper's metrics (paper-notes §7) and the robustness metrics, accumulated step by step
over a batch of episodes.

Beside the paper's four: ``obstacle_contact_pct`` and ``pair_contact_pct`` (follower-steps in
contact with an obstacle, with another follower), ``contact_onsets_per_follower_episode``
(how often a follower starts touching something: a long scrape and a brief touch count once
each) and ``clearance_p1_m`` (1st percentile over follower-steps of the distance from the
footprint to the nearest obstacle surface; 0 while in contact).
"""

from __future__ import annotations

import numpy as np

PAPER_METRIC_KEYS = (
    "tracking_error_m",
    "tracking_error_sum_m",
    "collision_rate_pct",
    "collision_free_episodes_pct",
)
METRIC_KEYS = PAPER_METRIC_KEYS + (
    "obstacle_contact_pct",
    "pair_contact_pct",
    "contact_onsets_per_follower_episode",
    "clearance_p1_m",
)
CLEARANCE_PERCENTILE = 1.0
CONTACT_OBSTACLE, CONTACT_PAIR = 1, 2  # bits of a follower's contact flags on /world/contacts


class MetricsAccumulator:
    """Accumulates ``||e_i(k)||``, contact flags and clearances of (W, F) per step.

    Tracking, contacts and clearances are counted separately (a bag pairs them from different
    topics), each over its own steps."""

    def __init__(self, n_worlds: int, n_followers: int) -> None:
        self._n_worlds, self._n_followers = n_worlds, n_followers
        self._err_sum = np.zeros(n_worlds)  # (W,) sum over steps and followers of ||e||
        self._err_steps = 0
        self._contacts = np.zeros(n_worlds, dtype=np.int64)  # (W,) follower-steps in any contact
        self._obstacle = np.zeros(
            n_worlds, dtype=np.int64
        )  # (W,) follower-steps touching an obstacle
        self._pair = np.zeros(
            n_worlds, dtype=np.int64
        )  # (W,) follower-steps touching another follower
        self._onsets = np.zeros(n_worlds, dtype=np.int64)  # (W,) starts of a contact
        self._prev = np.zeros(
            (n_worlds, n_followers), dtype=bool
        )  # (W, F) in contact at the last step
        self._contact_steps = 0
        self._clearance: list[np.ndarray] = []  # T x (W, F) float32

    def add(
        self,
        error_norm_m: np.ndarray,
        obstacle_contact: np.ndarray,
        pair_contact: np.ndarray,
        clearance_m: np.ndarray,
    ) -> None:
        """One step of the offline world: all (W, F)."""
        self.add_tracking(error_norm_m)
        self.add_contacts(obstacle_contact, pair_contact)
        self.add_clearance(clearance_m)

    def add_tracking(self, error_norm_m: np.ndarray) -> None:
        self._err_sum += error_norm_m.sum(axis=1)
        self._err_steps += 1

    def add_contacts(self, obstacle_contact: np.ndarray, pair_contact: np.ndarray) -> None:
        contact = obstacle_contact | pair_contact
        self._contacts += contact.sum(axis=1)
        self._obstacle += obstacle_contact.sum(axis=1)
        self._pair += pair_contact.sum(axis=1)
        self._onsets += (contact & ~self._prev).sum(axis=1)
        self._prev = contact.copy()
        self._contact_steps += 1

    def add_clearance(self, clearance_m: np.ndarray) -> None:
        self._clearance.append(np.maximum(clearance_m, 0.0).astype(np.float32))

    def _rates(self) -> dict[str, np.ndarray]:
        """Every metric of each episode but the clearance percentile, (W,) arrays."""
        F = self._n_followers
        err_pairs = max(self._err_steps, 1) * F
        pairs = max(self._contact_steps, 1) * F
        return {
            "tracking_error_m": self._err_sum / err_pairs,
            "tracking_error_sum_m": self._err_sum / max(self._err_steps, 1),
            "collision_rate_pct": 100.0 * self._contacts / pairs,
            "collision_free_episodes_pct": 100.0 * (self._contacts == 0),
            "obstacle_contact_pct": 100.0 * self._obstacle / pairs,
            "pair_contact_pct": 100.0 * self._pair / pairs,
            "contact_onsets_per_follower_episode": self._onsets / F,
        }

    def per_episode(self) -> dict[str, np.ndarray]:
        """Metrics of each episode, (W,) arrays."""
        clear = (
            np.stack(self._clearance)  # (T, W, F)
            if self._clearance
            else np.full((1, self._n_worlds, self._n_followers), np.nan)
        )
        return self._rates() | {
            "clearance_p1_m": np.percentile(
                clear.transpose(1, 0, 2).reshape(self._n_worlds, -1), CLEARANCE_PERCENTILE, axis=1
            ),
        }

    def result(self) -> dict[str, float]:
        """Means over the batch (all episodes have the same length); the clearance percentile is
        taken over the follower-steps of the whole batch."""
        out = {k: float(np.mean(v)) for k, v in self._rates().items()}
        clear = (
            np.concatenate([c.ravel() for c in self._clearance])
            if self._clearance
            else np.array([np.nan])
        )
        out["clearance_p1_m"] = float(np.percentile(clear, CLEARANCE_PERCENTILE))
        return {k: out[k] for k in METRIC_KEYS}
