"""package.xml declares, with its rosdep key, every dependency the code imports and setup.py
installs (so that ``rosdep install`` brings what ``ros2 run`` needs), and nothing else."""

import ast
import re
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
OWN = {"formation_control", "sim_world"}
# training only (pip install '.[train]'), never imported by a node or the launch file
TRAIN_ONLY = {"torch", "onnx", "onnxscript", "gymnasium", "pettingzoo"}
# formation-control sweep only (pip install '.[sweep]'), imported where it runs, by no node
SWEEP_ONLY = {"ray"}
# Python import name -> rosdep key (rosdistro's rosdep/python.yaml; -pip: no Debian package)
PYTHON_KEYS = {
    "numpy": "python3-numpy",
    "numba": "python3-numba",
    "llvmlite": "python3-llvmlite",  # numba's compiler; sim_world/bitgen.py emits a call with it
    "yaml": "python3-yaml",
    "matplotlib": "python3-matplotlib",
    "PIL": "python3-pil",
    "tqdm": "python3-tqdm",
    "onnxruntime": "python3-onnxruntime-pip",
    "rosbags": "python3-rosbags-pip",
    "pytest": "python3-pytest",
    "hypothesis": "python3-hypothesis",
    "torch": "python3-torch",
    "pettingzoo": None,  # no rosdep key: the tests that need it come with pip install '.[train]'
    "mcap": None,  # no rosdep key (a test checks repaired bags with it): pip install '.[test]'
}
# pip distribution name (setup.py) -> import name
DISTRIBUTIONS = {"pyyaml": "yaml", "pillow": "PIL"}


def package_xml() -> dict[str, set[str]]:
    root = ET.parse(ROOT / "package.xml").getroot()
    return {
        tag: {e.text.strip() for e in root.findall(tag)} for tag in ("exec_depend", "test_depend")
    }


def imported(paths: list[Path]) -> set[str]:
    """Top-level modules imported by these files, the standard library and our own left out."""
    found = set()
    for path in paths:
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                found |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                found.add(node.module.split(".")[0])
    return found - set(sys.stdlib_module_names) - OWN


def setup_requirements() -> dict[str, list[str]]:
    """install_requires and each extra of setup.py, as written there."""
    out = {}
    for node in ast.walk(ast.parse((ROOT / "setup.py").read_text())):
        if isinstance(node, ast.keyword) and node.arg == "install_requires":
            out["install"] = ast.literal_eval(node.value)
        elif isinstance(node, ast.keyword) and node.arg == "extras_require":
            out.update(ast.literal_eval(node.value))
    return out


def key(module: str) -> str | None:
    """Python modules by the table; ROS packages are their own rosdep key."""
    return PYTHON_KEYS.get(module, module)


def dist_module(requirement: str) -> str:
    name = re.split(r"[<>=\[ ]", requirement)[0].lower()
    return DISTRIBUTIONS.get(name, name)


def test_exec_depends_are_what_the_package_imports_and_installs():
    code = [p for p in (ROOT / "formation_control").rglob("*.py") if "training" not in p.parts]
    code += list((ROOT / "sim_world").rglob("*.py")) + list((ROOT / "launch").glob("*.py"))
    modules = imported(code)
    assert not modules & TRAIN_ONLY, "a deployment module imports a training-only package"
    assert modules & SWEEP_ONLY <= imported([ROOT / "formation_control" / "sweep.py"])
    modules -= SWEEP_ONLY
    req = setup_requirements()
    installed = {dist_module(r) for r in req["install"]}
    installed |= {dist_module(r) for r in req["ros"] if not r.startswith("ros-jazzy-")}
    assert installed <= modules | {"PIL"}, "setup.py installs what nothing imports"  # PIL: GIFs
    assert package_xml()["exec_depend"] == {key(m) for m in modules | installed}


def test_test_depends_are_what_the_tests_import():
    deps = package_xml()
    tests = {key(m) for m in imported(list((ROOT / "test").rglob("*.py")))} - {None}
    assert deps["test_depend"] == tests - deps["exec_depend"]
