"""``tracking``: drives each follower to its slot, no obstacle avoidance.

A velocity-vector law: the desired world velocity is the estimated navigator velocity plus
``k_pos * (-e)``; the unicycle then tracks that vector's speed and heading through its
acceleration and angular acceleration. The navigator velocity is estimated locally, from the
change of e and the follower's own odometry (a follower never learns p_0 itself), and
low-pass filtered because the process noise moves the follower ~0.1 m per step.
While the navigator is out of the connection zone, e comes from the neighbours in range
(``neighbour_error``), and only with none of them heard is it dead-reckoned.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim_world.dynamics import wrap_angle
from sim_world.params import WorldParams, spec
from sim_world.sensing import Measurements


@dataclass(frozen=True)
class TrackingParams:
    """Gains of the slot-tracking law."""

    k_pos: float = spec(
        0.15, "Position gain: desired velocity per metre of tracking error [1/s]", 0.0, 100.0
    )
    k_speed: float = spec(1.0, "Speed loop gain: a = k (v_desired - v) [1/s]", 0.0, 100.0)
    k_heading: float = spec(
        1.0, "Heading gain: omega_desired = k * heading error [1/s]", 0.0, 100.0
    )
    k_yaw_rate: float = spec(
        2.0, "Yaw-rate loop gain: beta = k (omega_desired - omega) [1/s]", 0.0, 100.0
    )
    nav_velocity_filter: float = spec(
        0.02, "EMA weight of the navigator velocity estimate per step", 0.0, 1.0
    )
    min_nav_speed_mps: float = spec(
        0.05, "Below this estimated navigator speed, pursue the slot directly [m/s]", 0.0, 10.0
    )
    max_cross_angle_rad: float = spec(
        1.0, "Largest heading offset used to close a cross-track error [rad]", 0.0, 3.2
    )


def velocity_to_inputs(
    desired_mps: np.ndarray,
    m: Measurements,
    world: WorldParams,
    gains: TrackingParams,
) -> np.ndarray:
    """Inputs [a, beta] (W, F, 2) that steer a unicycle onto a desired world velocity (W, F, 2)."""
    return steer_to_inputs(*speed_and_heading_error(desired_mps, m.heading_rad), m, world, gains)


def speed_and_heading_error(
    desired_mps: np.ndarray, heading_rad: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Speed and heading error (W, F) each of a desired world velocity (W, F, 2). A (near) zero
    velocity has no direction: its heading error is 0 (hold the heading) instead of atan2(0, 0)."""
    speed = np.hypot(desired_mps[..., 0], desired_mps[..., 1])
    err = np.where(
        speed > 1e-6,
        wrap_angle(np.arctan2(desired_mps[..., 1], desired_mps[..., 0]) - heading_rad),
        0.0,
    )
    return speed, err


def steer_to_inputs(
    speed_mps: np.ndarray,
    heading_error_rad: np.ndarray,
    m: Measurements,
    world: WorldParams,
    gains: TrackingParams,
) -> np.ndarray:
    """Inputs [a, beta] (W, F, 2) for a desired speed and heading error (W, F) each; the heading
    is steered even at zero speed (a robot stopped before an obstacle still turns away)."""
    err = heading_error_rad
    speed = np.minimum(speed_mps, world.v_max_mps) * np.maximum(
        np.cos(err), 0.0
    )  # turn on the spot when facing away
    omega_d = np.clip(gains.k_heading * err, -world.omega_max_radps, world.omega_max_radps)
    accel = gains.k_speed * (speed - m.speed_mps)
    beta = gains.k_yaw_rate * (omega_d - m.yaw_rate_radps)
    return np.stack([accel, beta], axis=-1)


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
    world_bearing = (
        m.bearing_rad[..., 1 : k + 1] + m.heading_rad[..., None]
    )  # (W, F, k) bearing to agent j
    r = m.range_m[..., 1 : k + 1]
    r_ij = np.stack(
        [r * np.cos(world_bearing), r * np.sin(world_bearing)], axis=-1
    )  # (W, F, k, 2)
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
        own = m.speed_mps[..., None] * np.stack(
            [np.cos(m.heading_rad), np.sin(m.heading_rad)], axis=-1
        )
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


class TrackingController:
    """Slot tracking without avoidance; e from the neighbours, or dead-reckoned, while the
    navigator is not heard."""

    def __init__(
        self,
        world: WorldParams,
        slots_m: np.ndarray,
        gains: TrackingParams | None = None,
        formation_slots_m: np.ndarray | None = None,
    ) -> None:
        """``slots_m`` (F, 2) the slots of the followers controlled here; ``formation_slots_m``
        (K, 2) every follower's slot by agent id, for ``neighbour_error`` (default: ``slots_m``,
        a batch that holds the whole formation)."""
        self.world, self.slots_m = world, slots_m
        self.formation_slots_m = (
            slots_m if formation_slots_m is None else np.asarray(formation_slots_m, dtype=float)
        )
        self.gains = gains or TrackingParams()
        self.nav_velocity = NavigatorVelocityEstimator(world.dt_s, self.gains.nav_velocity_filter)
        self._e_est: np.ndarray | None = (
            None  # the last estimate of e (dead reckoning starts from it)
        )

    def reset(self) -> None:
        self.nav_velocity.reset()
        self._e_est = None

    def estimate_error(self, m: Measurements) -> np.ndarray:
        """Measured e where the navigator is heard; else the neighbours' estimate
        (``neighbour_error``); else dead reckoning from the last estimate:
        e += dt (own velocity - estimated navigator velocity). (W, F, 2)

        Only the navigator's own measurement feeds the navigator velocity estimate: the
        neighbours' estimate is off by their own tracking errors, ~1 m."""
        e = m.relative_to_navigator() - self.slots_m
        v0 = self.nav_velocity.update(e, m)
        if np.isfinite(
            e
        ).all():  # every follower hears the navigator (the usual case): nothing to estimate
            self._e_est = e
            return e
        if self._e_est is None:
            self._e_est = np.zeros_like(e)  # followers start on their slots
        else:
            own = m.speed_mps[..., None] * np.stack(
                [np.cos(m.heading_rad), np.sin(m.heading_rad)], axis=-1
            )
            self._e_est = self._e_est + self.world.dt_s * (own - v0)
        fallback = np.where(
            np.isfinite(e), e, neighbour_error(m, self.slots_m, self.formation_slots_m)
        )
        self._e_est = np.where(np.isfinite(fallback), fallback, self._e_est)
        return self._e_est

    def desired_velocity(self, m: Measurements) -> tuple[np.ndarray, np.ndarray]:
        """Desired world velocity (W, F, 2) and the measured tracking error e (W, F, 2).

        While the navigator is not heard, e is estimated (``estimate_error``). The error is
        split along and across the navigator's estimated direction of travel: the along-track
        part changes the speed (never below 0: a unicycle that overshoots
        waits instead of turning round, which takes 15 s at 0.2 rad/s), the cross-track part
        turns the heading by at most ``max_cross_angle``.
        """
        g = self.gains
        e = self.estimate_error(m)
        v0 = self.nav_velocity.estimate_mps
        v0_speed = np.hypot(v0[..., 0], v0[..., 1])
        own_dir = np.stack([np.cos(m.heading_rad), np.sin(m.heading_rad)], axis=-1)
        moving = (v0_speed > g.min_nav_speed_mps)[..., None]
        along = np.where(moving, v0 / np.maximum(v0_speed, 1e-9)[..., None], own_dir)  # (W, F, 2)
        across = np.stack([-along[..., 1], along[..., 0]], axis=-1)
        e_along, e_across = np.sum(e * along, axis=-1), np.sum(e * across, axis=-1)
        direct = v0 - g.k_pos * e  # pure pursuit, used while the navigator seems at rest
        speed = np.clip(v0_speed - g.k_pos * e_along, 0.0, self.world.v_max_mps)
        turn = np.clip(
            np.arctan2(-g.k_pos * e_across, np.maximum(speed, g.min_nav_speed_mps)),
            -g.max_cross_angle_rad,
            g.max_cross_angle_rad,
        )
        c, s = np.cos(turn), np.sin(turn)
        heading = np.stack(
            [c * along[..., 0] - s * along[..., 1], s * along[..., 0] + c * along[..., 1]], axis=-1
        )
        framed = np.maximum(speed, 1e-3)[..., None] * heading
        return np.where(moving, framed, direct), e

    def act(self, m: Measurements) -> np.ndarray:
        desired, _ = self.desired_velocity(m)
        return velocity_to_inputs(desired, m, self.world, self.gains)
