"""Messages <-> arrays at the edge of the nodes (the core never sees a message)."""

from __future__ import annotations

import math
from array import array

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Quaternion, TransformStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import LaserScan, PointCloud2, PointField
from visualization_msgs.msg import Marker, MarkerArray

from formation_control.wire import cloud
from sim_world.beams import BeamGeometry


def stamp(t_s: float) -> Time:
    sec = int(math.floor(t_s))
    return Time(sec=sec, nanosec=int(round((t_s - sec) * 1e9)))


def stamp_from_ns(t_ns: int) -> Time:
    """Exact: no float round trip, so a command carries its input's stamp bit for bit."""
    return Time(sec=t_ns // 1_000_000_000, nanosec=t_ns % 1_000_000_000)


def stamp_ns(t: Time) -> int:
    return int(t.sec) * 1_000_000_000 + int(t.nanosec)


def yaw_to_quaternion(yaw: float) -> Quaternion:
    return Quaternion(x=0.0, y=0.0, z=math.sin(0.5 * yaw), w=math.cos(0.5 * yaw))


def quaternion_to_yaw(q: Quaternion) -> float:
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def state_to_odometry(state: np.ndarray, t_s: float, frame: str, child: str) -> Odometry:
    """[x, y, v, alpha, omega] -> Odometry (pose in ``frame``, twist in ``child``, REP 105)."""
    msg = Odometry()
    msg.header.stamp, msg.header.frame_id, msg.child_frame_id = stamp(t_s), frame, child
    msg.pose.pose.position.x, msg.pose.pose.position.y = float(state[0]), float(state[1])
    msg.pose.pose.orientation = yaw_to_quaternion(float(state[3]))
    msg.twist.twist.linear.x, msg.twist.twist.angular.z = float(state[2]), float(state[4])
    return msg


def odometry_to_state(msg: Odometry) -> np.ndarray:
    p, t = msg.pose.pose, msg.twist.twist
    return np.array(
        [p.position.x, p.position.y, t.linear.x, quaternion_to_yaw(p.orientation), t.angular.z]
    )


def ranges_to_scan(
    ranges_m: np.ndarray, geom: BeamGeometry, t_s: float, frame: str, scan_time_s: float
) -> LaserScan:
    """Core ranges (+inf = no return, REP 117) -> LaserScan."""
    msg = LaserScan()
    msg.header.stamp, msg.header.frame_id = stamp(t_s), frame
    msg.angle_min = geom.angle_min_rad
    msg.angle_increment = geom.angle_increment_rad
    msg.angle_max = geom.angle_min_rad + geom.angle_increment_rad * (geom.n_beams - 1)
    msg.scan_time, msg.time_increment = scan_time_s, 0.0
    msg.range_min, msg.range_max = geom.range_min_m, geom.range_max_m
    # an array.array skips the message setter's per-element checks (a list of 120 is checked
    # float by float in Python)
    msg.ranges = array("f", np.asarray(ranges_m, dtype=np.float32).tobytes())
    return msg


class ScanResampler:
    """Any LaserScan -> ranges on ``geom``'s beams (+inf = no return), as seen from base_link.

    Readings outside [range_min, range_max] or not finite (NaN, +/-Inf, REP 117) are no return;
    each target beam takes the shortest valid reading whose angle rounds to it (nearest beam),
    so a denser or sparser real lidar feeds the model's geometry.

    ``mount`` is the scan frame's pose in base_link (x [m], y [m], yaw [rad]; the URDF's joint):
    the model's lidar sat at base_link's origin, so each reading is moved there first, as the
    point it hit, and binned by its angle and range from the origin. A target beam that no
    reading falls into is no return.

    A lidar keeps its geometry, so the map from its beams to ``geom``'s is worked out once per
    geometry (n, angle_min, angle_increment) and reused: rebuilding it cost ~0.2 ms of every
    step on this machine. A scan already on ``geom``'s beams skips the map altogether. A lidar
    off the origin has no such map (where a reading lands depends on its range): its readings
    are moved every scan.
    """

    def __init__(
        self, geom: BeamGeometry, mount: tuple[float, float, float] = (0.0, 0.0, 0.0)
    ) -> None:
        self.geom = geom
        self.shift_m = np.array(mount[:2], dtype=np.float64)  # (2,) lidar origin in base_link
        self.yaw_rad = float(mount[2])
        self.moved = bool(np.any(self.shift_m != 0.0))
        self._key: tuple[int, float, float] | None = None
        self._target = np.zeros(0, np.int64)  # (n_src,) target beam of each source beam
        self._on_grid = np.zeros(0, bool)  # (n_src,) its angle rounds to a target beam
        self._identity = False  # source beam k is target beam k, for every k
        self._unit = np.zeros((0, 2))  # (n_src, 2) each source beam's direction in base_link

    def _bins(self, angles_rad: np.ndarray) -> np.ndarray:
        g = self.geom
        offset = np.mod(angles_rad - g.angle_min_rad + 0.5 * g.angle_increment_rad, 2.0 * math.pi)
        return np.floor(offset / g.angle_increment_rad).astype(np.int64)

    def _map(self, n: int, angle_min_rad: float, angle_increment_rad: float) -> None:
        src_angles = self.yaw_rad + angle_min_rad + angle_increment_rad * np.arange(n)
        self._unit = np.column_stack([np.cos(src_angles), np.sin(src_angles)])
        self._target = self._bins(src_angles)
        self._on_grid = self._target < self.geom.n_beams
        self._identity = n == self.geom.n_beams and bool(np.all(self._target == np.arange(n)))
        self._key = (n, angle_min_rad, angle_increment_rad)

    def __call__(self, msg: LaserScan) -> np.ndarray:
        r = np.asarray(msg.ranges, dtype=np.float64)  # (n_src,)
        key = (len(r), float(msg.angle_min), float(msg.angle_increment))
        if key != self._key:
            self._map(*key)
        ok = np.isfinite(r) & (r >= msg.range_min) & (r <= msg.range_max)
        if self.moved:
            out = np.full(self.geom.n_beams, np.inf)
            hit = self.shift_m + np.where(ok, r, 0.0)[:, None] * self._unit  # (n_src, 2)
            d = np.hypot(hit[:, 0], hit[:, 1])
            target = self._bins(np.arctan2(hit[:, 1], hit[:, 0]))
            keep = ok & (target < self.geom.n_beams) & (d < self.geom.range_max_m)
            np.minimum.at(out, target[keep], d[keep])
            return out
        ok &= r < self.geom.range_max_m
        if self._identity:
            return np.where(ok, r, np.inf)
        out = np.full(self.geom.n_beams, np.inf)
        keep = ok & self._on_grid
        np.minimum.at(out, self._target[keep], r[keep])
        return out


def to_cloud(rows: np.ndarray, t: Time, frame: str) -> PointCloud2:
    """A table of one of ``formation_control.wire``'s formats, rows (N,), as an unordered
    PointCloud2 stamped ``t`` in ``frame``."""
    msg = PointCloud2()
    msg.header.stamp, msg.header.frame_id = t, frame
    msg.height, msg.width = 1, len(rows)
    msg.fields = [
        PointField(name=name, offset=offset, datatype=datatype, count=count)
        for name, offset, datatype, count in cloud.fields(rows.dtype)
    ]
    msg.is_bigendian, msg.is_dense = False, True
    msg.point_step = rows.dtype.itemsize
    msg.row_step = msg.point_step * len(rows)
    msg.data = array("B", cloud.pack(rows))  # as the ranges: no per-byte checks
    return msg


def transform(t: Time, parent: str, child: str, x_m: float, y_m: float, yaw_rad: float):
    """A planar TransformStamped: ``child``'s pose in ``parent``."""
    tf = TransformStamped()
    tf.header.stamp, tf.header.frame_id, tf.child_frame_id = t, parent, child
    tf.transform.translation.x, tf.transform.translation.y = float(x_m), float(y_m)
    tf.transform.rotation = yaw_to_quaternion(float(yaw_rad))
    return tf


def cylinders_to_markers(
    centre_m: np.ndarray,
    radius_m: np.ndarray,
    avoid: np.ndarray,
    t_ns: int,
    frame: str,
    ns: str = "virtual_cylinders",
) -> MarkerArray:
    """The virtual cylinders of one robot, one CYLINDER marker per side (id 0 = LHS, 1 = RHS) in
    its base frame; a side that is not avoiding gets a DELETE so RViz clears it.
    ``centre_m`` (2, 2), ``radius_m`` (2,), ``avoid`` (2,)."""
    out = MarkerArray()
    for side in range(2):
        mk = Marker()
        mk.header.stamp = stamp_from_ns(t_ns)
        mk.header.frame_id, mk.ns, mk.id = frame, ns, side
        mk.type = Marker.CYLINDER
        mk.action = Marker.ADD if avoid[side] else Marker.DELETE
        if avoid[side]:
            mk.pose.position.x, mk.pose.position.y = (
                float(centre_m[side, 0]),
                float(centre_m[side, 1]),
            )
            mk.pose.orientation.w = 1.0
            mk.scale.x = mk.scale.y = float(2 * radius_m[side])
            mk.scale.z = 0.2
            mk.color.a, mk.color.r, mk.color.b = 0.5, float(side == 0), float(side == 1)
        out.markers.append(mk)
    return out
