"""``sim_world``: owns the world (the same core as training) and publishes each robot's sensors.

Per follower i under ``robot_<i>/``: ``scan`` (LaserScan, reliable: it matches sensor-data
subscribers too), ``odom`` (Odometry in ``robot_<i>/odom``), ``relative_agents``
(``formation_control.wire.relative``); ``/navigator/antenna`` (what agent 0's antenna array
measures, ``wire.bearings``), ``/world/markers`` (obstacles, for display),
``/world/contacts`` (``wire.contacts``), ``/clock``, TF (REP 105: ``map -> robot_<i>/odom``
static, ``robot_<i>/odom -> robot_<i>/base_link`` and ``map -> navigator`` every step; the
simulator's odometry does not drift, so ``robot_<i>/odom`` is ``map``), and after every step
``/sim_world/published`` (diagnostic_msgs/DiagnosticArray: how many messages it has published
on each topic, so a recording can count what it lost). Reads ``robot_<i>/cmd_accel`` (or
``cmd_vel``) and ``/navigator/odom``. Lockstep: step k+1 starts when every command stamped t_k
and the navigator's state for t_{k+1} arrived, or the deadline passed (counted as a miss).
"""

from __future__ import annotations

import time

import numba
import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import AccelStamped, Twist
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import LaserScan, PointCloud2
from std_msgs.msg import Bool
from visualization_msgs.msg import Marker, MarkerArray

from formation_control.nodes.conversions import (
    odometry_to_state,
    ranges_to_scan,
    stamp,
    stamp_ns,
    state_to_odometry,
    to_cloud,
    transform,
)
from formation_control.nodes.params import SimNodeParams
from formation_control.nodes.ros_params import declare, refuse_unknown_overrides
from formation_control.nodes.runner import LATCHED, RELIABLE, make_executor, run_node
from formation_control.nodes.tf import TFBroadcaster
from formation_control.wire import bearings, contacts, relative
from sim_world.dynamics import braking_inputs
from sim_world.metrics import CONTACT_OBSTACLE, CONTACT_PAIR
from sim_world.params import WorldParams
from sim_world.world import World


class SimWorldNode(Node):
    def __init__(self) -> None:
        super().__init__("sim_world")
        # one world: the lidar's and the measurements' thread-parallel loops over worlds have
        # one iteration, and waking their worker threads cost more than the work (16 followers,
        # in-process, the cores busy: 36 -> 10 ms of CPU per step with one thread)
        numba.set_num_threads(1)
        self.world_params = declare(self, WorldParams)
        self.p = declare(self, SimNodeParams)
        refuse_unknown_overrides(self)
        self.world = World(self.world_params, [self.p.world_seed])
        F = self.world.n_followers
        self.k = 0
        self.missed_deadlines = 0
        self._accel = np.zeros((1, F, 2))
        self._got = np.zeros(F, dtype=bool)
        self._last_cmd_k = np.zeros(F, dtype=np.int64)  # step of each robot's last command
        self.commandless = 0  # (robot, step) pairs stepped without a command of that period
        self._nav_next: np.ndarray | None = None
        self.pub_clock = self.create_publisher(Clock, "/clock", 10)
        # reliable: a recorder subscribing reliably loses no scan, while the controllers'
        # best-effort (sensor data) subscriptions match it as well
        self.pub_scan = [
            self.create_publisher(LaserScan, f"robot_{i}/scan", RELIABLE) for i in range(F)
        ]
        self.pub_odom = [
            self.create_publisher(Odometry, f"robot_{i}/odom", RELIABLE) for i in range(F)
        ]
        self.pub_rel = [
            self.create_publisher(PointCloud2, f"robot_{i}/relative_agents", RELIABLE)
            for i in range(F)
        ]
        self.pub_antenna = self.create_publisher(PointCloud2, "/navigator/antenna", RELIABLE)
        self.pub_world = self.create_publisher(MarkerArray, "/world/markers", RELIABLE)
        self.pub_contacts = self.create_publisher(PointCloud2, "/world/contacts", RELIABLE)
        self.tf = TFBroadcaster(self) if self.p.publish_tf else None
        if self.tf is not None:
            self.tf.send_static(
                [transform(stamp(0.0), "map", f"robot_{i}/odom", 0.0, 0.0, 0.0) for i in range(F)]
            )
        self.pub_published = self.create_publisher(
            DiagnosticArray, "/sim_world/published", RELIABLE
        )
        # publisher -> messages it published (named by topic only when reported)
        self.published: dict = {}
        for i in range(F):
            if self.p.command_interface == "accel":
                self.create_subscription(
                    AccelStamped,
                    f"robot_{i}/cmd_accel",
                    lambda m, i=i: self.on_accel(i, m),
                    RELIABLE,
                )
            else:
                self.create_subscription(
                    Twist, f"robot_{i}/cmd_vel", lambda m, i=i: self.on_vel(i, m), RELIABLE
                )
        self.create_subscription(Odometry, "/navigator/odom", self.on_navigator, RELIABLE)
        self._recorder_ready = False
        if self.p.wait_for_recorder:
            self.create_subscription(
                Bool, "/trial_recorder/ready", self.on_recorder_ready, LATCHED
            )
        self._started = False
        # set by a callback to end the run with this exit code (an exception raised in a
        # callback would reach the EventsExecutor's error log as FATAL, not the spin loop)
        self.exit_code: int | None = None
        self._t_publish = time.monotonic()
        period = 0.05 if self.p.mode == "lockstep" else self.world_params.dt_s
        self.timer = self.create_timer(period, self.on_timer)
        self.get_logger().info(f"world seed {self.p.world_seed}, {F} followers, {self.p.mode}")

    # --- inputs
    def on_accel(self, i: int, msg: AccelStamped) -> None:
        if self.p.mode == "lockstep" and stamp_ns(msg.header.stamp) != self._t_ns():
            return
        self._accel[0, i] = [msg.accel.linear.x, msg.accel.angular.z]
        self._got[i] = True
        self.try_step()

    def on_vel(self, i: int, msg: Twist) -> None:
        dt, s = self.world_params.dt_s, self.world.state[0, i]
        self._accel[0, i] = [(msg.linear.x - s[2]) / dt, (msg.angular.z - s[4]) / dt]
        self._got[i] = True
        self.try_step()

    def on_recorder_ready(self, msg: Bool) -> None:
        self._recorder_ready = self._recorder_ready or msg.data

    def on_navigator(self, msg: Odometry) -> None:
        if self.p.mode == "lockstep" and stamp_ns(msg.header.stamp) != self._t_ns(self.k + 1):
            return
        self._nav_next = odometry_to_state(msg)
        self.try_step()

    # --- stepping
    def _t_ns(self, k: int | None = None) -> int:
        return stamp_ns(stamp((self.k if k is None else k) * self.world_params.dt_s))

    def ready_to_start(self) -> bool:
        F = self.world.n_followers
        cmd = "cmd_accel" if self.p.command_interface == "accel" else "cmd_vel"
        ok = all(
            self.count_publishers(f"{self.get_namespace().rstrip('/')}/robot_{i}/{cmd}") >= 1
            for i in range(F)
        )
        ok &= all(
            pub.get_subscription_count() >= self.p.min_scan_subscribers for pub in self.pub_scan
        )
        ok &= self._recorder_ready or not self.p.wait_for_recorder
        return (
            ok
            and self.count_publishers("/navigator/odom") >= 1
            and self.pub_antenna.get_subscription_count() >= 1
        )

    def on_timer(self) -> None:
        if not self._started:
            if self.ready_to_start():
                self._started = True
                self.get_logger().info("all nodes matched: starting")
                self.publish_step()
            elif time.monotonic() - self._t_publish > self.p.discovery_timeout_s:
                self.get_logger().error("timed out waiting for controllers / navigator")
                self.exit_code = 1
            return
        if self.p.mode == "realtime":
            self.advance()
        elif time.monotonic() - self._t_publish > self.p.lockstep_deadline_s:
            self.missed_deadlines += 1
            self.get_logger().warning(
                f"step {self.k}: deadline passed ({int(self._got.sum())} commands)"
            )
            self.advance()

    def try_step(self) -> None:
        if (
            self.p.mode == "lockstep"
            and self._started
            and self._got.all()
            and self._nav_next is not None
        ):
            self.advance()

    def inputs(self) -> np.ndarray:
        """(1, F, 2): this step's commands; a robot without one holds its velocity (zero
        acceleration) until ``cmd_timeout_s`` after its last command, then brakes to rest."""
        wp = self.world_params
        self._last_cmd_k[self._got] = self.k
        self.commandless += int(np.count_nonzero(~self._got))
        timed_out = (self.k - self._last_cmd_k) * wp.dt_s >= self.p.cmd_timeout_s
        brake = braking_inputs(self.world.state, wp.dt_s, wp.a_max_mps2, wp.beta_max_radps2)
        held = np.where(timed_out[None, :, None], brake, 0.0)
        return np.where(self._got[None, :, None], self._accel, held)

    def advance(self) -> None:
        nav = None if self._nav_next is None else self._nav_next[None]
        self.world.step(self.inputs(), nav_state=nav)
        self.k += 1
        self._got[:] = False
        self._nav_next = None
        kinds = (
            self.world.obstacle_contact[0] * CONTACT_OBSTACLE
            + self.world.pair_contact[0] * CONTACT_PAIR
        )
        rows = contacts.encode(self.world.state[0, :, :2], kinds.astype(np.uint8))
        t_now = stamp(self.k * self.world_params.dt_s)
        self.send(self.pub_contacts, to_cloud(rows, t_now, "map"))
        if self.k % 100 == 0:
            self.get_logger().info(f"step {self.k} done")
        if self.p.steps and self.k >= self.p.steps:
            self.publish_counts(self.k * self.world_params.dt_s)
            self.get_logger().info(
                f"done: {self.k} steps, {self.missed_deadlines} missed deadlines, "
                f"{self.commandless} robot-steps without a new command"
            )
            self.exit_code = 0
            return
        self.publish_step()

    def publish_step(self) -> None:
        w, t = self.world, self.k * self.world_params.dt_s
        m = w.measure()
        self.send(self.pub_clock, Clock(clock=stamp(t)))
        F, t_msg = w.n_followers, stamp(t)
        ids = np.arange(F + 1)
        for i in range(F):
            self.send(
                self.pub_odom[i],
                state_to_odometry(w.state[0, i], t, f"robot_{i}/odom", f"robot_{i}/base_link"),
            )
            seen = m.in_range[0, i]  # (F + 1,): in the connection zone, never itself
            rows = relative.encode(ids[seen], m.range_m[0, i, seen], m.bearing_rad[0, i, seen])
            self.send(self.pub_rel[i], to_cloud(rows, t_msg, f"robot_{i}/base_link"))
        heard = m.broadcast_valid[0]
        rows = bearings.encode(ids[1:][heard], m.broadcast_bearing_rad[0][heard])
        self.send(self.pub_antenna, to_cloud(rows, t_msg, "map"))
        if self.tf is not None:
            self.tf.send(
                [
                    transform(
                        t_msg, f"robot_{i}/odom", f"robot_{i}/base_link", *w.state[0, i, [0, 1, 3]]
                    )
                    for i in range(F)
                ]
                + [transform(t_msg, "map", "navigator", *w.nav_state[0, [0, 1, 3]])]
            )
        self.send(self.pub_world, self.world_markers(t))
        for i in range(F):
            self.send(
                self.pub_scan[i],
                ranges_to_scan(
                    m.scan_m[0, i], w.geom, t, f"robot_{i}/base_link", self.world_params.dt_s
                ),
            )
        self.publish_counts(t)
        self._t_publish = time.monotonic()

    def send(self, pub, msg) -> None:
        pub.publish(msg)
        self.published[pub] = self.published.get(pub, 0) + 1

    def publish_counts(self, t: float) -> None:
        """How many messages went out on each topic so far (this message not included)."""
        counts = {pub.topic_name: n for pub, n in self.published.items()}
        status = DiagnosticStatus(
            level=DiagnosticStatus.OK,
            name="sim_world: messages published",
            hardware_id="sim_world",
            values=[KeyValue(key=k, value=str(v)) for k, v in sorted(counts.items())],
        )
        msg = DiagnosticArray(status=[status])
        msg.header.stamp = stamp(t)
        self.pub_published.publish(msg)

    def world_markers(self, t: float) -> MarkerArray:
        """Obstacles (ns ``obstacles``, id = obstacle slot, DELETE = absent) and the followers'
        formation slots (ns ``slots``, id = follower index) in ``map``, for display."""
        out = MarkerArray()
        w = self.world
        for o, (c, r) in enumerate(zip(w.obs_centre_m[0], w.obs_radius_m[0])):
            mk = self._marker(t, "obstacles", o, Marker.CYLINDER, c, float(2 * r) or 0.01, 0.5)
            mk.action = Marker.ADD if r > 0 else Marker.DELETE
            mk.color.a, mk.color.r, mk.color.g, mk.color.b = 0.8, 0.5, 0.5, 0.5
            out.markers.append(mk)
        for i, slot in enumerate(w.nav_state[0, :2] + w.slots_m):
            mk = self._marker(t, "slots", i, Marker.SPHERE, slot, 0.15, 0.15)
            mk.color.a, mk.color.g, mk.color.b = 0.9, 0.8, 1.0
            out.markers.append(mk)
        return out

    @staticmethod
    def _marker(t: float, ns: str, i: int, kind: int, xy: np.ndarray, size_m: float, h_m: float):
        mk = Marker()
        mk.header.stamp, mk.header.frame_id, mk.ns, mk.id = stamp(t), "map", ns, i
        mk.type, mk.action = kind, Marker.ADD
        mk.pose.position.x, mk.pose.position.y = float(xy[0]), float(xy[1])
        mk.pose.orientation.w = 1.0
        mk.scale.x = mk.scale.y = size_m
        mk.scale.z = h_m
        return mk


def main(args: list[str] | None = None) -> None:
    run_node(
        SimWorldNode,
        "sim_world",
        args,
        executor_of=lambda node: make_executor(node.p.executor),
        exit_code_of=lambda node: node.exit_code,
    )


if __name__ == "__main__":
    main()
