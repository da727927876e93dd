"""The numeric core must import with rclpy (and every ROS message package) unavailable; the
deployment path (observer + ONNX policy) and the training environment also without torch."""
import pkgutil
import subprocess
import sys

import sim_world

BLOCK = ("import sys\nfor m in ('rclpy', 'sensor_msgs', 'geometry_msgs', 'nav_msgs', 'std_msgs', 'rosbags', 'torch'):\n"
         "    sys.modules[m] = None\n")
CORE = ["formation_control.controllers.tracking", "formation_control.controllers.stream",
        "formation_control.controllers.apf", "formation_control.avoidance.observation",
        "formation_control.avoidance.costs", "formation_control.policy.observer", "formation_control.policy.onnx_policy",
        "formation_control.policy.controller", "formation_control.methods", "formation_control.training.env"]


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
        "assert m.result()['tracking_error_m'] >= 0\n")
    subprocess.run([sys.executable, "-c", code], check=True)
