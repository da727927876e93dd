"""What a follower estimates from its own measurements: its tracking error e (from the
navigator's broadcast, else from the neighbours it hears, else dead-reckoned) and the
navigator's velocity. One module for every controller and the policies' observer.

numpy only (no ROS): arrays shaped (W, F, ...), one row per follower controlled here.
"""

from __future__ import annotations

import numpy as np

from sim_world.sensing import Measurements


def neighbour_error(
    m: Measurements, slots_m: np.ndarray, formation_slots_m: np.ndarray
) -> np.ndarray:
    """e_i from the heard followers j, taking each on its slot:
    p_i - p_0 - eta_i ~ eta_j - eta_i - r_ij,
    with r_ij = p_j - p_i from range and bearing (follower frame, turned by the own heading),
    averaged over the heard j. ``slots_m`` (F, 2) the own slots, ``formation_slots_m`` (K, 2)
    every follower's slot by agent id (agent j + 1 has row j): each follower knows the formation.
    (W, F, 2); nan where none is heard."""
    k = min(m.range_m.shape[-1] - 1, len(formation_slots_m))
    r_ij = m.agent_offsets_m()[..., 1 : k + 1, :]  # (W, F, k, 2)
    each = formation_slots_m[None, None, :k] - slots_m[None, :, None, :] - r_ij  # (W, F, k, 2)
    heard = m.in_range[..., 1 : k + 1]  # (W, F, k)
    n = heard.sum(axis=-1)[..., None]  # (W, F, 1)
    total = np.where(heard[..., None], each, 0.0).sum(axis=-2)
    return np.where(n > 0, total / np.maximum(n, 1), np.nan)


class NavigatorVelocityEstimator:
    """EMA of v_0 = v_i u(alpha_i) - de/dt, from one follower's own measurements."""

    def __init__(self, dt_s: float, weight: float) -> None:
        self.dt_s, self.weight = dt_s, weight
        self._prev_e: np.ndarray | None = None
        self._prev_own: np.ndarray | None = None
        self.estimate_mps: np.ndarray | None = None

    def reset(self) -> None:
        self._prev_e = self._prev_own = self.estimate_mps = None

    def update(self, e_m: np.ndarray, m: Measurements) -> np.ndarray:
        """``e_m`` (W, F, 2) measured tracking error (nan = not heard). Returns (W, F, 2)."""
        own = m.own_velocity_mps()
        if self.estimate_mps is None:
            self.estimate_mps = np.zeros_like(e_m)
        elif self._prev_e is not None:
            sample = self._prev_own - (e_m - self._prev_e) / self.dt_s
            ok = np.isfinite(sample)
            self.estimate_mps = np.where(
                ok,
                self.estimate_mps + self.weight * (sample - self.estimate_mps),
                self.estimate_mps,
            )
        self._prev_e, self._prev_own = e_m, own
        return self.estimate_mps


class ErrorEstimator:
    """e of the followers controlled here, step by step (it carries the dead-reckoned estimate)."""

    def __init__(
        self,
        dt_s: float,
        slots_m: np.ndarray,
        formation_slots_m: np.ndarray,
        nav_velocity_filter: float,
    ) -> None:
        """``slots_m`` (F, 2) the slots of the followers controlled here; ``formation_slots_m``
        (K, 2) every follower's slot by robot index (``FormationSetup``)."""
        self.dt_s, self.slots_m = dt_s, slots_m
        self.formation_slots_m = np.asarray(formation_slots_m, dtype=float)
        self.nav_velocity = NavigatorVelocityEstimator(dt_s, nav_velocity_filter)
        self._e_est: np.ndarray | None = None  # the last estimate (dead reckoning starts there)

    def reset(self) -> None:
        self.nav_velocity.reset()
        self._e_est = None

    def estimate(self, m: Measurements) -> np.ndarray:
        """Measured e where the navigator is heard; else the neighbours' estimate
        (``neighbour_error``); else dead reckoning from the last estimate:
        e += dt (own velocity - estimated navigator velocity). (W, F, 2)

        Only the navigator's own measurement feeds the navigator velocity estimate: the
        neighbours' estimate is off by their own tracking errors, ~1 m."""
        e = m.relative_to_navigator() - self.slots_m
        v0 = self.nav_velocity.update(e, m)
        if np.isfinite(e).all():  # every follower hears the navigator (the usual case)
            self._e_est = e
            return e
        if self._e_est is None:
            self._e_est = np.zeros_like(e)  # followers start on their slots
        else:
            self._e_est = self._e_est + self.dt_s * (m.own_velocity_mps() - v0)
        fallback = np.where(
            np.isfinite(e), e, neighbour_error(m, self.slots_m, self.formation_slots_m)
        )
        self._e_est = np.where(np.isfinite(fallback), fallback, self._e_est)
        return self._e_est
