"""One follower_controller for a real robot:
``ros2 launch formation_control robot.launch.py robot_index:=1 scan_topic:=/scan``.

The node runs in the robot's namespace on a timer (``sync: timer``; ``sync:=scan`` steps on
every scan), reads the package's ``params/world.yaml`` then ``params_file`` (default
``params/turtlebot3.yaml``, a TurtleBot3-like lidar) then the arguments given (they win over
both files: ``scan_frame_x_m:=0.2``, the lidar's pose in base_link), and its lidar, odometry,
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
ARGUMENTS = [  # name, default, description, choices (None: any value)
    ("namespace", "robot_0", "The robot's namespace (its topics are relative to it)", None),
    ("robot_index", "0", "This follower's index: its slot and identity", None),
    (
        "controller",
        "ddpg-stream",
        "ddpg-<cost>, stream-controller, apf-controller or tracking",
        list(METHODS),
    ),
    ("model_dir", "", "Policy directory (actor.onnx, policy.json); empty = shipped one", None),
    ("params_file", os.path.join(PARAMS, "turtlebot3.yaml"), "The robot's parameter file", None),
    ("scan_topic", "scan", "The lidar's sensor_msgs/LaserScan topic", None),
    ("odom_topic", "odom", "The base's nav_msgs/Odometry topic", None),
    ("cmd_vel_topic", "cmd_vel", "Where velocity commands go (Twist or TwistStamped)", None),
    (
        "relative_topic",
        "relative_agents",
        "The neighbours' range/bearing table (sensor_msgs/PointCloud2, docs/INTERFACES.md)",
        None,
    ),
    ("bearings_topic", "/navigator/bearings", "The navigator's bearing broadcast", None),
    ("sync", "timer", "timer: step every dt_s; scan: step on every scan", ["timer", "scan"]),
    ("scan_frame_x_m", "", "The lidar's x in base_link [m]; empty = params_file's", None),
    ("scan_frame_y_m", "", "The lidar's y in base_link [m]; empty = params_file's", None),
    ("scan_frame_yaw_deg", "", "The lidar's yaw in base_link [deg]; empty = params_file's", None),
    (
        "use_sim_time",
        "false",
        "Run on /clock (a simulator) instead of the wall clock",
        ["true", "false"],
    ),
]


def nodes(context) -> list[Node]:
    arg = {name: LaunchConfiguration(name).perform(context) for name, *_ in ARGUMENTS}
    if not arg["robot_index"].isdigit():
        raise ValueError(f"launch argument robot_index:={arg['robot_index']!r}: not an index")
    values = {
        "robot_index": int(arg["robot_index"]),
        "controller": arg["controller"],
        "use_sim_time": arg["use_sim_time"] == "true",
        "sync": arg["sync"],
    }
    if arg["model_dir"]:
        values["model_dir"] = arg["model_dir"]
    for name in ("scan_frame_x_m", "scan_frame_y_m", "scan_frame_yaw_deg"):
        if arg[name]:
            try:
                values[name] = float(arg[name])
            except ValueError:
                raise ValueError(f"launch argument {name}:={arg[name]!r}: not a number") from None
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
            DeclareLaunchArgument(name, default_value=default, description=text, choices=choices)
            for name, default, text, choices in ARGUMENTS
        ]
        + [OpaqueFunction(function=nodes)]
    )
