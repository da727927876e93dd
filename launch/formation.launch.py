"""The distributed trial: ``ros2 launch formation_control formation.launch.py followers:=4``.

One process per node: sim_world, navigator, one follower_controller per robot (namespace
``robot_<i>``) and, with ``record:=true``, the trial_recorder. Every node reads the package's
``params/world.yaml`` (the world: one file for every node), then its own
``params/<node>.yaml``; the arguments override both. ``ros2 launch ... --show-args`` lists
the arguments.

The launch ends by itself when the simulator has run its ``steps`` (or failed), or when a
required node dies (followers are required unless ``respawn:=true``); Ctrl-C stops every node.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch.actions import DeclareLaunchArgument, OpaqueFunction, Shutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from formation_control.methods import METHODS
from formation_control.profiles import NOISE_PROFILES
from launch import LaunchDescription
from sim_world.params import WorldParams, param_specs

PACKAGE = "formation_control"
TRUE = ("true", "True", "1")
ARGUMENTS = [  # name, default, description, choices (None: any value)
    ("followers", "4", "Number of followers robot_0 .. robot_<N-1>, slots evenly spaced", None),
    ("seed", "0", "World seed: obstacles, navigator goals and noise", None),
    ("steps", "0", "Simulator steps of dt_s each; the launch ends after them (0 = run on)", None),
    (
        "controller",
        "ddpg-stream",
        "Every follower's controller: ddpg-<cost> (a shipped policy, or the one in model_dir),"
        " stream-controller, apf-controller or tracking",
        list(METHODS),
    ),
    ("model_dir", "", "Policy directory (actor.onnx, policy.json); empty = shipped one", None),
    ("use_sim_time", "true", "Nodes run on the simulator's /clock", ["true", "false"]),
    (
        "mode",
        "lockstep",
        "lockstep: each step waits for every command (deterministic); realtime: 1/dt_s Hz",
        ["lockstep", "realtime"],
    ),
    (
        "noise",
        "",
        "Noise profile of the simulated world; empty = params/world.yaml as it is (the "
        "paper's noise; formation-control demo defaults to 'low')",
        ["", *NOISE_PROFILES],
    ),
    ("record", "true", "Record every trial topic to a rosbag2 (MCAP) bag", ["true", "false"]),
    ("bag_path", "", "Bag directory (must not exist); empty = trial_<date-time> here", None),
    ("respawn", "false", "Restart a follower that dies (else the launch ends)", ["true", "false"]),
]


def _end_launch(name: str):
    """on_exit of a required node: the launch ends; with exit 1 and the node's code in its
    last line if the node failed (launch turns an exception here into shutdown and exit 1)."""

    def handler(event, context):
        if event.returncode != 0:
            raise RuntimeError(f"{name} exited with code {event.returncode}")
        return [Shutdown(reason=f"{name} finished")]

    return handler


def _arg(context, name: str) -> str:
    return LaunchConfiguration(name).perform(context)


def _int(context, name: str, lowest: int, highest: int = 2**31 - 1) -> int:
    text = _arg(context, name)
    if not text.lstrip("-").isdigit() or not lowest <= int(text) <= highest:
        raise ValueError(
            f"launch argument {name}:={text!r}: expected an integer in [{lowest}, {highest}]"
        )
    return int(text)


def nodes(context) -> list[Node]:
    n = _int(context, "followers", 1, int(param_specs(WorldParams)["n_followers"][1].max))
    seed = _int(context, "seed", 0)
    steps = _int(context, "steps", 0, 10**9)
    sim_time = _arg(context, "use_sim_time") in TRUE
    record = _arg(context, "record") in TRUE
    respawn = _arg(context, "respawn") in TRUE
    slots = [360.0 * i / n for i in range(n)]
    world = {"n_followers": n, "slot_angles_deg": slots}
    noise = _arg(context, "noise")
    if noise:
        scale, lidar_m = NOISE_PROFILES[noise]
        world.update(noise_scale=float(scale), lidar_noise_std_m=float(lidar_m))
    params = os.path.join(get_package_share_directory(PACKAGE), "params")

    def files(node_yaml: str) -> list[str]:
        return [os.path.join(params, "world.yaml"), os.path.join(params, node_yaml)]

    def node(executable: str, values: dict, required: bool = True, **kwargs) -> Node:
        # namespace given, so launch_ros keys the values by the node's full name: they outrank
        # the node-specific keys of the files (a '/**' key would not)
        kwargs.setdefault("namespace", "/")
        return Node(
            package=PACKAGE,
            executable=executable,
            name=kwargs.pop("name", executable),
            parameters=[*files(f"{executable}.yaml"), values],
            output="screen",
            emulate_tty=True,
            on_exit=_end_launch(f"{kwargs['namespace']}/{executable}".lstrip("/"))
            if required
            else None,
            **kwargs,
        )

    out = [
        node(
            "sim_world",
            {
                **world,
                "world_seed": seed,
                "steps": steps,
                "mode": _arg(context, "mode"),
                "wait_for_recorder": record,
            },
        ),
        node("navigator", {**world, "world_seed": seed, "use_sim_time": sim_time}),
    ]
    if record:
        bag = {"n_followers": n, "bag_path": _arg(context, "bag_path"), "use_sim_time": sim_time}
        out.append(node("trial_recorder", bag))
    lockstep = _arg(context, "mode") == "lockstep"
    follower = {
        "slot_angles_deg": slots,
        "controller": _arg(context, "controller"),
        "sync": "lockstep" if lockstep else "scan",  # real time: paced by the simulator's scans
    }
    if _arg(context, "model_dir"):
        follower["model_dir"] = _arg(context, "model_dir")
    for i in range(n):
        out.append(
            node(
                "follower_controller",
                {**follower, "robot_index": i, "use_sim_time": sim_time},
                required=not respawn,
                namespace=f"/robot_{i}",
                respawn=respawn,
                respawn_delay=1.0,
            )
        )
    return out


def generate_launch_description() -> LaunchDescription:
    return LaunchDescription(
        [
            DeclareLaunchArgument(name, default_value=default, description=text, choices=choices)
            for name, default, text, choices in ARGUMENTS
        ]
        + [OpaqueFunction(function=nodes)]
    )
