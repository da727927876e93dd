"""The numeric core must import with rclpy (and every ROS message package) unavailable; the
deployment path (observer + ONNX policy) and the training environment also without torch."""

import pkgutil
import subprocess
import sys

import sim_world

BLOCK = (
    "import sys\nfor m in ('rclpy', 'sensor_msgs', 'geometry_msgs', 'nav_msgs', 'std_msgs', "
    "'rosbags', 'torch'):\n"
    "    sys.modules[m] = None\n"
)
CORE = [
    "formation_control.controllers.tracking",
    "formation_control.controllers.stream",
    "formation_control.controllers.apf",
    "formation_control.avoidance.observation",
    "formation_control.avoidance.costs",
    "formation_control.policy.observer",
    "formation_control.policy.onnx_policy",
    "formation_control.policy.controller",
    "formation_control.methods",
    "formation_control.training.env",
    "formation_control.wire.relative",
    "formation_control.wire.bearings",
    "formation_control.wire.contacts",
]


def test_core_imports_without_ros_or_torch():
    modules = [f"sim_world.{m.name}" for m in pkgutil.iter_modules(sim_world.__path__)]
    assert "sim_world.lidar" in modules
    code = BLOCK + "".join(f"import {m}\n" for m in modules + CORE)
    subprocess.run([sys.executable, "-c", code], check=True)


def test_shipped_policy_runs_without_torch():
    code = BLOCK + (
        "from formation_control.methods import controller_factory\n"
        "from formation_control.rollout import run_episodes\n"
        "from sim_world.params import WorldParams\n"
        "p = WorldParams()\n"
        "m, _ = run_episodes(p, controller_factory('ddpg-stream', p), [0], 10)\n"
        "assert m.result()['tracking_error_m'] >= 0\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_one_robot_controller_never_loads_numba():
    """What the follower_controller node runs (python or numpy avoidance + ONNX actor) keeps
    numba out."""
    code = (
        "import sys\nimport numpy as np\n"
        "from formation_control.methods import controller_factory\n"
        "from formation_control.formation import FormationSetup\n"
        "from sim_world.params import WorldParams\n"
        "from sim_world.sensing import Measurements\n"
        "p = WorldParams(n_followers=1, slot_angles_deg=())\n"
        "setup = FormationSetup.one_robot(0, np.array([[2.1, 0.0]]), "
        "-np.pi + np.radians(3.0) * np.arange(120))\n"
        "for name, backend in [(n, b) for n in ('ddpg-stream', 'stream-controller') "
        "for b in ('python', 'numpy')]:\n"
        "    c = controller_factory(name, p, backend=backend)(setup)\n    c.reset()\n"
        "    scan = np.full((1, 1, 120), np.inf); scan[0, 0, 55:65] = 0.5\n"
        "    m = Measurements(scan, np.zeros((1, 1)), np.zeros((1, 1)), np.zeros((1, 1)), "
        "np.array([[[5.0, np.nan]]]),\n"
        "                     np.zeros((1, 1, 2)), np.array([[[True, False]]]), "
        "np.array([[np.pi]]), np.array([[True]]))\n"
        "    assert np.all(np.isfinite(c.act(m)))\n"
        "assert 'numba' not in sys.modules, 'numba was imported'\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
