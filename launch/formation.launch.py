"""ros2 launch formation_control formation.launch.py followers:=4 seed:=0 steps:=1000 \
controller:=ddpg-stream

Every node reads the package's params/world.yaml (the world: one file for every node), then
its own params/<node>.yaml; the arguments override both."""

import os

from ament_index_python.packages import get_package_share_directory
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from launch import LaunchDescription


def nodes(context):
    n = int(LaunchConfiguration("followers").perform(context))
    seed = int(LaunchConfiguration("seed").perform(context))
    steps = int(LaunchConfiguration("steps").perform(context))
    controller = LaunchConfiguration("controller").perform(context)
    slots = [360.0 * i / n for i in range(n)]
    world = {"n_followers": n, "slot_angles_deg": slots}
    params = os.path.join(get_package_share_directory("formation_control"), "params")
    out = [
        Node(
            package="formation_control",
            executable="sim_world",
            name="sim_world",
            parameters=[
                os.path.join(params, "world.yaml"),
                os.path.join(params, "sim_world.yaml"),
                {**world, "world_seed": seed, "steps": steps},
            ],
        ),
        Node(
            package="formation_control",
            executable="navigator",
            name="navigator",
            parameters=[
                os.path.join(params, "world.yaml"),
                os.path.join(params, "navigator.yaml"),
                {**world, "world_seed": seed},
            ],
        ),
    ]
    for i in range(n):
        out.append(
            Node(
                package="formation_control",
                executable="follower_controller",
                namespace=f"robot_{i}",
                name="follower_controller",
                parameters=[
                    os.path.join(params, "world.yaml"),
                    os.path.join(params, "follower_controller.yaml"),
                    {
                        "robot_index": i,
                        "slot_angles_deg": slots,
                        "controller": controller,
                        "use_sim_time": True,
                    },
                ],
            )
        )
    return out


def generate_launch_description() -> LaunchDescription:
    return LaunchDescription(
        [
            DeclareLaunchArgument("followers", default_value="4"),
            DeclareLaunchArgument("seed", default_value="0"),
            DeclareLaunchArgument("steps", default_value="0"),
            DeclareLaunchArgument(
                "controller",
                default_value="ddpg-stream",
                description="ddpg-<cost> (shipped policy), stream-controller, apf-controller "
                "or tracking",
            ),
            OpaqueFunction(function=nodes),
        ]
    )
