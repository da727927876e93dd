"""``follower_controller``: one per robot, started in its namespace (``robot_<i>``).

Subscribes ``scan`` (any LaserScan geometry, resampled to the controller's), ``odom``,
``relative_agents`` and ``/navigator/bearings`` (PointCloud2 tables of
``formation_control.wire``); runs stream avoidance and a controller
(the core's, for W = F = 1: a shipped ONNX policy through ONNX Runtime, or a classical one);
publishes ``cmd_accel`` (AccelStamped: the paper's inputs), ``cmd_vel`` (Twist, or
TwistStamped by parameter: accelerations integrated over dt and clipped to the limits) and
its virtual cylinders (``cylinders``, MarkerArray, sent when they change: not while both sides
stay clear).

``sync: timer`` (the default, a robot's drivers): a step every dt_s from the latest good input
of each kind, whatever their rates and stamps. ``sync: scan``: a step on every good scan, from
the latest of the others, the command stamped with the scan's stamp (a control loop paced by
its lidar: no second clock beating against the scans, and no /clock needed; it warns when the
scans' period is not dt_s). ``sync: lockstep``
(the simulator's trial): a step when scan, odom, relative and bearings of one stamp have
arrived. Every message is checked first (``checks``); a bad one is dropped with a warning per
reason. The robot stops (stamped zero commands, for ``stop_hold_s``) while scan, odom or
bearings are older than their maximum age or the lidar is blind. Spins rclpy's EventsExecutor
unless ``executor`` is 'single' (docs/INTERFACES.md: measured latency).
"""

from __future__ import annotations

import math
import time

import numpy as np
from geometry_msgs.msg import AccelStamped, Twist, TwistStamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import LaserScan, PointCloud2
from visualization_msgs.msg import MarkerArray

from formation_control.formation import FormationSetup
from formation_control.methods import controller_factory
from formation_control.nodes.checks import (
    ReasonThrottle,
    StampPeriod,
    odometry_problem,
    period_problem,
    scan_is_blind,
    scan_problem,
)
from formation_control.nodes.conversions import (
    ScanResampler,
    cylinders_to_markers,
    odometry_to_state,
    stamp_from_ns,
    stamp_ns,
)
from formation_control.nodes.params import ControllerNodeParams
from formation_control.nodes.ros_params import declare, on_change, refuse_unknown_overrides
from formation_control.nodes.runner import RELIABLE, make_executor, run_node
from formation_control.policy.controller import PolicyController
from formation_control.wire import bearings, relative
from sim_world.beams import BeamGeometry
from sim_world.params import WorldParams
from sim_world.scenario import formation_slots
from sim_world.sensing import Measurements

INPUTS = ("scan", "odom", "relative", "bearings")
REQUIRED = ("scan", "odom", "bearings")  # without a fresh one the robot stops
TOPICS = {  # input -> its topic (relative to the robot's namespace but the broadcast)
    "scan": "scan",
    "odom": "odom",
    "relative": "relative_agents",
    "bearings": "/navigator/bearings",
}
WARN_EVERY_S = 5.0  # a warning's reason is repeated at most this often
BASE_FRAMES = ("base_link", "base_footprint")  # REP 105's body frames: a scan in one is not off it
SCAN_PERIOD_INTERVALS = 20  # sync 'scan': the scan period is the median of this many intervals
SCAN_PERIOD_TOLERANCE = 0.15  # ... and is warned about when off dt_s by more than this fraction


class FollowerControllerNode(Node):
    def __init__(self) -> None:
        super().__init__("follower_controller")
        p = self.p = declare(self, ControllerNodeParams)
        refuse_unknown_overrides(self)
        self.world_params = WorldParams(
            dt_s=p.dt_s,
            n_followers=1,
            formation_radius_m=p.formation_radius_m,
            slot_angles_deg=(p.slot_angles_deg[p.robot_index],),
            v_max_mps=p.v_max_mps,
            omega_max_radps=p.omega_max_radps,
            a_max_mps2=p.a_max_mps2,
            beta_max_radps2=p.beta_max_radps2,
            connection_zone_m=p.connection_zone_m,
            nav_v_max_mps=p.nav_v_max_mps,
            lidar_n_beams=p.lidar_n_beams,
            lidar_angle_min_deg=p.lidar_angle_min_deg,
            lidar_angle_increment_deg=p.lidar_angle_increment_deg,
            lidar_range_max_m=p.lidar_range_max_m,
        )
        self.geom = BeamGeometry(
            p.lidar_n_beams,
            math.radians(p.lidar_angle_min_deg),
            math.radians(p.lidar_angle_increment_deg),
            0.0,
            p.lidar_range_max_m,
        )
        self.resample = ScanResampler(
            self.geom, (p.scan_frame_x_m, p.scan_frame_y_m, math.radians(p.scan_frame_yaw_deg))
        )
        formation = formation_slots(
            WorldParams(
                n_followers=len(p.slot_angles_deg),
                slot_angles_deg=p.slot_angles_deg,
                formation_radius_m=p.formation_radius_m,
            )
        )  # (K, 2) by robot index
        # the python avoidance backend by default: the node then never loads numba (memory);
        # a ModelError exits
        factory = controller_factory(
            p.controller,
            self.world_params,
            model_dir=p.model_dir or None,
            backend=p.avoidance_backend,
            runtime=p.actor_runtime,
        )
        self.controller = factory(
            FormationSetup.one_robot(p.robot_index, formation, self.geom.angles_rad)
        )
        self.controller.reset()
        self.n_agents = len(p.slot_angles_deg) + 1  # the navigator is agent 0
        # name -> (stamp [ns], receive time [ns, age clock], what ``read`` kept) of the last
        # good one
        self.latest: dict[str, tuple[int, int, object]] = {}
        self.blind = False  # the last good scan had no usable reading
        self.last_ns = -1  # stamp of the last lockstep step
        self.stopped_since: int | None = None  # age clock [ns] when the robot was stopped
        self.stop_reasons: tuple[str, ...] = ()
        self.warn = ReasonThrottle(self.get_logger().warning, time.monotonic, WARN_EVERY_S)
        self.scan_period = StampPeriod(SCAN_PERIOD_INTERVALS)
        self.scan_frame: str | None = None  # the last scan's frame_id, said when it changes
        frame = f"robot_{p.robot_index}/base_link"
        # one command message of each type, refilled every step (publish serialises it at once)
        self.cmd_accel = AccelStamped()
        self.cmd_accel.header.frame_id = frame
        vel_type = TwistStamped if p.cmd_vel_stamped else Twist
        self.cmd_vel = vel_type()
        if p.cmd_vel_stamped:
            self.cmd_vel.header.frame_id = frame
        self.pub_accel = self.create_publisher(AccelStamped, "cmd_accel", RELIABLE)
        self.pub_vel = self.create_publisher(vel_type, "cmd_vel", RELIABLE)
        self.pub_cyl = self.create_publisher(MarkerArray, "cylinders", 10)
        # the last cylinders message sent cleared both sides: a repeat would change nothing in
        # RViz or a bag, and at 16 robots the markers were 8 % of a follower's time
        self.cylinders_clear = False
        self.create_subscription(
            LaserScan, "scan", lambda m: self.on_input("scan", m), qos_profile_sensor_data
        )
        self.create_subscription(Odometry, "odom", lambda m: self.on_input("odom", m), RELIABLE)
        for name in ("relative", "bearings"):
            self.create_subscription(
                PointCloud2, TOPICS[name], lambda m, n=name: self.on_input(n, m), RELIABLE
            )
        # ages of the inputs, and the timer mode's steps, on the wall clock (steady): with
        # use_sim_time a stalled /clock must not stall the watchdog; lockstep runs on the
        # simulator's time, which stands still while it waits for the commands of a step
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.age_clock = steady if p.sync != "lockstep" else None
        if p.sync == "timer":
            self.create_timer(p.dt_s, self.on_tick, clock=self.age_clock)
        elif p.sync == "scan":  # between scans only the watchdog: no scan, no step
            self.create_timer(p.dt_s, self.stop_if_unusable, clock=self.age_clock)
        else:
            self.create_timer(0.1, self.watchdog)
        on_change(self, lambda: self.p, self._set_params)
        model = f" ({p.model_dir})" if p.model_dir else ""
        model += " [torch actor]" if p.actor_runtime == "torch" else ""
        if isinstance(self.controller, PolicyController):
            channel = self.controller.policy.gain.channel
            model += f" [gain policy: {channel}]" if channel != "none" else ""
        self.get_logger().info(
            f"robot {p.robot_index}: {p.controller}{model}, "
            f"slot {p.slot_angles_deg[p.robot_index]} deg, {p.sync}"
        )

    def _set_params(self, p: ControllerNodeParams) -> None:
        self.p = p

    # --- inputs
    def read(self, name: str, msg) -> tuple[object, str | None]:
        """What the node keeps of a message (the message; a measurement table's decoded
        columns) and why it cannot be used, or None."""
        if name == "scan":
            return msg, scan_problem(msg)
        if name == "odom":
            return msg, odometry_problem(msg)
        return (relative if name == "relative" else bearings).read(msg, self.n_agents)

    def on_input(self, name: str, msg) -> None:
        """Check, keep the last good input of each kind; in lockstep, step on a full set."""
        kept, reason = self.read(name, msg)
        if reason:
            self.warn(f"{TOPICS[name]}: message dropped: {reason}")
            return
        t_ns = stamp_ns(msg.header.stamp)
        if name == "scan":
            self.blind = scan_is_blind(msg.ranges, msg.range_min, msg.range_max)
            if msg.header.frame_id != self.scan_frame:
                self.scan_frame = msg.header.frame_id
                said, odd = self.scan_frame_said()
                if odd:  # two call sites: rclpy fixes a call site's severity at its first call
                    self.get_logger().warning(said)
                else:
                    self.get_logger().info(said)
        self.latest[name] = (t_ns, self.age_now_ns(), kept)
        if self.p.sync == "scan" and name == "scan":
            reason = period_problem(self.scan_period.add(t_ns), self.p.dt_s, SCAN_PERIOD_TOLERANCE)
            if reason:
                self.warn(f"{TOPICS[name]}: {reason}")
            if not self.stop_if_unusable():
                self.compute(t_ns)  # stamped as its scan: the command answers that scan
        elif self.p.sync == "lockstep":
            stamps = {self.latest[k][0] for k in INPUTS if k in self.latest}
            if len(self.latest) == len(INPUTS) and len(stamps) == 1 and t_ns > self.last_ns:
                self.last_ns = t_ns
                if not self.stop_if_unusable():
                    self.compute(t_ns)

    def scan_frame_said(self) -> tuple[str, bool]:
        """How the node reads the scan's frame, and whether that looks wrong: a scan already
        in base_link (a driver or filter that transformed it) whose pose is set off it."""
        p = self.p
        pose = (p.scan_frame_x_m, p.scan_frame_y_m, p.scan_frame_yaw_deg)
        if pose == (0.0, 0.0, 0.0):
            return (
                f"scan frame '{self.scan_frame}': taken as base_link's (set scan_frame_x_m, "
                "scan_frame_y_m, scan_frame_yaw_deg to its pose in base_link if it is not)"
            ), False
        said = (
            f"scan frame '{self.scan_frame}': at x {pose[0]:g} m, y {pose[1]:g} m, yaw "
            f"{pose[2]:g} deg in base_link; its readings are moved to base_link's origin"
        )
        if self.scan_frame.rsplit("/", 1)[-1] in BASE_FRAMES:
            return said + (
                f", although '{self.scan_frame}' is a body frame (REP 105), not the lidar's: if "
                "a driver already moved the scan into it, set the three scan_frame_* to 0"
            ), True
        return said, False

    def age_now_ns(self) -> int:
        """Now on the clock the inputs' ages are measured with: the steady clock
        (CLOCK_MONOTONIC, rcutils' steady time, read without building an rclpy Time: this is
        called for every message), or the node's in lockstep."""
        return (
            time.monotonic_ns()
            if self.age_clock is not None
            else self.get_clock().now().nanoseconds
        )

    def age_s(self, name: str, now_ns: int) -> float:
        return (now_ns - self.latest[name][1]) * 1e-9

    def unusable(self, now_ns: int) -> tuple[str, ...]:
        """Why the robot cannot move now: each required input missing or too old, a blind
        lidar."""
        out = []
        for name in REQUIRED:
            limit = getattr(self.p, f"{name}_max_age_s")
            if name not in self.latest:
                out.append(f"{TOPICS[name]} (none yet)")
            elif self.age_s(name, now_ns) > limit:
                out.append(f"{TOPICS[name]} ({self.age_s(name, now_ns):.3f} s old > {limit:g} s)")
        if "scan" in self.latest and self.blind:
            out.append("scan blind (no reading in range, none +Inf)")
        return tuple(out)

    # --- stepping
    def on_tick(self) -> None:
        if not self.stop_if_unusable():
            self.compute(self.get_clock().now().nanoseconds)

    def watchdog(self) -> None:
        """Lockstep: stop while an input is too old (node clock: sim time if use_sim_time)."""
        if self.get_clock().now().nanoseconds > 0:
            self.stop_if_unusable()

    def stop_if_unusable(self) -> bool:
        """Stop (and say why, when the reasons change) if the inputs cannot be used; False
        when they can, saying so if the robot was stopped."""
        now_ns = self.age_now_ns()
        reasons = self.unusable(now_ns)
        if not reasons:
            if self.stopped_since is not None:
                self.get_logger().info("inputs back: controlling")
            self.stopped_since, self.stop_reasons = None, ()
            return False
        if self.stopped_since is None:
            self.stopped_since = now_ns
        causes = tuple(r.split(" (")[0] for r in reasons)  # without the ages, which change
        if causes != tuple(r.split(" (")[0] for r in self.stop_reasons):
            self.get_logger().warning(f"stopping: {'; '.join(reasons)}")
        self.stop_reasons = reasons
        held_s = (now_ns - self.stopped_since) * 1e-9
        if self.p.stop_hold_s == 0.0 or held_s <= self.p.stop_hold_s:
            self.publish(self.get_clock().now().nanoseconds, 0.0, 0.0, 0.0, 0.0)
        return True

    def measurements(self, now_ns: int) -> Measurements:
        i = self.p.robot_index
        ranges = self.resample(self.latest["scan"][2])
        state = odometry_to_state(self.latest["odom"][2])
        rng, brg, ok = (
            np.full(self.n_agents, np.nan),
            np.zeros(self.n_agents),
            np.zeros(self.n_agents, bool),
        )
        fresh = "relative" in self.latest and (
            self.age_s("relative", now_ns) <= self.p.relative_max_age_s
        )
        if fresh:
            ids, r, b = self.latest["relative"][2]
            live = ids != i + 1  # never itself
            rng[ids[live]], brg[ids[live]], ok[ids[live]] = r[live], b[live], True
        agent, bb = self.latest["bearings"][2]
        heard = np.flatnonzero(agent == i + 1)
        return Measurements(
            scan_m=ranges[None, None],
            speed_mps=np.array([[state[2]]]),
            heading_rad=np.array([[state[3]]]),
            yaw_rate_radps=np.array([[state[4]]]),
            range_m=rng[None, None],
            bearing_rad=brg[None, None],
            in_range=ok[None, None],
            broadcast_bearing_rad=np.array([[bb[heard[0]] if len(heard) else 0.0]]),
            broadcast_valid=np.array([[len(heard) > 0]]),
        )

    def compute(self, t_ns: int) -> None:
        m = self.measurements(self.age_now_ns())
        u = self.controller.act(m)[0, 0]
        a = float(np.clip(u[0], -self.p.a_max_mps2, self.p.a_max_mps2))
        beta = float(np.clip(u[1], -self.p.beta_max_radps2, self.p.beta_max_radps2))
        self.publish(t_ns, a, beta, float(m.speed_mps[0, 0]), float(m.yaw_rate_radps[0, 0]))
        cylinders = getattr(self.controller, "cylinders", None)
        if cylinders is not None and self.pub_cyl.get_subscription_count() > 0:
            cyl, avoid = cylinders
            clear = not avoid[0, 0].any()
            if not (clear and self.cylinders_clear):
                self.pub_cyl.publish(
                    cylinders_to_markers(
                        cyl.centre_m[0, 0],
                        cyl.radius_m[0, 0],
                        avoid[0, 0],
                        t_ns,
                        f"robot_{self.p.robot_index}/base_link",
                    )
                )
            self.cylinders_clear = clear

    def publish(self, t_ns: int, a: float, beta: float, v: float, omega: float) -> None:
        """The command stamped ``t_ns`` (its inputs' stamp in lockstep, its scan's with ``sync:
        scan``, else the node clock)."""
        cmd, vel = self.cmd_accel, self.cmd_vel
        cmd.header.stamp = stamp_from_ns(t_ns)
        cmd.accel.linear.x, cmd.accel.angular.z = a, beta
        self.pub_accel.publish(cmd)
        twist = vel.twist if self.p.cmd_vel_stamped else vel
        if self.p.cmd_vel_stamped:
            vel.header.stamp = cmd.header.stamp
        twist.linear.x = float(np.clip(v + a * self.p.dt_s, 0.0, self.p.v_max_mps))
        twist.angular.z = float(
            np.clip(omega + beta * self.p.dt_s, -self.p.omega_max_radps, self.p.omega_max_radps)
        )
        self.pub_vel.publish(vel)


def main(args: list[str] | None = None) -> None:
    run_node(
        FollowerControllerNode,
        "follower_controller",
        args,
        executor_of=lambda node: make_executor(node.p.executor),
    )


if __name__ == "__main__":
    main()
