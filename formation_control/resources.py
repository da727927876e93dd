"""Where the package's data lives: the shipped models and the parameter files.

One lookup for every node and command: the ament index when the package is installed with
colcon (``share/formation_control/``), else the source checkout, else a pip install's
``<prefix>/share/formation_control/``. No ROS needed: without ``ament_index_python`` the index
is skipped.
"""

from __future__ import annotations

import sys
from pathlib import Path

PACKAGE = "formation_control"
CHECKOUT = Path(__file__).resolve().parents[1]


def share_dirs() -> list[Path]:
    """Candidate roots holding ``models/`` and ``params/``, in the order they are searched."""
    roots = []
    try:
        from ament_index_python.packages import PackageNotFoundError, get_package_share_directory
    except ImportError:
        pass
    else:
        try:
            roots.append(Path(get_package_share_directory(PACKAGE)))
        except (PackageNotFoundError, OSError):  # not installed, or no AMENT_PREFIX_PATH at all
            pass
    roots += [CHECKOUT, Path(sys.prefix) / "share" / PACKAGE]
    return roots


def find(relative: str) -> Path:
    """The first ``root / relative`` that exists; FileNotFoundError naming every place looked."""
    roots = share_dirs()
    for root in roots:
        if (root / relative).exists():
            return root / relative
    raise FileNotFoundError(f"no {relative} in {' or '.join(str(r) for r in roots)}")


def params_dir() -> Path:
    """The shipped parameter files (``params/*.yaml``)."""
    return find("params/world.yaml").parent
