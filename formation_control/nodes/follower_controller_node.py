"""``follower_controller``: one per robot, started in its namespace (``robot_<i>``).

Subscribes ``scan`` (any LaserScan geometry, resampled to the controller's), ``odom``,
``relative_agents`` and ``/navigator/bearings``; runs stream avoidance and a controller
(the core's, for W = F = 1: a shipped ONNX policy through ONNX Runtime, or a classical one);
publishes ``cmd_accel`` (AccelStamped: the paper's inputs),
``cmd_vel`` (Twist: accelerations integrated over dt and clipped to the limits) and its
virtual cylinders (``cylinders``, MarkerArray). A step runs when scan, odom, relative and
bearings of the same stamp have arrived; a zero command goes out while any of them is older
than ``data_timeout_s``. Spins rclpy's EventsExecutor unless ``executor`` is 'single'
(docs/INTERFACES.md: measured latency).
"""

from __future__ import annotations

import math

import numpy as np
from geometry_msgs.msg import AccelStamped, Twist
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import LaserScan
from visualization_msgs.msg import Marker, MarkerArray

from formation_control.formation import FormationSetup
from formation_control.methods import controller_factory
from formation_control.nodes.conversions import (
    ScanResampler,
    cylinders_to_markers,
    markers_stamp_ns,
    markers_to_bearings,
    odometry_to_state,
    stamp_from_ns,
    stamp_ns,
)
from formation_control.nodes.params import ControllerNodeParams
from formation_control.nodes.ros_params import declare
from formation_control.nodes.runner import RELIABLE, make_executor, run_node
from sim_world.beams import BeamGeometry
from sim_world.params import WorldParams
from sim_world.scenario import formation_slots
from sim_world.sensing import Measurements

INPUTS = ("scan", "odom", "relative", "bearings")


class FollowerControllerNode(Node):
    def __init__(self) -> None:
        super().__init__("follower_controller")
        p = self.p = declare(self, ControllerNodeParams)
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
        self.resample = ScanResampler(self.geom)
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
        )
        self.controller = factory(
            FormationSetup.one_robot(p.robot_index, formation, self.geom.angles_rad)
        )
        self.controller.reset()
        self.latest: dict[str, tuple[int, object]] = {}
        self.last_ns = -1
        self.stale = False
        # one command message of each type, refilled every step (publish serialises it at once)
        self.cmd_accel = AccelStamped()
        self.cmd_accel.header.frame_id = f"robot_{p.robot_index}/base_link"
        self.cmd_vel = Twist()
        self.pub_accel = self.create_publisher(AccelStamped, "cmd_accel", RELIABLE)
        self.pub_vel = self.create_publisher(Twist, "cmd_vel", RELIABLE)
        self.pub_cyl = self.create_publisher(MarkerArray, "cylinders", 10)
        self.create_subscription(
            LaserScan,
            "scan",
            lambda m: self.on_input("scan", stamp_ns(m.header.stamp), m),
            qos_profile_sensor_data,
        )
        self.create_subscription(
            Odometry,
            "odom",
            lambda m: self.on_input("odom", stamp_ns(m.header.stamp), m),
            RELIABLE,
        )
        self.create_subscription(
            MarkerArray,
            "relative_agents",
            lambda m: self.on_input("relative", markers_stamp_ns(m), m),
            RELIABLE,
        )
        self.create_subscription(
            MarkerArray,
            "/navigator/bearings",
            lambda m: self.on_input("bearings", markers_stamp_ns(m), m),
            RELIABLE,
        )
        self.create_timer(0.1, self.watchdog)
        model = f" ({p.model_dir})" if p.model_dir else ""
        self.get_logger().info(
            f"robot {p.robot_index}: {p.controller}{model}, "
            f"slot {p.slot_angles_deg[p.robot_index]} deg"
        )

    def on_input(self, name: str, t_ns: int, msg) -> None:
        self.latest[name] = (t_ns, msg)
        stamps = {self.latest[k][0] for k in INPUTS if k in self.latest}
        if len(self.latest) == len(INPUTS) and len(stamps) == 1 and t_ns > self.last_ns:
            self.last_ns = t_ns
            self.stale = False
            self.compute(t_ns)

    def measurements(self) -> Measurements:
        i = self.p.robot_index
        ranges = self.resample(self.latest["scan"][1])
        state = odometry_to_state(self.latest["odom"][1])
        rel = self.latest["relative"][1]
        n = max([mk.id for mk in rel.markers] + [i + 1]) + 1
        rng, brg, ok = np.full(n, np.nan), np.zeros(n), np.zeros(n, bool)
        ids, r, b = markers_to_bearings(rel)
        live = np.array([mk.action == Marker.ADD for mk in rel.markers], bool)
        rng[ids[live]], brg[ids[live]], ok[ids[live]] = r[live], b[live], True
        bear = self.latest["bearings"][1]
        bids, _, bb = markers_to_bearings(bear)
        heard = [
            k for k, mk in enumerate(bear.markers) if mk.id == i + 1 and mk.action == Marker.ADD
        ]
        return Measurements(
            scan_m=ranges[None, None],
            speed_mps=np.array([[state[2]]]),
            heading_rad=np.array([[state[3]]]),
            yaw_rate_radps=np.array([[state[4]]]),
            range_m=rng[None, None],
            bearing_rad=brg[None, None],
            in_range=ok[None, None],
            broadcast_bearing_rad=np.array([[bb[heard[0]] if heard else 0.0]]),
            broadcast_valid=np.array([[bool(heard)]]),
        )

    def compute(self, t_ns: int) -> None:
        m = self.measurements()
        u = self.controller.act(m)[0, 0]
        a = float(np.clip(u[0], -self.p.a_max_mps2, self.p.a_max_mps2))
        beta = float(np.clip(u[1], -self.p.beta_max_radps2, self.p.beta_max_radps2))
        self.publish(t_ns, a, beta, float(m.speed_mps[0, 0]), float(m.yaw_rate_radps[0, 0]))
        cylinders = getattr(self.controller, "cylinders", None)
        if cylinders is not None and self.pub_cyl.get_subscription_count() > 0:
            cyl, avoid = cylinders
            self.pub_cyl.publish(
                cylinders_to_markers(
                    cyl.centre_m[0, 0],
                    cyl.radius_m[0, 0],
                    avoid[0, 0],
                    t_ns,
                    f"robot_{self.p.robot_index}/base_link",
                )
            )

    def publish(self, t_ns: int, a: float, beta: float, v: float, omega: float) -> None:
        cmd, vel = self.cmd_accel, self.cmd_vel
        cmd.header.stamp = stamp_from_ns(t_ns)
        cmd.accel.linear.x, cmd.accel.angular.z = a, beta
        self.pub_accel.publish(cmd)
        vel.linear.x = float(np.clip(v + a * self.p.dt_s, 0.0, self.p.v_max_mps))
        vel.angular.z = float(
            np.clip(omega + beta * self.p.dt_s, -self.p.omega_max_radps, self.p.omega_max_radps)
        )
        self.pub_vel.publish(vel)

    def watchdog(self) -> None:
        """Zero command while any input is older than the timeout (node clock: sim time if
        use_sim_time)."""
        now = self.get_clock().now().nanoseconds
        oldest = min((self.latest[k][0] for k in INPUTS if k in self.latest), default=None)
        too_old = (
            oldest is None
            or len(self.latest) < len(INPUTS)
            or now - oldest > self.p.data_timeout_s * 1e9
        )
        if too_old and now > 0:
            if not self.stale:
                self.get_logger().warning("inputs stale: publishing zero commands")
            self.stale = True
            self.pub_accel.publish(AccelStamped())
            self.pub_vel.publish(Twist())


def main(args: list[str] | None = None) -> None:
    run_node(
        FollowerControllerNode,
        "follower_controller",
        args,
        executor_of=lambda node: make_executor(node.p.executor),
    )


if __name__ == "__main__":
    main()
