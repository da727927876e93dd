"""formation_control: installs with ``pip install -e .`` (venv) or ``colcon build`` (ROS 2
workspace).

The ROS 2 wheels are an extra (``.[ros]``) so that a colcon build against a system ROS install
never pulls a second rclpy from PyPI.
"""

from glob import glob
from pathlib import Path

from setuptools import setup

PACKAGE = "formation_control"

setup(
    name=PACKAGE,
    version="0.2.0",
    packages=[
        PACKAGE,
        f"{PACKAGE}.controllers",
        f"{PACKAGE}.avoidance",
        f"{PACKAGE}.nodes",
        f"{PACKAGE}.policy",
        f"{PACKAGE}.training",
        "sim_world",
    ],
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/params", glob("params/*.yaml")),
        (f"share/{PACKAGE}/launch", glob("launch/*.launch.py")),
        (f"share/{PACKAGE}/rviz", ["rviz/formation.rviz"]),
        *[  # the shipped policies (models/<cost>/), not the other seeds or earlier policies
            (f"share/{PACKAGE}/{d}", [f"{d}/actor.onnx", f"{d}/policy.json"])
            for d in sorted(glob("models/*"))
            if Path(d, "policy.json").is_file()
        ],
    ],
    python_requires=">=3.10",
    install_requires=[
        "numpy",
        "numba",
        "llvmlite",
        "pyyaml",
        "matplotlib",
        "pillow",
        "tqdm",
        "onnxruntime",
    ],
    extras_require={
        "ros": [
            "ros-jazzy-rclpy[fastrtps]",
            "ros-jazzy-sensor-msgs",
            "ros-jazzy-geometry-msgs",
            "ros-jazzy-nav-msgs",
            "ros-jazzy-visualization-msgs",
            "ros-jazzy-std-msgs",
            "ros-jazzy-rosgraph-msgs",
            "ros-jazzy-diagnostic-msgs",
            "rosbags",
        ],
        # formation-control sweep: training runs as Ray tasks
        "sweep": ["ray==2.61.0"],
        # bench/bench_world.py's comparison with VMAS (not a dependency of the package)
        "vmas": ["vmas==1.5.2"],
        # training only; deployment (the nodes, evaluate) runs the actor through onnxruntime
        "train": ["torch==2.13.0", "onnx", "onnxscript", "gymnasium", "pettingzoo"],
        "test": [
            "pytest",
            "hypothesis",
            "colcon-common-extensions",
            "setuptools<80",
            "ruff==0.17.7",
            "mcap",  # a standard MCAP reader, to check repaired bags
        ],
    },
    zip_safe=True,
    maintainer="formation_control developers",
    maintainer_email="dev@formation-control.local",
    description="Distributed multi-robot formation control with stream-based collision avoidance.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "formation-control = formation_control.cli:main",
            "sim_world = formation_control.nodes.entry:sim_world",
            "navigator = formation_control.nodes.entry:navigator",
            "follower_controller = formation_control.nodes.entry:follower_controller",
            "trial_recorder = formation_control.nodes.entry:trial_recorder",
        ],
    },
)
