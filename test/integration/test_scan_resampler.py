"""ScanResampler (the follower node's LaserScan edge) against a plain per-reading loop, for the
simulator's geometry and for real lidars' (denser, sparser, starting at 0 rad, wrapping)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from sensor_msgs.msg import LaserScan

from formation_control.nodes.conversions import ScanResampler
from sim_world.beams import BeamGeometry
from sim_world.params import WorldParams

MODEL = BeamGeometry.from_params(WorldParams())  # 120 beams, -180 deg, 3 deg, 2 m


def plain_resample(msg: LaserScan, geom: BeamGeometry) -> np.ndarray:
    """Reading by reading: a valid one goes to the target beam nearest its angle, the shortest
    wins."""
    out = np.full(geom.n_beams, np.inf)
    for k, r in enumerate(msg.ranges):
        if not (math.isfinite(r) and msg.range_min <= r <= msg.range_max and r < geom.range_max_m):
            continue
        angle = msg.angle_min + k * msg.angle_increment
        offset = (angle - geom.angle_min_rad + 0.5 * geom.angle_increment_rad) % (2.0 * math.pi)
        beam = math.floor(offset / geom.angle_increment_rad)
        if beam < geom.n_beams:
            out[beam] = min(out[beam], r)
    return out


def scan(
    n: int,
    angle_min_rad: float,
    increment_rad: float,
    rng: np.random.Generator,
    range_min_m: float = 0.05,
    range_max_m: float = 8.0,
) -> LaserScan:
    """Random readings with NaN, +/-Inf, below range_min and above range_max mixed in (REP 117)."""
    r = rng.uniform(0.0, 3.0, n)
    special = rng.choice([np.nan, np.inf, -np.inf, 0.01, 9.0], n)
    r = np.where(rng.random(n) < 0.3, special, r)
    msg = LaserScan()
    msg.angle_min, msg.angle_increment = angle_min_rad, increment_rad
    msg.angle_max = angle_min_rad + increment_rad * (n - 1)
    msg.range_min, msg.range_max = range_min_m, range_max_m
    msg.ranges = r.astype(np.float32).tolist()
    return msg


GEOMETRIES = {
    "model's own": (120, -math.pi, math.radians(3.0)),
    "360 x 1 deg": (360, -math.pi, math.radians(1.0)),
    "720 x 0.5 deg from 0": (720, 0.0, math.radians(0.5)),
    "sparse 60 x 6 deg": (60, -math.pi + 0.01, math.radians(6.0)),
    "270 deg field of view": (541, math.radians(-135.0), math.radians(0.5)),
}


@pytest.mark.parametrize("name", GEOMETRIES)
def test_resampler_matches_the_plain_loop(name):
    rng = np.random.default_rng(7)
    resample = ScanResampler(MODEL)
    for _ in range(20):
        msg = scan(*GEOMETRIES[name], rng)
        np.testing.assert_array_equal(resample(msg), plain_resample(msg, MODEL))


def test_geometry_change_rebuilds_the_map():
    rng = np.random.default_rng(8)
    resample = ScanResampler(MODEL)
    for name in [*GEOMETRIES, *reversed(GEOMETRIES)]:
        msg = scan(*GEOMETRIES[name], rng)
        np.testing.assert_array_equal(resample(msg), plain_resample(msg, MODEL))


def test_invalid_readings_are_no_return():
    msg = scan(120, -math.pi, math.radians(3.0), np.random.default_rng(9))
    msg.ranges = [math.nan, math.inf, -math.inf, 0.01, 9.0, 1.5] + [1.0] * 114
    out = ScanResampler(MODEL)(msg)
    assert np.isinf(out[:5]).all() and out[5] == pytest.approx(1.5) and (out[6:] == 1.0).all()
