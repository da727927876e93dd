"""2-D lidar: beams cast from each follower against obstacle discs and the other followers.

Inside the numeric core, as in a LaserScan (REP 117), a beam with no return reads ``+inf``;
``finalize_returns`` specifies what is a return. The fast paths (numba, thread-parallel) only
visit the beams inside the angular span of each disc in range: ``cast`` gives true ranges,
``scan`` the noisy readings in one pass. ``cast_reference`` (a plain per-ray loop) and
``finalize_returns`` are what they are tested against.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from sim_world import bitgen
from sim_world.beams import BeamGeometry
from sim_world.jit_cache import drop_stale_caches
from sim_world.kernels import atan2_jit, mod_two_pi

drop_stale_caches(__file__)


def finalize_returns(
    true_ranges_m: np.ndarray, noise_m: np.ndarray, geom: BeamGeometry
) -> np.ndarray:
    """Noisy readings from true ranges: add noise to returns, clip below ``range_min``, round to
    float32 as a LaserScan carries ranges, and turn a reading at or past ``range_max`` into no
    return (``+inf``; the rounded reading is compared, so none reads ``range_max`` itself).
    Shapes broadcast; float64 out."""
    noisy = np.maximum(true_ranges_m + noise_m, geom.range_min_m)
    noisy = noisy.astype(np.float32).astype(np.float64)
    return np.where(noisy < geom.range_max_m, noisy, np.inf)


def _ray_disc(ox: float, oy: float, ux: float, uy: float, cx: float, cy: float, r: float) -> float:
    """Distance along the unit ray (ux, uy) from (ox, oy) to the disc, or inf."""
    dx, dy = cx - ox, cy - oy
    proj = ux * dx + uy * dy
    disc = r * r - (dx * dx + dy * dy - proj * proj)
    if disc < 0.0:
        return math.inf
    t = proj - math.sqrt(disc)
    if t >= 0.0:
        return t
    if dx * dx + dy * dy <= r * r:  # origin inside the disc
        return 0.0
    return math.inf


_ray_disc_jit = numba.njit(cache=True, inline="always")(_ray_disc)
# squared distance over squared reach beyond which a disc is out of range whatever the
# roundings (they are ~1e-16 relative): the exact test then needs no square root
_OUT_OF_REACH = 1.0 + 1e-9


@numba.njit(cache=True, inline="always")
def _cast_robot(scene, w, i, out):  # pragma: no cover - jit
    """True ranges of robot ``i`` of world ``w`` into ``out[w, i]``: only the beams inside the
    angular span of each disc in range are cast, each beam's direction its robot-frame one
    (``beams`` (2, n_beams), cos and sin) turned by the heading. ``scene``: ``_scene``'s tuple.
    Returns the first and last beam cast ((n_beams, -1) if none): every beam outside them reads
    +inf."""
    pos, heading, obs_c, obs_r, body_r, angle_min, inc, n_beams, range_max, beams = scene
    n_robots = heading.shape[1]
    n_obs = obs_r.shape[1]
    two_pi = 2.0 * math.pi
    ox, oy, h = pos[w, i, 0], pos[w, i, 1], heading[w, i]
    ch = sh = math.nan  # the heading's cos and sin, taken when a first beam is cast
    for b in range(n_beams):
        out[w, i, b] = math.inf
    first, last = n_beams, -1
    for d in range(n_obs + n_robots):
        if d < n_obs:
            cx, cy, r = obs_c[w, d, 0], obs_c[w, d, 1], obs_r[w, d]
        else:
            j = d - n_obs
            if j == i:
                continue
            cx, cy, r = pos[w, j, 0], pos[w, j, 1], body_r
        if r <= 0.0:
            continue
        dx, dy = cx - ox, cy - oy
        squared = dx * dx + dy * dy
        reach = range_max + r
        if squared > _OUT_OF_REACH * (reach * reach):  # surely dist - r >= range_max: no sqrt
            continue
        dist = math.sqrt(squared)
        if dist - r >= range_max:
            continue
        if dist <= r:
            for b in range(n_beams):
                out[w, i, b] = 0.0
            first, last = 0, n_beams - 1
            continue
        half = math.asin(r / dist)  # angular half-width of the disc
        lo = mod_two_pi(atan2_jit(dy, dx) - h - half - angle_min)
        hi = lo + 2.0 * half
        for shift in (0.0, two_pi):
            b0 = max(0, int(math.ceil((lo - shift) / inc)))
            b1 = min(n_beams - 1, int(math.floor((hi - shift) / inc)))
            if b0 <= b1:
                first, last = min(first, b0), max(last, b1)
                if ch != ch:
                    ch, sh = math.cos(h), math.sin(h)
            for b in range(b0, b1 + 1):
                cb, sb = beams[0, b], beams[1, b]
                t = _ray_disc_jit(ox, oy, ch * cb - sh * sb, sh * cb + ch * sb, cx, cy, r)
                if t < out[w, i, b] and t < range_max:
                    out[w, i, b] = t
    return first, last


@numba.njit(parallel=True, cache=True)
def _cast_kernel(scene, out):  # pragma: no cover - jit
    n_worlds, n_robots = scene[1].shape
    for agent in numba.prange(n_worlds * n_robots):
        _cast_robot(scene, agent // n_robots, agent % n_robots, out)


@numba.njit(parallel=True, cache=True)
def _scan_kernel(scene, noise_std, range_min, bitgens, out):  # pragma: no cover - jit
    """Cast, then ``finalize_returns`` (float32 rounding included) drawing one standard normal
    per return in robot-then-beam order from the world's stream (``bitgens`` (W, 3),
    addresses): one pass per world."""
    n_worlds, n_robots = scene[1].shape
    range_max = scene[8]
    for w in numba.prange(n_worlds):
        fn_double, state, fn_uint64 = bitgens[w, 0], bitgens[w, 1], bitgens[w, 2]
        for i in range(n_robots):
            first, last = _cast_robot(scene, w, i, out)
            for b in range(first, last + 1):  # the rest read +inf: no returns, no draws
                t = out[w, i, b]
                if t < range_max:
                    if noise_std > 0.0:  # else no draw: max(t + 0 x draw, range_min) is this
                        draw = bitgen.standard_normal(fn_double, state, fn_uint64)
                        t = max(t + noise_std * draw, range_min)
                    else:
                        t = max(t, range_min)
                t = np.float64(np.float32(t))  # a LaserScan's float32, then compared
                out[w, i, b] = t if t < range_max else math.inf


def _scene(
    pos_m: np.ndarray,
    heading_rad: np.ndarray,
    obs_centre_m: np.ndarray,
    obs_radius_m: np.ndarray,
    body_radius_m: float,
    geom: BeamGeometry,
) -> tuple:
    """The kernels' scene: (positions, headings, obstacle centres, obstacle radii, body radius,
    angle_min, increment, n_beams, range_max, beam directions), contiguous float64 arrays and
    floats."""
    return (
        np.asarray(pos_m, dtype=np.float64),
        np.asarray(heading_rad, dtype=np.float64),
        np.asarray(obs_centre_m, dtype=np.float64),
        np.asarray(obs_radius_m, dtype=np.float64),
        float(body_radius_m),
        geom.angle_min_rad,
        geom.angle_increment_rad,
        geom.n_beams,
        geom.range_max_m,
        geom.directions,
    )


def scan(
    pos_m: np.ndarray,
    heading_rad: np.ndarray,
    obs_centre_m: np.ndarray,
    obs_radius_m: np.ndarray,
    body_radius_m: float,
    geom: BeamGeometry,
    noise_std_m: float,
    bitgens: np.ndarray,
) -> np.ndarray:
    """Noisy readings (W, R, n_beams), ``+inf`` = no return, in one pass: ``cast``, then
    ``finalize_returns`` with noise drawn only for returns, from each world's stream in
    robot-then-beam order (``bitgens`` (W, 3): ``bitgen.Streams.bits``), rounded to float32 as a
    LaserScan carries them, so offline and ROS runs read the same numbers. Arguments as for
    ``cast``."""
    out = np.empty((*heading_rad.shape, geom.n_beams))
    _scan_kernel(
        _scene(pos_m, heading_rad, obs_centre_m, obs_radius_m, body_radius_m, geom),
        float(noise_std_m),
        geom.range_min_m,
        bitgens,
        out,
    )
    return out


def cast(
    pos_m: np.ndarray,
    heading_rad: np.ndarray,
    obs_centre_m: np.ndarray,
    obs_radius_m: np.ndarray,
    body_radius_m: float,
    geom: BeamGeometry,
) -> np.ndarray:
    """True (noiseless) ranges, ``+inf`` where no return within ``range_max``.

    ``pos_m`` (W, R, 2), ``heading_rad`` (W, R), ``obs_centre_m`` (W, O, 2),
    ``obs_radius_m`` (W, O) with radius 0 for an absent obstacle. Returns (W, R, n_beams).
    """
    out = np.empty((*heading_rad.shape, geom.n_beams))
    _cast_kernel(_scene(pos_m, heading_rad, obs_centre_m, obs_radius_m, body_radius_m, geom), out)
    return out


def cast_reference(
    pos_m: np.ndarray,
    heading_rad: np.ndarray,
    obs_centre_m: np.ndarray,
    obs_radius_m: np.ndarray,
    body_radius_m: float,
    geom: BeamGeometry,
) -> np.ndarray:
    """Plain per-ray loop over every beam and every disc; the specification of ``cast``."""
    n_worlds, n_robots = heading_rad.shape
    out = np.full((n_worlds, n_robots, geom.n_beams), np.inf)
    for w in range(n_worlds):
        for i in range(n_robots):
            discs = [
                (obs_centre_m[w, d, 0], obs_centre_m[w, d, 1], obs_radius_m[w, d])
                for d in range(obs_radius_m.shape[1])
            ]
            discs += [
                (pos_m[w, j, 0], pos_m[w, j, 1], body_radius_m) for j in range(n_robots) if j != i
            ]
            for b, angle in enumerate(geom.angles_rad):
                a = heading_rad[w, i] + angle
                for cx, cy, r in discs:
                    if r <= 0.0:
                        continue
                    t = _ray_disc(
                        pos_m[w, i, 0], pos_m[w, i, 1], math.cos(a), math.sin(a), cx, cy, r
                    )
                    if t < geom.range_max_m:
                        out[w, i, b] = min(out[w, i, b], t)
    return out
