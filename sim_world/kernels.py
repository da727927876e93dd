"""Jitted fast paths of the world step (numba), one pass each where numpy needs many.

Each follows its numpy specification operation for operation, so results are bit-identical:
``follower_step`` = ``dynamics.clip_inputs`` -> ``unicycle_step`` -> ``+ process_noise`` ->
``apply_limits``; ``resolve_contacts`` = ``contact.resolve_contacts``; ``measure_agents`` =
``sensing.measure_agents`` with the noise scaled inside; ``navigator_advance`` =
``navigator.navigator_step`` + ``goal_reached`` + ``scenario.next_goal``; ``respawn_obstacles`` =
``scenario.outside_square`` + ``respawn_obstacle`` per obstacle out, drawing from each world's
Generator (``bitgen``). Distances are the world's ``dynamics.distance`` and bearings its own
``atan2`` (``sim_world/atan2.py``): the very functions the specifications apply, jitted here.
The tests compare each kernel with its specification. Kept apart from those modules so the
controllers, which import them, never load numba.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from sim_world import atan2, bitgen, scenario
from sim_world.contact import CONTACT_TOLERANCE_M
from sim_world.dynamics import V, X, Y, distance
from sim_world.jit_cache import drop_stale_caches
from sim_world.params import WorldParams

drop_stale_caches(__file__)

_TWO_PI = 2.0 * math.pi
_distance = numba.njit(cache=True, inline="always")(distance)
_atan2_reduced = numba.njit(cache=True, inline="always")(atan2.reduced)
_atan2_quadrant = numba.njit(cache=True, inline="always")(atan2.quadrant)


@numba.njit(cache=True, inline="always")
def atan2_jit(y, x):  # pragma: no cover - jit
    """``atan2.atan2`` jitted (the lidar's too): its two steps, as it composes them."""
    hi, lo = _atan2_reduced(abs(x), abs(y))
    return _atan2_quadrant(hi, lo, y, x)


_DEG_TO_RAD = math.pi / 180.0  # math.radians's factor (CPython: x * (pi / 180))


@numba.njit(cache=True, inline="always")
def mod_two_pi(r):  # pragma: no cover - jit
    """``np.mod(r, 2 pi)`` (Python's float %) bit for bit, without its ``fmod`` where r is
    within a period of [0, 2 pi), the world's every case, as ``fmod`` costs more than the rest
    of a kernel's arithmetic: there the mod is r itself (+ 0.0: -0 gives +0, as np.mod),
    r - 2 pi (exact by Sterbenz's lemma, fmod's own result) or r + 2 pi (fmod's r, then
    np.mod's sign fix). The lidar's too."""
    if 0.0 <= r < _TWO_PI:
        return r + 0.0
    if _TWO_PI <= r < 2.0 * _TWO_PI:
        return r - _TWO_PI
    if -_TWO_PI < r < 0.0:
        return r + _TWO_PI
    return r % _TWO_PI  # NaN and infinities included


@numba.njit(cache=True, inline="always")
def _wrap(angle):  # pragma: no cover - jit
    """``dynamics.wrap_angle`` bit for bit: pi - mod(pi - angle, 2 pi)."""
    return math.pi - mod_two_pi(math.pi - angle)


@numba.njit(cache=True, inline="always")
def _chord(v, omega, dt):  # pragma: no cover - jit
    """``unicycle_step``'s chord v dt sinc(omega dt / 2) and half turn omega dt / 2, in
    numpy's operation order (np.sinc's eps at 0)."""
    half_turn = 0.5 * omega * dt
    arg = math.pi * (half_turn / math.pi)  # np.sinc's argument
    if arg == 0.0:
        arg = 2.220446049250313e-16  # np.sinc's eps
    return v * dt * (math.sin(arg) / arg), half_turn


@numba.njit(parallel=True, cache=True)
def _advance_kernel(
    state, accel, normal, std, dt, a_max, beta_max, v_max, omega_max, out
):  # pragma: no cover - jit
    """``follower_step`` element by element, in numpy's operation order (bit for bit)."""
    n_worlds, n_robots = state.shape[:2]
    for w in numba.prange(n_worlds):
        for i in range(n_robots):
            x, y, v, alpha, omega = (
                state[w, i, 0],
                state[w, i, 1],
                state[w, i, 2],
                state[w, i, 3],
                state[w, i, 4],
            )
            a = min(max(accel[w, i, 0], -a_max), a_max)
            beta = min(max(accel[w, i, 1], -beta_max), beta_max)
            chord, half_turn = _chord(v, omega, dt)
            mid = alpha + half_turn
            wx, wy = normal[w, i, 0] * std[0], normal[w, i, 1] * std[1]
            c, s = math.cos(alpha), math.sin(alpha)
            nx = x + chord * math.cos(mid) + (c * wx - s * wy)
            ny = y + chord * math.sin(mid) + (s * wx + c * wy)
            nv = v + dt * a + normal[w, i, 2] * std[2]
            na = alpha + dt * omega + normal[w, i, 3] * std[3]
            no = omega + dt * beta + normal[w, i, 4] * std[4]
            out[w, i, 0], out[w, i, 1] = nx, ny
            out[w, i, 2] = min(max(nv, 0.0), v_max)
            out[w, i, 3] = _wrap(na)
            out[w, i, 4] = min(max(no, -omega_max), omega_max)


@numba.njit(cache=True)
def first_nan(values):  # pragma: no cover - jit
    """(world, follower) of the first NaN in ``values`` (W, F, K), or (-1, -1): one loop, where
    ``np.isnan(...).any()`` cost a 1-world step 12 %."""
    for w in range(values.shape[0]):
        for f in range(values.shape[1]):
            for k in range(values.shape[2]):
                if math.isnan(values[w, f, k]):
                    return w, f
    return -1, -1


def follower_step(
    state: np.ndarray,
    accel: np.ndarray,
    noise_std: np.ndarray,
    normal: np.ndarray,
    dt_s: float,
    a_max: float,
    beta_max: float,
    v_max: float,
    omega_max: float,
) -> np.ndarray:
    """One world step of the followers in one pass: ``clip_inputs`` -> ``unicycle_step`` ->
    ``+ process_noise`` -> ``apply_limits``, exactly as those functions compose (they are its
    specification and the test's reference). ``state`` (W, F, 5), ``accel`` (W, F, 2),
    ``noise_std`` (5,), ``normal`` (W, F, 5) standard normal draws. Returns the new state."""
    out = np.empty_like(state)
    _advance_kernel(
        np.asarray(state, dtype=np.float64),
        np.asarray(accel, dtype=np.float64),
        np.asarray(normal, dtype=np.float64),
        np.asarray(noise_std, dtype=np.float64),
        float(dt_s),
        float(a_max),
        float(beta_max),
        float(v_max),
        float(omega_max),
        out,
    )
    return out


@numba.njit(cache=True, inline="always")
def _push_world(pos, discs, radius, body_r, pairs, state, flags, w):  # pragma: no cover - jit
    """Move each ``pos[w, i]`` (W, F, 2) of world ``w`` out of the discs ``k`` it overlaps (by
    more than ``CONTACT_TOLERANCE_M``, as ``contact.resolve_contacts``) by ``scale * normal *
    (reach - dist)`` summed over them, the normal being the offset over its length, or backward
    where the centres coincide. Obstacles (``discs`` (W, O, 2), ``radius`` (W, O)): reach =
    radius + body_r, absent where the radius is 0. Pairs (``pairs``, ``discs`` = ``pos``
    before): the other followers, reach = 2 body_r, half the depth each. The distance is
    skipped where one offset alone reaches, as it is >= each offset."""
    n_robots = flags.shape[1]
    n_discs = discs.shape[1]
    scale = 0.5 if pairs else 1.0
    for i in range(n_robots):
        push_x = push_y = 0.0
        any_hit = False
        for k in range(n_discs):
            if pairs:
                if k == i:
                    continue
                reach = 2.0 * body_r
            else:
                if not radius[w, k] > 0.0:
                    continue
                reach = radius[w, k] + body_r
            dx, dy = pos[w, i, 0] - discs[w, k, 0], pos[w, i, 1] - discs[w, k, 1]
            if abs(dx) >= reach or abs(dy) >= reach:
                continue
            d = _distance(dx, dy)
            if not d < reach - CONTACT_TOLERANCE_M:
                continue
            any_hit = True
            if d > 1e-12:
                nx, ny = dx / d, dy / d
            else:  # backward
                nx, ny = -math.cos(state[w, i, 3]), -math.sin(state[w, i, 3])
            depth = reach - d
            push_x += scale * nx * depth
            push_y += scale * ny * depth
        pos[w, i, 0] += push_x
        pos[w, i, 1] += push_y
        flags[w, i] = any_hit


@numba.njit(parallel=True, cache=True)
def _contacts_kernel(state, centres, radius, body_r, obstacle, pair):  # pragma: no cover - jit
    """Per world: the obstacle pushes, then the pair pushes from the positions after them,
    written back to ``state`` with the speed of every follower in contact zeroed."""
    n_worlds, n_robots = obstacle.shape
    pos = np.empty((n_worlds, n_robots, 2))
    pushed = np.empty((n_worlds, n_robots, 2))
    for w in numba.prange(n_worlds):
        for i in range(n_robots):
            pos[w, i, 0], pos[w, i, 1] = state[w, i, X], state[w, i, Y]
        _push_world(pos, centres, radius, body_r, False, state, obstacle, w)
        for i in range(n_robots):
            pushed[w, i, 0], pushed[w, i, 1] = pos[w, i, 0], pos[w, i, 1]
        _push_world(pos, pushed, radius, body_r, True, state, pair, w)
        for i in range(n_robots):
            state[w, i, X], state[w, i, Y] = pos[w, i, 0], pos[w, i, 1]
            if obstacle[w, i] or pair[w, i]:
                state[w, i, V] = 0.0


def resolve_contacts(
    state: np.ndarray,
    obs_centre_m: np.ndarray,
    obs_radius_m: np.ndarray,
    body_radius_m: float,
) -> tuple[np.ndarray, np.ndarray]:
    """``contact.resolve_contacts``: in place on ``state`` (W, F, 5); returns the contact flags
    (W, F) with an obstacle and with another follower. ``obs_centre_m`` (W, O, 2),
    ``obs_radius_m`` (W, O) (0 = absent)."""
    W, F = state.shape[:2]
    obstacle, pair = np.empty((W, F), dtype=bool), np.empty((W, F), dtype=bool)
    _contacts_kernel(
        state,
        np.asarray(obs_centre_m, dtype=np.float64),
        np.asarray(obs_radius_m, dtype=np.float64),
        float(body_radius_m),
        obstacle,
        pair,
    )
    return obstacle, pair


@numba.njit(parallel=True, cache=True)
def _agents_kernel(
    nav,
    followers,
    heading,
    zone,
    range_std,
    bearing_std,
    noise,
    out_range,
    out_bearing,
    out_in_range,
    out_broadcast,
    out_valid,
    pair,
):  # pragma: no cover - jit
    """``sensing.measure_agents`` element by element, in numpy's operation order: the offset
    b - a to every agent b from follower a (the navigator is agent 0), and the broadcast
    from the navigator to the follower. What a - b shares with b - a is taken once: a - b is
    exactly -(b - a) (+0 where they are equal), and the distance and ``atan2.reduced`` read only
    magnitudes, so the pair's distance and reduced angle serve both ends (``pair`` (W, F, F, 3):
    scratch for them), and the navigator's serve the broadcast."""
    n_worlds, n_followers = heading.shape
    n_agents = n_followers + 1
    for w in numba.prange(n_worlds):
        for f in range(n_followers):
            x, y = followers[w, f, 0], followers[w, f, 1]
            nav_hi = nav_lo = 0.0
            for b in range(n_agents):
                if b == f + 1:  # its own entry
                    out_range[w, f, b] = out_bearing[w, f, b] = math.nan
                    out_in_range[w, f, b] = False
                    continue
                if b == 0:
                    dx, dy = nav[w, 0] - x, nav[w, 1] - y
                else:
                    dx, dy = followers[w, b - 1, 0] - x, followers[w, b - 1, 1] - y
                if 0 < b < f + 1:  # follower b - 1 took this pair's: the same
                    d, hi, lo = pair[w, b - 1, f, 0], pair[w, b - 1, f, 1], pair[w, b - 1, f, 2]
                else:
                    d = _distance(dx, dy)
                    hi, lo = _atan2_reduced(abs(dx), abs(dy))
                    if b > f + 1:
                        pair[w, f, b - 1, 0], pair[w, f, b - 1, 1] = d, hi
                        pair[w, f, b - 1, 2] = lo
                    else:
                        nav_hi, nav_lo = hi, lo
                out_in_range[w, f, b] = d <= zone
                out_range[w, f, b] = d + range_std * noise[w, f, b]
                a = (
                    _atan2_quadrant(hi, lo, dy, dx)
                    - heading[w, f]
                    + bearing_std * noise[w, f, n_agents + b]
                )
                out_bearing[w, f, b] = _wrap(a)
            dx, dy = x - nav[w, 0], y - nav[w, 1]
            a = _atan2_quadrant(nav_hi, nav_lo, dy, dx) + bearing_std * noise[w, f, 2 * n_agents]
            out_broadcast[w, f] = _wrap(a)
            # the navigator's distance: that of (-dx, -dy) is that of (dx, dy), bit for bit
            out_valid[w, f] = out_in_range[w, f, 0]


def measure_agents(
    nav_m: np.ndarray,
    followers_m: np.ndarray,
    follower_heading_rad: np.ndarray,
    connection_zone_m: float,
    range_noise_std_m: float,
    bearing_noise_std_rad: float,
    normal: np.ndarray,
) -> dict[str, np.ndarray]:
    """``sensing.measure_agents`` with the noise scaled here: range/bearing of every agent seen
    from each follower, and the navigator's broadcast.

    ``nav_m`` (W, 2), ``followers_m`` (W, F, 2), ``follower_heading_rad`` (W, F); ``normal``
    (W, F, 2N + 1) standard normal draws: N for the ranges, N for the bearings, one for the
    broadcast.
    """
    W, F = follower_heading_rad.shape
    out = {
        "range_m": np.empty((W, F, F + 1)),
        "bearing_rad": np.empty((W, F, F + 1)),
        "in_range": np.empty((W, F, F + 1), dtype=bool),
        "broadcast_bearing_rad": np.empty((W, F)),
        "broadcast_valid": np.empty((W, F), dtype=bool),
    }
    _agents_kernel(
        np.asarray(nav_m, dtype=np.float64),
        np.asarray(followers_m, dtype=np.float64),
        np.asarray(follower_heading_rad, dtype=np.float64),
        float(connection_zone_m),
        float(range_noise_std_m),
        float(bearing_noise_std_rad),
        np.asarray(normal, dtype=np.float64),
        *out.values(),
        np.empty((W, F, F, 3)),
    )
    return out


@numba.njit(cache=True)
def _respawn_kernel(
    centres, radii, nav, followers, bitgens, half_width, r_min, r_max, ahead_m, d_risk, max_tries
):  # pragma: no cover - jit
    """``outside_square``, then ``respawn_obstacle`` for each obstacle out, in (world, obstacle)
    order, draw for draw from each world's scenario stream (``bitgens`` (W, 2), addresses), in
    place on ``centres`` (W, O, 2) and ``radii`` (W, O). Returns -1, or the world where no
    obstacle fits ``max_tries`` draws."""
    n_worlds, n_obs = radii.shape
    for w in range(n_worlds):
        for o in range(n_obs):
            off = max(abs(centres[w, o, 0] - nav[w, 0]), abs(centres[w, o, 1] - nav[w, 1]))
            if not (radii[w, o] > 0.0 and off > half_width):
                continue
            ux, uy = math.cos(nav[w, 3]), math.sin(nav[w, 3])  # only here: respawns are rare
            found = False
            for _ in range(max_tries):
                r = bitgen.uniform(bitgens[w], r_min, r_max)
                ox = bitgen.uniform(bitgens[w], -half_width, half_width)
                oy = bitgen.uniform(bitgens[w], -half_width, half_width)
                if ox * ux + oy * uy < ahead_m:
                    continue
                cx, cy = nav[w, 0] + ox, nav[w, 1] + oy
                found = True
                for k in range(followers.shape[1]):
                    d = _distance(followers[w, k, 0] - cx, followers[w, k, 1] - cy)
                    if d - r < d_risk:
                        found = False
                        break
                if found:
                    centres[w, o, 0], centres[w, o, 1], radii[w, o] = cx, cy, r
                    break
            if not found:
                return w
    return -1


def respawn_obstacles(
    params: WorldParams,
    bitgens: np.ndarray,
    centres_m: np.ndarray,
    radii_m: np.ndarray,
    nav_state: np.ndarray,
    followers_m: np.ndarray,
) -> None:
    """In place on ``centres_m`` (W, O, 2) and ``radii_m`` (W, O): every present obstacle whose
    centre left the square around its navigator respawns, as ``scenario.outside_square`` then
    ``scenario.respawn_obstacle`` in (world, obstacle) order do (its specification and the
    test's reference), drawing from the scenario streams whose ``bitgen.addresses`` are
    ``bitgens`` (W, 2). ``nav_state`` (W, 5), ``followers_m`` (W, F, 2). Raises ValueError where
    none fits."""
    failed = _respawn_kernel(
        centres_m,
        radii_m,
        nav_state,
        np.asarray(followers_m, dtype=np.float64),
        bitgens,
        params.area_half_width_m,
        params.obstacle_radius_min_m,
        params.obstacle_radius_max_m,
        params.respawn_ahead_m,
        params.d_risk_m,
        scenario.MAX_TRIES,
    )
    if failed >= 0:
        raise ValueError(f"world {failed}: {scenario.respawn_failure(params)}")


@numba.njit(parallel=True, cache=True)
def _navigator_kernel(
    state, goal, bitgens, dt, dv, v_max, gain, omega_max, tolerance, goal_min, goal_max, spread
):  # pragma: no cover - jit
    """``navigator.navigator_step``, ``goal_reached`` and, where reached, ``next_goal`` (its
    two draws from the world's navigator stream, ``bitgens`` (W, 2), and its degrees to
    radians as ``math.radians``), element by element in numpy's operation order. Returns the
    next state; the next goals are written into ``goal`` (W, 2)."""
    out = np.empty_like(state)
    for w in numba.prange(state.shape[0]):
        x, y, v, alpha = state[w, 0], state[w, 1], state[w, 2], state[w, 3]
        err = _wrap(atan2_jit(goal[w, 1] - y, goal[w, 0] - x) - alpha)
        v = min(v + dv, v_max)
        omega = min(max(gain * err, -omega_max), omega_max)
        chord, half_turn = _chord(v, omega, dt)
        mid = alpha + half_turn
        out[w, 0] = x + chord * math.cos(mid)
        out[w, 1] = y + chord * math.sin(mid)
        out[w, 2] = v + dt * 0.0
        out[w, 3] = _wrap(alpha + dt * omega)
        out[w, 4] = omega + dt * 0.0
        if _distance(goal[w, 0] - out[w, 0], goal[w, 1] - out[w, 1]) <= tolerance:
            dist = bitgen.uniform(bitgens[w], goal_min, goal_max)
            bearing = out[w, 3] + bitgen.uniform(bitgens[w], -spread, spread) * _DEG_TO_RAD
            goal[w, 0] = goal[w, 0] + dist * math.cos(bearing)
            goal[w, 1] = goal[w, 1] + dist * math.sin(bearing)
    return out


def navigator_advance(
    state: np.ndarray, goal_m: np.ndarray, params: WorldParams, bitgens: np.ndarray
) -> np.ndarray:
    """``Navigators.step``'s specification in one pass (``navigator_step``, ``goal_reached``,
    ``scenario.next_goal``: the test's reference): the next state (W, 5), and the next goal of
    every world that reached its own written into ``goal_m`` (W, 2), drawn from the navigator
    streams whose ``bitgen.addresses`` are ``bitgens`` (W, 2)."""
    return _navigator_kernel(
        state,
        goal_m,
        bitgens,
        params.dt_s,
        params.nav_a_max_mps2 * params.dt_s,
        params.nav_v_max_mps,
        params.nav_heading_gain,
        params.nav_omega_max_radps,
        params.nav_goal_tolerance_m,
        params.nav_goal_min_m,
        params.nav_goal_max_m,
        params.nav_goal_spread_deg,
    )
