"""``navigator``: the virtual agent 0. Integrates its own trajectory (random goals drawn from the
world seed exactly as the offline world does, or fixed goals from parameters, or a
``/navigator/goal`` PoseStamped), publishes ``/navigator/odom`` for the simulator, and
broadcasts the bearings theta_0j it measures (``/navigator/antenna``) to every follower in
range on ``/navigator/bearings`` (``formation_control.wire.bearings``: one row per follower
heard).

Lockstep: on the antenna message of step k it broadcasts, then advances to k+1.
"""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from sensor_msgs.msg import PointCloud2

from formation_control.nodes.conversions import stamp_ns, state_to_odometry
from formation_control.nodes.params import NavigatorNodeParams
from formation_control.nodes.ros_params import declare, refuse_unknown_overrides
from formation_control.nodes.runner import RELIABLE, run_node
from sim_world.navigator import Navigators, goal_reached, navigator_step
from sim_world.params import WorldParams
from sim_world.rng import world_generators


class NavigatorNode(Node):
    def __init__(self) -> None:
        super().__init__("navigator")
        self.world_params = declare(self, WorldParams)
        self.p = declare(self, NavigatorNodeParams)
        refuse_unknown_overrides(self)
        if len(self.p.goals_xy_m) % 2:
            raise ValueError("goals_xy_m needs an even number of values (x, y pairs)")
        self.plan = Navigators(
            self.world_params, [world_generators(self.p.world_seed)["navigator"]]
        )  # one world
        self.fixed_goals = [np.array(g) for g in np.reshape(self.p.goals_xy_m, (-1, 2))]
        self.k = 0
        self.pub_odom = self.create_publisher(Odometry, "/navigator/odom", RELIABLE)
        self.pub_bearings = self.create_publisher(PointCloud2, "/navigator/bearings", RELIABLE)
        self.create_subscription(PointCloud2, "/navigator/antenna", self.on_antenna, RELIABLE)
        self.create_subscription(PoseStamped, "/navigator/goal", self.on_goal, 10)

    def on_goal(self, msg: PoseStamped) -> None:
        self.fixed_goals = [np.array([msg.pose.position.x, msg.pose.position.y])]
        self.get_logger().info(f"new goal ({msg.pose.position.x:.2f}, {msg.pose.position.y:.2f})")

    def step(self) -> np.ndarray:
        """The next state (5,): toward the seed's goals, or the fixed ones."""
        if not self.fixed_goals:
            return self.plan.step()[0]
        goal = self.fixed_goals[0][None]  # (1, 2)
        self.plan.state = navigator_step(self.plan.state, goal, self.world_params)
        if goal_reached(self.plan.state, goal, self.world_params)[0] and len(self.fixed_goals) > 1:
            self.fixed_goals.pop(0)
        return self.plan.state[0]

    def on_antenna(self, msg: PointCloud2) -> None:
        self.pub_bearings.publish(msg)  # the broadcast: theta_0j of every follower heard
        dt = self.world_params.dt_s
        k = round(stamp_ns(msg.header.stamp) * 1e-9 / dt)
        state = self.step()
        self.pub_odom.publish(state_to_odometry(state, (k + 1) * dt, "map", "navigator"))


def main(args: list[str] | None = None) -> None:
    run_node(NavigatorNode, "navigator", args)


if __name__ == "__main__":
    main()
