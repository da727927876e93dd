"""Build the package with colcon in a temporary workspace: the layout `ros2 run`/`ros2 launch`
use."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def test_colcon_build_installs_executables_and_params(tmp_path):
    colcon = Path(sys.executable).with_name("colcon")
    if not colcon.exists():
        pytest.fail(
            "colcon is not installed in this environment (pip install colcon-common-extensions)"
        )
    src = tmp_path / "src" / "formation_control"
    shutil.copytree(
        ROOT,
        src,
        ignore=shutil.ignore_patterns(
            ".venv", ".git", "runs", "build", "install", "log", "*.egg-info", "__pycache__"
        ),
    )
    subprocess.run(
        [str(colcon), "build", "--base-paths", "src"],
        cwd=tmp_path,
        check=True,
        capture_output=True,
        text=True,
    )
    lib = tmp_path / "install" / "formation_control" / "lib" / "formation_control"
    share = tmp_path / "install" / "formation_control" / "share" / "formation_control"
    assert (lib / "formation-control").exists()
    assert (share / "params" / "sim_world.yaml").exists()
    assert (share / "package.xml").exists()
    index = (
        tmp_path
        / "install"
        / "formation_control"
        / "share"
        / "ament_index"
        / "resource_index"
        / "packages"
    )
    assert (index / "formation_control").exists()
