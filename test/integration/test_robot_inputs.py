"""follower_controller as a drop-in controller on a robot (``sync: timer``, the default): fed by
a stand-in robot written here with rclpy and the message types alone (not the project's
simulator or probe), whose drivers publish at their own rates with their own jittered stamps
(odom 50 Hz, scan 10 Hz from a TurtleBot3-like lidar, measurements 20 Hz), and which drives
itself from the node's cmd_vel, each command for one control period (so the closed loop is
the same on a loaded machine as on an idle one); then fed hostile messages."""

from __future__ import annotations

import math
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")

from geometry_msgs.msg import AccelStamped, Twist  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data  # noqa: E402
from sensor_msgs.msg import LaserScan, PointCloud2, PointField  # noqa: E402

from sim_world.beams import BeamGeometry  # noqa: E402
from sim_world.lidar import cast_reference  # noqa: E402
from sim_world.params import WorldParams  # noqa: E402

NODE = Path(sys.executable).with_name("follower_controller")
RELIABLE = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
LIDAR = BeamGeometry(360, 0.0, 2.0 * math.pi / 360, 0.12, 3.5)  # TurtleBot3's LDS-01
RATES_HZ = {"odom": 50.0, "scan": 10.0, "relative": 20.0, "bearings": 20.0}
NAVIGATOR_M = np.array([5.0, 0.0])  # world frame; this robot's slot is 2.1 m beyond it
LIMITS = WorldParams()


def stamp(node, rng: np.random.Generator):
    """The driver's own now(), with 0-5 ms of jitter."""
    t = node.get_clock().now().nanoseconds + int(rng.uniform(0.0, 5e6))
    return rclpy.time.Time(nanoseconds=t).to_msg()


# docs/INTERFACES.md's measurement tables, written out here from the docs (not the package's
# codecs): relative measurements and the navigator's bearings as PointCloud2 rows
RELATIVE = [("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("agent", "<u4")]
RELATIVE += [("range", "<f8"), ("bearing", "<f8")]
BEARINGS = [("agent", "<u4"), ("bearing", "<f8")]
DATATYPE = {"<f4": PointField.FLOAT32, "<f8": PointField.FLOAT64, "<u4": PointField.UINT32}


def cloud(columns: list[tuple[str, str]], rows: list[tuple], frame: str, t) -> PointCloud2:
    table = np.array(rows, dtype=np.dtype(columns))
    msg = PointCloud2()
    msg.header.stamp, msg.header.frame_id = t, frame
    msg.height, msg.width = 1, len(table)
    msg.fields = [
        PointField(name=name, offset=table.dtype.fields[name][1], datatype=DATATYPE[kind], count=1)
        for name, kind in columns
    ]
    msg.point_step = table.dtype.itemsize
    msg.row_step = msg.point_step * len(table)
    msg.is_dense = True
    msg.data = table.tobytes()
    return msg


class StandInRobot:
    """A unicycle at the origin heading +x, driven by the node's cmd_vel: each command moves it
    for one control period (``dt_s``), as a motor controller holds a command until the next, so
    its path is the same however late the commands arrive. Its drivers publish scan, odom,
    relative measurements (the navigator only) and the navigator's broadcast at wall-clock
    rates (``rates_hz``, name -> Hz). ``bad``: a function name -> message or None that replaces
    a driver's message."""

    def __init__(
        self,
        discs: list[tuple[float, float, float]],
        seed: int = 0,
        rates_hz: dict[str, float] = RATES_HZ,
        mount: tuple[float, float, float] = (0.0, 0.0, 0.0),
        scan_frame: str = "base_scan",
    ) -> None:
        """``mount``: the lidar's pose in base_link (x [m], y [m], yaw [rad]); its scans are
        framed ``scan_frame``."""
        self.node = rclpy.create_node("stand_in_robot")
        self.executor = rclpy.executors.SingleThreadedExecutor()
        self.executor.add_node(self.node)
        self.rng = np.random.default_rng(seed)
        self.discs, self.rates_hz, self.mount = discs, rates_hz, mount
        self.scan_frame = scan_frame
        self.pose = np.zeros(3)  # x, y, yaw
        self.v = self.omega = 0.0
        n = self.node
        self.pubs = {
            "scan": n.create_publisher(LaserScan, "scan", qos_profile_sensor_data),
            "odom": n.create_publisher(Odometry, "odom", RELIABLE),
            "relative": n.create_publisher(PointCloud2, "relative_agents", RELIABLE),
            "bearings": n.create_publisher(PointCloud2, "/navigator/bearings", RELIABLE),
        }
        self.commands: list[tuple[float, AccelStamped]] = []
        self.twists: list[tuple[float, Twist]] = []  # (receipt time, message)
        n.create_subscription(AccelStamped, "cmd_accel", self.on_accel, RELIABLE)
        n.create_subscription(Twist, "cmd_vel", self.on_twist, RELIABLE)
        self.t_s = 0.0  # the robot's own time: dt_s per command received
        self.path: list[np.ndarray] = [np.array([0.0, *self.pose])]  # (t [s], x, y, yaw)
        self.bad = {}

    def on_accel(self, msg: AccelStamped) -> None:
        self.commands.append((time.monotonic(), msg))

    def on_twist(self, msg: Twist) -> None:
        self.twists.append((time.monotonic(), msg))
        self.v, self.omega = msg.linear.x, msg.angular.z
        x, y, yaw = self.pose
        dt_s = LIMITS.dt_s
        self.pose = np.array(
            [
                x + self.v * math.cos(yaw) * dt_s,
                y + self.v * math.sin(yaw) * dt_s,
                yaw + self.omega * dt_s,
            ]
        )
        self.t_s += dt_s
        self.path.append(np.array([self.t_s, *self.pose]))

    def wait_matched(self, timeout_s: float = 30.0) -> None:
        t0 = time.monotonic()
        while not all(p.get_subscription_count() > 0 for p in self.pubs.values()):
            assert time.monotonic() - t0 < timeout_s, "follower_controller not discovered"
            self.executor.spin_once(timeout_sec=0.05)

    def message(self, name: str):
        t = stamp(self.node, self.rng)
        x, y, yaw = self.pose
        if name == "odom":
            msg = Odometry()
            msg.header.stamp, msg.header.frame_id, msg.child_frame_id = t, "odom", "base_link"
            msg.pose.pose.position.x, msg.pose.pose.position.y = float(x), float(y)
            msg.pose.pose.orientation.z = math.sin(yaw / 2)
            msg.pose.pose.orientation.w = math.cos(yaw / 2)
            msg.twist.twist.linear.x, msg.twist.twist.angular.z = self.v, self.omega
            return msg
        if name == "scan":
            discs = np.array(self.discs, dtype=float).reshape(1, -1, 3)
            mx, my, myaw = self.mount
            at = [
                x + mx * math.cos(yaw) - my * math.sin(yaw),
                y + mx * math.sin(yaw) + my * math.cos(yaw),
            ]
            ranges = cast_reference(
                np.array(at)[None, None],
                np.array([[yaw + myaw]]),
                discs[..., :2],
                discs[..., 2],
                0.0,
                LIDAR,
            )[0, 0]
            msg = LaserScan()
            msg.header.stamp, msg.header.frame_id = t, self.scan_frame
            msg.angle_min, msg.angle_increment = LIDAR.angle_min_rad, LIDAR.angle_increment_rad
            msg.angle_max = LIDAR.angle_min_rad + LIDAR.angle_increment_rad * (LIDAR.n_beams - 1)
            msg.range_min, msg.range_max = LIDAR.range_min_m, LIDAR.range_max_m
            msg.ranges = [float(r) for r in ranges]
            return msg
        d = NAVIGATOR_M - self.pose[:2]
        if name == "relative":  # the navigator (agent 0), in this robot's frame
            r, b = float(np.hypot(*d)), math.atan2(d[1], d[0]) - yaw
            row = (r * math.cos(b), r * math.sin(b), 0.0, 0, r, b)
            return cloud(RELATIVE, [row], "base_link", t)
        # the broadcast: bearing of this follower (id 1) from the navigator, world frame
        return cloud(BEARINGS, [(1, math.atan2(-d[1], -d[0]))], "map", t)

    def run(self, seconds: float) -> list[AccelStamped]:
        """The drivers at their rates (each period jittered by +/-20 %) for ``seconds``."""
        start = len(self.commands)
        due = {name: time.monotonic() for name in self.rates_hz}
        t_end = time.monotonic() + seconds
        while (now := time.monotonic()) < t_end:
            for name, rate in self.rates_hz.items():
                if now >= due[name]:
                    msg = (
                        self.bad[name](self.message(name))
                        if name in self.bad
                        else self.message(name)
                    )
                    self.pubs[name].publish(msg)
                    due[name] = now + self.rng.uniform(0.8, 1.2) / rate
            self.executor.spin_once(timeout_sec=max(0.0, min(due.values()) - time.monotonic()))
        return [m for _, m in self.commands[start:]]

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()


def start_node(*params: str) -> subprocess.Popen:
    return subprocess.Popen(
        [str(NODE), "--ros-args", *params],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )


def stop_node(proc: subprocess.Popen) -> str:
    proc.send_signal(signal.SIGINT)
    out, _ = proc.communicate(timeout=30)
    assert proc.returncode == 0, out
    assert "Traceback" not in out, out
    return out


def drive(discs: list, seconds: float) -> tuple[list[AccelStamped], np.ndarray, np.ndarray]:
    """Commands, the path (t, x, y, yaw) and the commanded speeds (t, v, omega), t in the
    robot's own time [s] (dt_s per command)."""
    proc = start_node()
    rclpy.init()
    robot = StandInRobot(discs)
    try:
        robot.wait_matched()
        commands = robot.run(seconds)
        path = np.array(robot.path)
        speeds = np.column_stack(
            [path[1:, 0], [(m.linear.x, m.angular.z) for _, m in robot.twists]]
        )
        return commands, path, speeds
    finally:
        robot.close()
        rclpy.try_shutdown()
        stop_node(proc)


def test_commands_at_the_control_rate_and_a_disc_ahead_makes_the_robot_slow_and_turn():
    clear, clear_path, clear_speeds = drive([], 6.0)
    late = clear[len(clear) // 3 :]  # the last ~4 s
    rate_hz = len(late) / (6.0 * 2 / 3)
    assert 8.0 <= rate_hz <= 12.0, rate_hz  # 1 / dt_s = 10 Hz, whatever the input rates
    for m in clear:
        a, beta = m.accel.linear.x, m.accel.angular.z
        assert math.isfinite(a) and abs(a) <= LIMITS.a_max_mps2 + 1e-9
        assert math.isfinite(beta) and abs(beta) <= LIMITS.beta_max_radps2 + 1e-9
    assert np.all(np.isfinite(clear_speeds))
    assert np.all((clear_speeds[:, 1] >= 0.0) & (clear_speeds[:, 1] <= LIMITS.v_max_mps))
    assert np.all(np.abs(clear_speeds[:, 2]) <= LIMITS.omega_max_radps + 1e-9)
    # clear: straight on for its slot
    assert clear_path[-1, 1] > 1.0 and np.abs(clear_path[:, 2]).max() < 0.3

    disc = (1.6, 0.0, 0.3)  # on the path, 1.3 m ahead of the robot's front
    # 15 s: near the disc the robot creeps along it at min_avoid_speed (0.05 m/s) while the
    # speed cap is below that, for 1-3 s of its own time in idle and loaded runs; past the disc
    # centre at 10 s in most runs (x 1.8-3.0 m), once still creeping (x 1.1 m)
    _, path, speeds = drive([disc], 15.0)
    gap = np.hypot(path[:, 1] - disc[0], path[:, 2] - disc[1]) - disc[2]
    # no contact; the closest approach varies with which scan each tick sees (0.10-0.20 m from
    # the disc's edge in ten runs, idle and loaded) and the footprint is 0.07 m
    assert gap.min() > LIMITS.body_radius_m, gap.min()
    assert path[-1, 1] > disc[0] and np.abs(path[:, 2]).max() > 0.3  # it went round it
    gap_at = np.interp(speeds[:, 0], path[:, 0], gap)
    near = gap_at < 0.8  # commands while within 0.8 m
    closing = near & (speeds[:, 0] <= path[gap.argmin(), 0])  # ... on the way to the closest
    clear_v = np.interp(speeds[closing, 0], clear_speeds[:, 0], clear_speeds[:, 1])
    slowest = (speeds[closing, 1] / clear_v).min()
    assert slowest < 0.8, slowest  # slower than in the clear while closing in (0.1-0.7 seen)
    assert np.abs(speeds[near, 2]).max() > 0.1 > np.abs(clear_speeds[:, 2]).max()  # and turned


def scan_with(**fields):
    def bad(msg: LaserScan) -> LaserScan:
        for name, value in fields.items():
            setattr(msg, name, value(msg) if callable(value) else value)
        return msg

    return bad


def odom_with(path: str, value: float):
    def bad(msg: Odometry) -> Odometry:
        *parents, leaf = path.split(".")
        target = msg
        for name in parents:
            target = getattr(target, name)
        setattr(target, leaf, value)
        return msg

    return bad


def rows_with(change):
    """The message rebuilt from its rows after ``change(rows)`` (a structured array)."""

    def bad(msg: PointCloud2) -> PointCloud2:
        columns = RELATIVE if len(msg.fields) == len(RELATIVE) else BEARINGS
        rows = np.frombuffer(bytes(msg.data), dtype=np.dtype(columns)).copy()
        rows = change(rows)
        return cloud(columns, rows.tolist(), msg.header.frame_id, msg.header.stamp)

    return bad


def _nan_range(rows):
    rows["range"][0] = math.nan
    return rows


def _no_agent(rows):
    rows["agent"][0] = 7
    return rows


def _twice(rows):
    return np.concatenate([rows, rows])


def _float32_range(msg: PointCloud2) -> PointCloud2:
    msg.fields[4].datatype = PointField.FLOAT32
    return msg


def _short_data(msg: PointCloud2) -> PointCloud2:
    msg.data = bytes(msg.data)[:-4]
    return msg


NAN, INF = math.nan, math.inf
# input, bad message, what the node says, whether the robot must stop
HOSTILE = [
    (
        "scan",
        scan_with(angle_increment=NAN),
        "scan: message dropped: angle_increment is nan",
        True,
    ),
    ("scan", scan_with(angle_min=INF), "scan: message dropped: angle_min is inf", True),
    (
        "scan",
        scan_with(ranges=lambda m: list(m.ranges) + list(m.ranges[:100])),
        "scan: message dropped: 460 readings where the angles give 360",
        True,
    ),
    (
        "scan",
        scan_with(range_min=5.0),
        "scan: message dropped: range_min 5 m, range_max 3.5 m",
        True,
    ),
    ("scan", scan_with(ranges=[]), "scan: message dropped: 0 readings", True),
    ("scan", scan_with(ranges=[NAN] * 360), "stopping: scan blind", True),
    ("scan", scan_with(ranges=[-INF] * 360), "stopping: scan blind", True),
    ("scan", scan_with(ranges=[0.05] * 360), "stopping: scan blind", True),  # all < range_min
    ("odom", odom_with("pose.pose.position.x", NAN), "odom: message dropped: pose x is nan", True),
    (
        "odom",
        odom_with("pose.pose.orientation.w", 0.2),
        "odom: message dropped: orientation quaternion of norm",
        True,
    ),
    (
        "bearings",
        rows_with(_no_agent),
        "/navigator/bearings: message dropped: agent 7 does not exist (1..4)",
        True,
    ),
    (
        "relative",
        rows_with(_nan_range),
        "relative_agents: message dropped: agent 0: range nan m",
        False,
    ),
    (
        "relative",
        rows_with(_twice),
        "relative_agents: message dropped: agent 0 appears twice",
        False,
    ),
    (
        "relative",
        _float32_range,
        "relative_agents: message dropped: field range: offset 16, datatype 7, count 1 where",
        False,
    ),
    (
        "relative",
        _short_data,
        "relative_agents: message dropped: 28 bytes of data for 1 points of 32",
        False,
    ),
]


def test_hostile_inputs_never_crash_the_node_and_stop_the_robot_where_data_is_unusable():
    """Each bad message for 1.2 s among good ones, then 0.8 s of good ones: the node lives,
    says each reason once (throttled), and commands zero while the data is unusable."""
    ages = [f"{k}_max_age_s:=0.3" for k in ("scan", "odom", "bearings", "relative")]
    proc = start_node(*[arg for a in ages for arg in ("-p", a)])
    rclpy.init()
    robot = StandInRobot([(2.5, 0.8, 0.3)])
    phases = []
    try:
        robot.wait_matched()
        robot.run(2.0)
        for name, bad, _, _ in HOSTILE:
            robot.bad = {name: bad}
            t0 = time.monotonic()
            robot.run(1.2)
            phases.append([m for t, m in robot.commands if t > t0 + 0.7])
            robot.bad = {}
            robot.run(0.8)
        assert proc.poll() is None
    finally:
        robot.close()
        rclpy.try_shutdown()
        out = stop_node(proc)
    for (name, _, said, stops), late in zip(HOSTILE, phases):
        assert late, f"no command during {said}"
        moving = [m for m in late if m.accel.linear.x != 0.0 or m.accel.angular.z != 0.0]
        if stops:
            assert not moving, f"{said}: {len(moving)} of {len(late)} commands not zero"
            assert all(m.header.frame_id == "robot_0/base_link" for m in late)
        else:
            assert moving, f"{said}: the robot stopped"
    warnings = "\n".join(line.split("]: ", 1)[-1] for line in out.splitlines() if "WARN" in line)
    for _, _, said, _ in HOSTILE:
        expected = 3 if "blind" in said else 1  # one stop per blind phase; drops: throttled
        assert warnings.count(said) == expected, (
            f"{said!r} {warnings.count(said)} times in\n{warnings}"
        )


def test_with_sim_time_a_stalled_clock_does_not_stall_the_stop():
    """A network partition cuts /clock with the data: the controller's watchdog runs on the
    wall clock, so the robot gets zero commands at the control rate, not its last command."""
    from rosgraph_msgs.msg import Clock

    proc = start_node("-p", "use_sim_time:=true")
    rclpy.init()
    robot = StandInRobot([])
    clock = robot.node.create_publisher(Clock, "/clock", 10)
    ticks = robot.node.create_timer(
        0.01, lambda: clock.publish(Clock(clock=stamp(robot.node, robot.rng)))
    )
    try:
        robot.wait_matched()
        moving = [m for m in robot.run(3.0) if m.accel.linear.x != 0.0]
        assert moving  # it drove
        robot.node.destroy_timer(ticks)  # the partition: no /clock, no data
        t0 = time.monotonic()
        while time.monotonic() - t0 < 3.0:
            robot.executor.spin_once(timeout_sec=0.05)
        after = [m for t, m in robot.commands if t > t0 + 1.0]  # past the 0.5 s maximum ages
    finally:
        robot.close()
        rclpy.try_shutdown()
        out = stop_node(proc)
    assert len(after) >= 15, len(after)  # ~10 Hz for 2 s
    assert all(m.accel.linear.x == 0.0 and m.accel.angular.z == 0.0 for m in after)
    assert "stopping: scan (" in out


@pytest.mark.parametrize("scan_hz", [10.0, 5.0])
def test_sync_scan_warns_when_the_lidar_does_not_run_at_the_control_rate(scan_hz: float):
    """``sync: scan`` makes each scan one control step of dt_s (0.1 s): a 5 Hz lidar (the
    LDS-01's rate) would run the controller at half its rate, so the node says so and what to
    do, and steps on every scan all the same; at 10 Hz (+/-20 % jitter) it says nothing."""
    proc = start_node("-p", "sync:=scan")
    rclpy.init()
    robot = StandInRobot([], rates_hz={**RATES_HZ, "scan": scan_hz})
    try:
        robot.wait_matched()
        commands = robot.run(6.0)
    finally:
        robot.close()
        rclpy.try_shutdown()
        out = stop_node(proc)
    rate_hz = len(commands) / 6.0
    assert 0.7 * scan_hz <= rate_hz <= 1.2 * scan_hz, rate_hz  # one command per scan
    warned = [line for line in out.splitlines() if "WARN" in line and "scan: period" in line]
    if scan_hz == 10.0:
        assert not warned, out
    else:
        assert len(warned) == 1, out  # throttled: once per 5 s
        assert "but dt_s is 0.100 s" in warned[0] and "sync 'timer'" in warned[0], warned[0]


def test_a_lidar_mounted_off_base_link_and_backwards_is_used_where_it_is():
    """The lidar 0.2 m ahead of base_link, mounted backwards (yaw 180 deg), frame base_scan: told
    so by its three parameters, the node goes round the disc on the path without contact, as
    with the lidar at the origin, and says how it reads the frame."""
    proc = start_node("-p", "scan_frame_x_m:=0.2", "-p", "scan_frame_yaw_deg:=180.0")
    rclpy.init()
    disc = (1.6, 0.0, 0.3)
    robot = StandInRobot([disc], mount=(0.2, 0.0, math.pi))
    try:
        robot.wait_matched()
        robot.run(15.0)
        path = np.array(robot.path)
    finally:
        robot.close()
        rclpy.try_shutdown()
        out = stop_node(proc)
    gap = np.hypot(path[:, 1] - disc[0], path[:, 2] - disc[1]) - disc[2]
    assert gap.min() > LIMITS.body_radius_m, gap.min()
    assert path[-1, 1] > disc[0] and np.abs(path[:, 2]).max() > 0.3  # it went round it
    assert "scan frame 'base_scan': at x 0.2 m, y 0 m, yaw 180 deg in base_link" in out, out


def test_a_scan_in_base_link_with_a_mount_set_is_warned_about_and_each_new_frame_said():
    """A scan already in base_link (a driver that moved it there) with the mount pose set would
    be moved twice: the node says so, as a warning; when the frame changes to the lidar's it
    says how it reads that one, as information (and lives: rclpy refuses a call site that
    changes its severity)."""
    proc = start_node("-p", "scan_frame_x_m:=0.2")
    rclpy.init()
    robot = StandInRobot([], scan_frame="robot_0/base_link")
    try:
        robot.wait_matched()
        robot.run(2.0)
        robot.scan_frame = "base_scan"
        moving = [m for m in robot.run(2.0) if m.accel.linear.x != 0.0]
        assert proc.poll() is None and moving
    finally:
        robot.close()
        rclpy.try_shutdown()
        out = stop_node(proc)
    said = [line for line in out.splitlines() if "scan frame" in line]
    assert len(said) == 2, out
    assert "WARN" in said[0] and "'robot_0/base_link' is a body frame" in said[0], said[0]
    assert "set the three scan_frame_* to 0" in said[0], said[0]
    assert "INFO" in said[1] and "scan frame 'base_scan': at x 0.2 m" in said[1], said[1]
