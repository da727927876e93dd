"""One follower_controller for a real robot:
``ros2 launch formation_control robot.launch.py robot_index:=1 scan_topic:=/scan``.

The node runs in the robot's namespace, reads the package's ``params/world.yaml`` then
``params_file`` (default ``params/turtlebot3.yaml``, a TurtleBot3-like lidar on a timer) then
the node parameters given as arguments (they win over both files: ``sync:=scan``,
``scan_frame_x_m:=0.2``; one not given keeps the file's value), and its lidar, odometry,
measurement, bearing and velocity command topics are remapped to the robot's drivers.
``ros2 launch ... --show-args`` lists the arguments.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from formation_control.methods import METHODS
from launch import LaunchDescription

PACKAGE = "formation_control"
PARAMS = os.path.join(get_package_share_directory(PACKAGE), "params")
ARGUMENTS = [  # the launch's own: name, default, description
    ("namespace", "robot_0", "The robot's namespace (its topics are relative to it)"),
    ("params_file", os.path.join(PARAMS, "turtlebot3.yaml"), "The robot's parameter file"),
    ("scan_topic", "scan", "The lidar's sensor_msgs/LaserScan topic"),
    ("odom_topic", "odom", "The base's nav_msgs/Odometry topic"),
    ("cmd_vel_topic", "cmd_vel", "Where velocity commands go (Twist or TwistStamped)"),
    (
        "relative_topic",
        "relative_agents",
        "The neighbours' range/bearing table (sensor_msgs/PointCloud2, docs/INTERFACES.md)",
    ),
    ("bearings_topic", "/navigator/bearings", "The navigator's bearing broadcast"),
]


def one_of(*choices: str):
    def parse(text: str) -> str:
        if text not in choices:
            raise ValueError(f"not one of {', '.join(choices)}")
        return text

    return parse


def index(text: str) -> int:
    if not text.isdigit():
        raise ValueError("not an index")
    return int(text)


def boolean(text: str) -> bool:
    return one_of("true", "false")(text) == "true"


def number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise ValueError("not a number") from None


# the node's parameters, passed only where given (else params_file's): name, description, parse
PARAMETERS = [
    ("robot_index", "This follower's index: its slot and identity", index),
    ("controller", "ddpg-<cost>, stream-controller, apf-controller or tracking", one_of(*METHODS)),
    ("model_dir", "Policy directory (actor.onnx, policy.json) of a ddpg-* controller", str),
    ("sync", "timer: step every dt_s; scan: step on every scan", one_of("timer", "scan")),
    ("scan_frame_x_m", "The lidar's x in base_link [m]", number),
    ("scan_frame_y_m", "The lidar's y in base_link [m]", number),
    ("scan_frame_yaw_deg", "The lidar's yaw in base_link [deg]", number),
    (
        "use_sim_time",
        "true: run on /clock (a simulator) instead of the wall clock",
        boolean,
    ),
]


def nodes(context) -> list[Node]:
    arg = {name: LaunchConfiguration(name).perform(context) for name, *_ in ARGUMENTS}
    values = {}
    for name, _, parse in PARAMETERS:
        text = LaunchConfiguration(name).perform(context)
        if text:
            try:
                values[name] = parse(text)
            except ValueError as exc:
                raise ValueError(f"launch argument {name}:={text!r}: {exc}") from None
    return [
        Node(
            package=PACKAGE,
            executable="follower_controller",
            name="follower_controller",
            namespace=arg["namespace"],
            parameters=[os.path.join(PARAMS, "world.yaml"), arg["params_file"], values],
            remappings=[
                ("scan", arg["scan_topic"]),
                ("odom", arg["odom_topic"]),
                ("cmd_vel", arg["cmd_vel_topic"]),
                ("relative_agents", arg["relative_topic"]),
                ("/navigator/bearings", arg["bearings_topic"]),
            ],
            output="screen",
            emulate_tty=True,
        )
    ]


def generate_launch_description() -> LaunchDescription:
    return LaunchDescription(
        [
            DeclareLaunchArgument(name, default_value=default, description=text)
            for name, default, text in ARGUMENTS
        ]
        + [
            DeclareLaunchArgument(
                name, default_value="", description=f"{text}; empty = params_file's"
            )
            for name, text, _ in PARAMETERS
        ]
        + [OpaqueFunction(function=nodes)]
    )
