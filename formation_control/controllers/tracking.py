"""``tracking``: drives each follower to its slot, no obstacle avoidance.

A velocity-vector law: the desired world velocity is the estimated navigator velocity plus a
correction of -e: ``k_along`` per metre along the navigator's direction of travel (the speed)
and ``k_pos`` across it (the heading), or ``k_pos`` in every direction while the navigator
seems at rest (the two are one gain by default; the unicycle closes them through different
loops); the unicycle then tracks that vector's speed and heading through its
acceleration and angular acceleration. The navigator velocity is estimated locally, from the
change of e and the follower's own odometry (a follower never learns p_0 itself), and
low-pass filtered because the process noise moves the follower ~0.1 m per step.
While the navigator is out of the connection zone, e comes from the neighbours in range, and
only with none of them heard is it dead-reckoned; an estimate that would put the navigator
inside the zone is moved out to its edge, and a dead-reckoned one is kept within the navigator's
reach (its top speed times the time since it was last known; ``formation_control/estimators.py``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from formation_control.estimators import ErrorEstimator
from sim_world.dynamics import wrap_angle
from sim_world.params import WorldParams, spec
from sim_world.sensing import Measurements


@dataclass(frozen=True)
class TrackingParams:
    """Gains of the slot-tracking law."""

    k_pos: float = spec(
        0.12,
        "Position gain: desired velocity per metre of tracking error while the navigator "
        "seems at rest; while it moves, the cross-track part (the heading turns by "
        "atan(k_pos * cross-track error / speed)) [1/s]",
        0.0,
        100.0,
    )
    k_along: float = spec(
        0.3,
        "Along-track gain while the navigator moves: desired speed change per metre of "
        "along-track error [1/s]",
        0.0,
        100.0,
    )
    k_speed: float = spec(5.0, "Speed loop gain: a = k (v_desired - v) [1/s]", 0.0, 100.0)
    k_heading: float = spec(
        1.5, "Heading gain: omega_desired = k * heading error [1/s]", 0.0, 100.0
    )
    k_yaw_rate: float = spec(
        4.0, "Yaw-rate loop gain: beta = k (omega_desired - omega) [1/s]", 0.0, 100.0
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
    navigator_beyond_zone: bool = spec(
        True,
        "A navigator not heard is beyond the connection zone: neighbour estimates and dead "
        "reckoning that put it nearer are rejected or moved out to the zone's edge (False: a "
        "lost broadcast says nothing of where the navigator is)",
    )
    navigator_within_reach: bool = spec(
        True,
        "A dead-reckoned estimate stays within the navigator's reach: no farther from where it "
        "was last known than its top speed (nav_v_max_mps) allows since (False: unbounded; "
        "with navigator_beyond_zone a lost follower may chase a phantom for good)",
    )


def error_estimator(
    world: WorldParams,
    slots_m: np.ndarray,
    formation_slots_m: np.ndarray,
    gains: TrackingParams,
) -> ErrorEstimator:
    """The e estimator of the followers with ``slots_m`` (F, 2), for these gains."""
    return ErrorEstimator(
        world.dt_s,
        slots_m,
        formation_slots_m,
        gains.nav_velocity_filter,
        world.connection_zone_m if gains.navigator_beyond_zone else None,
        world.nav_v_max_mps if gains.navigator_within_reach else None,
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


class TrackingController:
    """Slot tracking without avoidance; e from the neighbours, or dead-reckoned, while the
    navigator is not heard."""

    def __init__(
        self,
        world: WorldParams,
        slots_m: np.ndarray,
        gains: TrackingParams | None = None,
        formation_slots_m: np.ndarray | None = None,
        estimator: ErrorEstimator | None = None,
    ) -> None:
        """``slots_m`` (F, 2) the slots of the followers controlled here; ``formation_slots_m``
        (K, 2) every follower's slot by agent id, for ``neighbour_error`` (default: ``slots_m``,
        a batch that holds the whole formation). ``estimator``: one that another user steps
        (a residual policy's observer), for ``desired_velocity`` given its estimate."""
        self.world, self.slots_m = world, slots_m
        self.formation_slots_m = (
            slots_m if formation_slots_m is None else np.asarray(formation_slots_m, dtype=float)
        )
        self.gains = gains or TrackingParams()
        self.estimator = estimator or error_estimator(
            world, slots_m, self.formation_slots_m, self.gains
        )
        self.nav_velocity = self.estimator.nav_velocity

    def reset(self) -> None:
        self.estimator.reset()

    def estimate_error(self, m: Measurements) -> np.ndarray:
        """e of every follower (W, F, 2): ``estimators.ErrorEstimator``."""
        return self.estimator.estimate(m)

    def desired_velocity(
        self, m: Measurements, e_m: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Desired world velocity (W, F, 2) and the measured tracking error e (W, F, 2);
        ``e_m``: the estimator's estimate for this step, already made (it is not stepped again).

        While the navigator is not heard, e is estimated (``estimate_error``). The error is
        split along and across the navigator's estimated direction of travel: the along-track
        part changes the speed (never below 0: a unicycle that overshoots
        waits instead of turning round, which takes 15 s at 0.2 rad/s), the cross-track part
        turns the heading by at most ``max_cross_angle``.
        """
        g = self.gains
        e = self.estimate_error(m) if e_m is None else e_m
        v0 = self.nav_velocity.estimate_mps
        v0_speed = np.hypot(v0[..., 0], v0[..., 1])
        own_dir = np.stack([np.cos(m.heading_rad), np.sin(m.heading_rad)], axis=-1)
        moving = (v0_speed > g.min_nav_speed_mps)[..., None]
        along = np.where(moving, v0 / np.maximum(v0_speed, 1e-9)[..., None], own_dir)  # (W, F, 2)
        across = np.stack([-along[..., 1], along[..., 0]], axis=-1)
        e_along, e_across = np.sum(e * along, axis=-1), np.sum(e * across, axis=-1)
        direct = v0 - g.k_pos * e  # pure pursuit, used while the navigator seems at rest
        speed = np.clip(v0_speed - g.k_along * e_along, 0.0, self.world.v_max_mps)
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
