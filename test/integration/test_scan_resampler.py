"""ScanResampler (the follower node's LaserScan edge) against a plain per-reading loop, for the
simulator's geometry and for real lidars' (denser, sparser, starting at 0 rad, wrapping), at
base_link's origin and mounted off it; and a lidar off the origin against the scan the model's
lidar at the origin would have seen."""

from __future__ import annotations

import math

import numpy as np
import pytest
from sensor_msgs.msg import LaserScan

from formation_control.nodes.conversions import ScanResampler
from sim_world.beams import BeamGeometry
from sim_world.lidar import cast_reference
from sim_world.params import WorldParams

MODEL = BeamGeometry.from_params(WorldParams())  # 120 beams, -180 deg, 3 deg, 2 m


def plain_resample(
    msg: LaserScan, geom: BeamGeometry, mount: tuple[float, float, float] = (0.0, 0.0, 0.0)
) -> np.ndarray:
    """Reading by reading: a valid one becomes the point it hit in base_link (the lidar at
    ``mount``: x, y, yaw) and goes to the target beam nearest that point's angle, the shortest
    distance from the origin wins."""
    out = np.full(geom.n_beams, np.inf)
    x0, y0, yaw = mount
    for k, r in enumerate(msg.ranges):
        if not (math.isfinite(r) and msg.range_min <= r <= msg.range_max):
            continue
        angle = yaw + msg.angle_min + k * msg.angle_increment
        if (x0, y0) != (0.0, 0.0):  # (at the origin the reading's own angle: no rounding)
            x, y = x0 + r * math.cos(angle), y0 + r * math.sin(angle)
            r, angle = math.hypot(x, y), math.atan2(y, x)
        if r >= geom.range_max_m:
            continue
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


MOUNTS = {
    "at the origin": (0.0, 0.0, 0.0),
    "backwards": (0.0, 0.0, math.pi),
    "forward, right, turned": (0.25, -0.1, math.radians(30.0)),
}


@pytest.mark.parametrize("mount", MOUNTS)
@pytest.mark.parametrize("name", GEOMETRIES)
def test_resampler_matches_the_plain_loop(name, mount):
    rng = np.random.default_rng(7)
    resample = ScanResampler(MODEL, MOUNTS[mount])
    for _ in range(20):
        msg = scan(*GEOMETRIES[name], rng)
        np.testing.assert_allclose(
            resample(msg), plain_resample(msg, MODEL, MOUNTS[mount]), rtol=0, atol=1e-12
        )


def test_a_lidar_off_the_origin_gives_the_scan_the_models_lidar_would_have_seen():
    """A 360-beam lidar 0.25 m ahead and 0.1 m right of base_link, turned 30 deg, among three
    discs: resampled with its mount, its scan is the one cast from base_link's origin on the
    model's beams, to within the 3-degree beams' quantisation (each target beam takes the
    nearest reading in its sector, the cast its centre ray); taken as if at the origin it is
    not."""
    mount = MOUNTS["forward, right, turned"]
    lidar = BeamGeometry(360, -math.pi, math.radians(1.0), 0.05, 8.0)
    discs = np.array([[[0.9, 0.3, 0.25], [-0.6, -0.9, 0.4], [0.2, -1.2, 0.15]]])  # x, y, r
    robot_yaw = 0.4
    c, s_ = math.cos(robot_yaw), math.sin(robot_yaw)
    origin = np.array([[[mount[0] * c - mount[1] * s_, mount[0] * s_ + mount[1] * c]]])
    seen = cast_reference(
        origin, np.array([[robot_yaw + mount[2]]]), discs[..., :2], discs[..., 2], 0.0, lidar
    )[0, 0]
    truth = cast_reference(
        np.zeros((1, 1, 2)), np.array([[robot_yaw]]), discs[..., :2], discs[..., 2], 0.0, MODEL
    )[0, 0]
    msg = LaserScan()
    msg.angle_min, msg.angle_increment = lidar.angle_min_rad, lidar.angle_increment_rad
    msg.angle_max = lidar.angle_min_rad + lidar.angle_increment_rad * (lidar.n_beams - 1)
    msg.range_min, msg.range_max = lidar.range_min_m, lidar.range_max_m
    msg.ranges = seen.astype(np.float32).tolist()
    moved = ScanResampler(MODEL, mount)(msg)
    unmoved = ScanResampler(MODEL)(msg)
    both = np.isfinite(truth) & np.isfinite(moved)
    # the sectors with a return agree but at the discs' silhouette edges (a sector the disc
    # only grazes), at most 2 per disc
    assert np.sum(np.isfinite(truth) != np.isfinite(moved)) <= 6
    assert both.sum() >= 25
    err = np.abs(moved[both] - truth[both])
    assert np.median(err) < 0.01 and err.max() < 0.1, err  # nearest in the sector <= centre ray
    assert np.all(moved[both] <= truth[both] + 1e-3)
    wrong = np.isfinite(truth) & np.isfinite(unmoved)
    assert np.median(np.abs(unmoved[wrong] - truth[wrong])) > 0.1  # the 0.27 m offset ignored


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
