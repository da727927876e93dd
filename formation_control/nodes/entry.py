"""The nodes' console scripts (``ros2 run formation_control <node>``).

Each takes SIGINT and SIGTERM as a stop request before it imports its node's module (numpy,
numba, onnxruntime, rclpy: seconds on a cold start), so that Ctrl-C while a node starts ends
it as quietly as Ctrl-C later. Left before it: Python's own start-up and the script wrapper
(colcon's setuptools wrapper imports importlib.metadata first, ~0.1 s).
``python -m formation_control.nodes.entry <node> --ros-args ...`` does the same.
``-h``/``--help`` before ``--ros-args`` prints what the node does and its parameters, and
exits without starting it.
"""

from __future__ import annotations

import ast
import importlib
import importlib.util
import sys
from pathlib import Path

from formation_control.nodes.stop import STOP

MODULES = {
    "sim_world": "sim_world_node",
    "navigator": "navigator_node",
    "follower_controller": "follower_controller_node",
    "trial_recorder": "trial_recorder_node",
}

# the parameter dataclasses each node declares (formation_control.nodes.ros_params.declare)
PARAMS = {
    "sim_world": (
        ("sim_world.params", "WorldParams"),
        ("formation_control.nodes.params", "SimNodeParams"),
    ),
    "navigator": (
        ("sim_world.params", "WorldParams"),
        ("formation_control.nodes.params", "NavigatorNodeParams"),
    ),
    "follower_controller": (("formation_control.nodes.params", "ControllerNodeParams"),),
    "trial_recorder": (("formation_control.nodes.params", "RecorderNodeParams"),),
}


def wants_help(argv: list[str]) -> bool:
    """-h or --help among the node's own arguments (those before --ros-args)."""
    own = argv[: argv.index("--ros-args")] if "--ros-args" in argv else argv
    return any(a in ("-h", "--help") for a in own)


def bound(value: float, default: object) -> str:
    """A range end as the parameter's type writes it (an integer's in full)."""
    return (
        str(int(value))
        if isinstance(default, int) and not isinstance(default, bool)
        else f"{value:g}"
    )


def node_help(node: str) -> str:
    """The node module's docstring (read, not imported: no rclpy or numba start-up) and every
    parameter it declares, with default, range and description."""
    spec = importlib.util.find_spec(f"formation_control.nodes.{MODULES[node]}")
    doc = ast.get_docstring(ast.parse(Path(spec.origin).read_text())) or ""
    from sim_world.params import param_specs

    lines = [
        f"usage: ros2 run formation_control {node} [--ros-args -p NAME:=VALUE ... "
        f"--params-file params/{node}.yaml]",
        "",
        doc,
        "",
        "parameters (default [range]; * = may change while the node runs):",
    ]
    for module, name in PARAMS[node]:
        for pname, (default, s) in param_specs(
            getattr(importlib.import_module(module), name)
        ).items():
            bounds = (
                f" [{bound(s.min, default)}, {bound(s.max, default)}]"
                if s.min is not None and s.max is not None
                else ""
            )
            star = " *" if s.dynamic else ""
            lines.append(f"  {pname} = {default!r}{bounds}{star}: {s.description}")
    return "\n".join(lines)


def run(node: str) -> None:
    if wants_help(sys.argv[1:]):
        print(node_help(node))
        raise SystemExit(0)
    STOP.install()
    importlib.import_module(f"formation_control.nodes.{MODULES[node]}").main()


def sim_world() -> None:
    run("sim_world")


def navigator() -> None:
    run("navigator")


def follower_controller() -> None:
    run("follower_controller")


def trial_recorder() -> None:
    run("trial_recorder")


if __name__ == "__main__":
    if len(sys.argv) < 2 or sys.argv[1] not in MODULES:
        raise SystemExit(f"usage: python -m formation_control.nodes.entry {{{','.join(MODULES)}}}")
    run(sys.argv.pop(1))
