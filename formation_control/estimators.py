"""What a follower estimates from its own measurements: its tracking error e (from the
navigator's broadcast, else from the neighbours it hears, else dead-reckoned) and the
navigator's velocity. One module for every controller and the policies' observer.

numpy only (no ROS): arrays shaped (W, F, ...), one row per follower controlled here.
"""

from __future__ import annotations

import numpy as np

from sim_world.sensing import Measurements


def neighbour_error(
    m: Measurements,
    slots_m: np.ndarray,
    formation_slots_m: np.ndarray,
    navigator_beyond_m: float | None = None,
) -> np.ndarray:
    """e_i from the heard followers j, taking each on its slot:
    p_i - p_0 - eta_i ~ eta_j - eta_i - r_ij,
    with r_ij = p_j - p_i from range and bearing (follower frame, turned by the own heading),
    averaged over the heard j. ``slots_m`` (F, 2) the own slots, ``formation_slots_m`` (K, 2)
    every follower's slot by agent id (agent j + 1 has row j): each follower knows the formation.
    ``navigator_beyond_m``: the navigator is known to be at least this far (the connection zone,
    while it is not heard); a j whose estimate puts it nearer is not on its slot and is left out
    (two lost followers that hear only each other would otherwise each take the other to be on
    its slot and its own error to be 0). (W, F, 2); nan where none is heard (or kept)."""
    k = min(m.range_m.shape[-1] - 1, len(formation_slots_m))
    r_ij = m.agent_offsets_m()[..., 1 : k + 1, :]  # (W, F, k, 2)
    each = formation_slots_m[None, None, :k] - slots_m[None, :, None, :] - r_ij  # (W, F, k, 2)
    heard = m.in_range[..., 1 : k + 1]  # (W, F, k)
    if navigator_beyond_m is not None:  # |p_i - p_0| = |e_i + eta_i| >= the zone
        heard = heard & (
            np.linalg.norm(each + slots_m[None, :, None, :], axis=-1) >= navigator_beyond_m
        )
    n = heard.sum(axis=-1)[..., None]  # (W, F, 1)
    total = np.where(heard[..., None], each, 0.0).sum(axis=-2)
    return np.where(n > 0, total / np.maximum(n, 1), np.nan)


def within_reach(
    e_m: np.ndarray, slots_m: np.ndarray, anchor_m: np.ndarray, reach_m: np.ndarray
) -> np.ndarray:
    """``e_m`` (W, F, 2) moved the least so that the navigator it implies lies within
    ``reach_m`` (W, F) of where it was last known to be, ``anchor_m`` (W, F, 2) (as p_i - p_0,
    in the follower's dead-reckoned frame). (W, F, 2)"""
    off = e_m + slots_m - anchor_m  # (W, F, 2)
    dist = np.linalg.norm(off, axis=-1)  # (W, F)
    scale = np.where(dist > reach_m, reach_m / np.maximum(dist, 1e-12), 1.0)[..., None]
    return anchor_m + scale * off - slots_m


def outside_zone(e_m: np.ndarray, slots_m: np.ndarray, zone_m: float) -> np.ndarray:
    """``e_m`` (W, F, 2) moved the least so that the navigator it implies, p_0 = p_i - eta_i - e_i,
    lies at least ``zone_m`` from the follower: radially out from the follower (along the slot's
    direction where e_i = -eta_i puts it on the follower). (W, F, 2)"""
    rel = e_m + slots_m  # (W, F, 2) p_i - p_0
    dist = np.linalg.norm(rel, axis=-1, keepdims=True)  # (W, F, 1)
    slot_dir = slots_m / np.maximum(np.linalg.norm(slots_m, axis=-1, keepdims=True), 1e-12)
    direction = np.where(dist > 1e-9, rel / np.maximum(dist, 1e-12), slot_dir)
    return np.where(dist >= zone_m, e_m, zone_m * direction - slots_m)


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
        navigator_beyond_m: float | None = None,
        navigator_speed_mps: float | None = None,
    ) -> None:
        """``slots_m`` (F, 2) the slots of the followers controlled here; ``formation_slots_m``
        (K, 2) every follower's slot by robot index (``FormationSetup``);
        ``navigator_beyond_m``: the connection zone, if a navigator not heard is known to be
        beyond it (else None: not heard says nothing about where it is, as with a lossy radio);
        ``navigator_speed_mps``: the navigator's top speed, if a dead-reckoned estimate is kept
        within its reach (else None)."""
        self.dt_s, self.slots_m = dt_s, slots_m
        self.navigator_beyond_m = navigator_beyond_m
        self.navigator_speed_mps = navigator_speed_mps
        self.formation_slots_m = np.asarray(formation_slots_m, dtype=float)
        self.nav_velocity = NavigatorVelocityEstimator(dt_s, nav_velocity_filter)
        self._e_est: np.ndarray | None = None  # the last estimate (dead reckoning starts there)
        # where the navigator was last known to be, as p_i - p_0 (W, F, 2), and since when [s]
        self._anchor_m: np.ndarray | None = None
        self._alone_s: np.ndarray | None = None  # (W, F)

    def reset(self) -> None:
        self.nav_velocity.reset()
        self._e_est = self._anchor_m = self._alone_s = None

    def estimate(self, m: Measurements) -> np.ndarray:
        """Measured e where the navigator is heard; else the neighbours' estimate
        (``neighbour_error``); else dead reckoning from the last estimate:
        e += dt (own velocity - estimated navigator velocity). With ``navigator_beyond_m``, an
        estimate that puts the unheard navigator inside the zone is moved out to its edge
        (``outside_zone``): a follower lost behind obstacles keeps closing on it at speed
        instead of settling where its stale estimate says the slot is. (W, F, 2)

        With ``navigator_speed_mps`` the dead-reckoned estimate stays within the navigator's
        reach: no farther from where it was last known (heard, or from the neighbours) than its
        top speed times the time since. Moving the estimate out to the zone's edge would
        otherwise push it ahead of a follower driving away from the navigator, and the follower
        would chase that phantom at full speed for good.

        Only the navigator's own measurement feeds the navigator velocity estimate: the
        neighbours' estimate is off by their own tracking errors, ~1 m."""
        e = m.relative_to_navigator() - self.slots_m
        v0 = self.nav_velocity.update(e, m)
        if np.isfinite(e).all():  # every follower hears the navigator (the usual case)
            self._e_est = e
            self._anchor_m, self._alone_s = None, None
            return e
        own = m.own_velocity_mps()
        if self._e_est is None:
            self._e_est = np.zeros_like(e)  # followers start on their slots
        else:
            self._e_est = self._e_est + self.dt_s * (own - v0)
        if self._anchor_m is None:
            self._anchor_m, self._alone_s = self._e_est + self.slots_m, np.zeros(e.shape[:-1])
        else:  # the follower moved, the navigator's last known place did not
            self._anchor_m = self._anchor_m + self.dt_s * own
            self._alone_s = self._alone_s + self.dt_s
        heard = np.isfinite(e)
        fallback = np.where(
            heard,
            e,
            neighbour_error(m, self.slots_m, self.formation_slots_m, self.navigator_beyond_m),
        )
        known = np.isfinite(fallback)
        est = np.where(known, fallback, self._e_est)
        if self.navigator_beyond_m is not None:
            est = np.where(heard, est, outside_zone(est, self.slots_m, self.navigator_beyond_m))
        if self.navigator_speed_mps is not None:
            reach_m = self.navigator_speed_mps * self._alone_s
            est = np.where(known, est, within_reach(est, self.slots_m, self._anchor_m, reach_m))
        self._anchor_m = np.where(known, est + self.slots_m, self._anchor_m)
        self._alone_s = np.where(known[..., 0], 0.0, self._alone_s)
        self._e_est = est
        return est
