"""The layering of docs/ARCHITECTURE.md: ROS only under nodes/, and subcommands that load only
what they use."""

import ast
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
ROS_MODULES = ("rclpy", "rosgraph_msgs", "builtin_interfaces", "launch", "launch_ros")


def imported_modules(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return names


def is_ros(name: str) -> bool:
    top = name.split(".")[0]
    return top in ROS_MODULES or top.endswith("_msgs")


def test_only_nodes_import_ros():
    offenders = {}
    for path in (ROOT / "formation_control").rglob("*.py"):
        if "nodes" in path.relative_to(ROOT / "formation_control").parts:
            continue
        ros = sorted(n for n in imported_modules(path) if is_ros(n))
        if ros:
            offenders[str(path.relative_to(ROOT))] = ros
    for path in (ROOT / "sim_world").rglob("*.py"):
        ros = sorted(n for n in imported_modules(path) if is_ros(n))
        if ros:
            offenders[str(path.relative_to(ROOT))] = ros
    assert offenders == {}


def test_the_check_sees_a_ros_import(tmp_path):
    probe = tmp_path / "probe.py"
    probe.write_text("import numpy\nfrom sensor_msgs.msg import LaserScan\nimport rclpy.node\n")
    assert sorted(n for n in imported_modules(probe) if is_ros(n)) == [
        "rclpy.node",
        "sensor_msgs.msg",
    ]


def loaded_by(argv: list[str]) -> set[str]:
    code = (
        "import sys\nfrom formation_control import cli\n"
        f"try:\n    cli.main({argv!r})\nexcept SystemExit:\n    pass\n"
        "print('MODULES', ' '.join(sorted({m.split('.')[0] for m in sys.modules})))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return set(out.stdout.splitlines()[-1].split()[1:])  # the help text comes first


def test_bag_report_help_loads_neither_numba_nor_torch():
    loaded = loaded_by(["bag-report", "--help"])
    assert "formation_control" in loaded
    assert not loaded & {"numba", "torch", "rclpy", "onnxruntime", "matplotlib"}


def test_train_help_loads_no_torch():
    assert "torch" not in loaded_by(["train", "--help"])
