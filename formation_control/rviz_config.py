"""``rviz/formation.rviz``, generated: the suite's trial in RViz 2 (fixed frame ``map``).

Shown: TF (map, every robot_<i>/odom and robot_<i>/base_link, navigator), the obstacles and
formation slots (``/world/markers``), the contacts (``/world/contacts``, coloured by the
``contact`` column), the navigator's trajectory, and per robot its scan, its trajectory (an
Odometry trail), its virtual cylinders and its relative measurements of the others.
``python -m formation_control.rviz_config --followers N --out F`` writes it for N followers (a
test checks the shipped file is this output for 4 and names only the suite's topics and frames).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import yaml

COLOURS = ["255; 85; 0", "0; 170; 255", "170; 0; 255", "0; 200; 100"]


def topic(name: str, reliable: bool = True) -> dict:
    return {
        "Depth": 5,
        "Durability Policy": "Volatile",
        "History Policy": "Keep Last",
        "Reliability Policy": "Reliable" if reliable else "Best Effort",
        "Value": name,
    }


def display(cls: str, name: str, **props) -> dict:
    base = {"Class": f"rviz_default_plugins/{cls}", "Name": name, "Enabled": True, "Value": True}
    return base | props


def robot(i: int) -> dict:
    colour = COLOURS[i % len(COLOURS)]
    shown = [
        display(
            "LaserScan",
            "Scan",
            Topic=topic(f"/robot_{i}/scan", reliable=False),
            Style="Points",
            **{"Size (Pixels)": 3, "Color Transformer": "FlatColor", "Color": colour},
        ),
        display(
            "Odometry",
            "Trajectory",
            Topic=topic(f"/robot_{i}/odom"),
            Keep=1000,
            Shape={"Value": "Arrow", "Color": colour, "Shaft Length": 0.3},
            Covariance={"Value": False},
        ),
        display("MarkerArray", "Virtual cylinders", Topic=topic(f"/robot_{i}/cylinders")),
        display(
            "PointCloud2",
            "Relative measurements",
            Topic=topic(f"/robot_{i}/relative_agents"),
            Style="Spheres",
            **{"Size (m)": 0.12, "Color Transformer": "FlatColor", "Color": colour},
        ),
    ]
    return {"Class": "rviz_common/Group", "Name": f"robot_{i}", "Enabled": True, "Displays": shown}


def frames(n_followers: int) -> list[str]:
    """Every TF frame the simulator broadcasts (docs/INTERFACES.md)."""
    per_robot = [f"robot_{i}/{f}" for i in range(n_followers) for f in ("odom", "base_link")]
    return ["map", "navigator", *per_robot]


def config(n_followers: int) -> dict:
    tf_tree: dict = {"map": {"navigator": {}}}
    for i in range(n_followers):
        tf_tree["map"][f"robot_{i}/odom"] = {f"robot_{i}/base_link": {}}
    shown = [
        display("Grid", "Grid", **{"Cell Size": 1, "Plane Cell Count": 20, "Plane": "XY"}),
        display(
            "TF",
            "TF",
            Frames={"All Enabled": True} | {f: {"Value": True} for f in frames(n_followers)},
            Tree=tf_tree,
            **{"Show Names": True, "Marker Scale": 0.5},
        ),
        display("MarkerArray", "Obstacles and slots", Topic=topic("/world/markers")),
        display(
            "PointCloud2",
            "Contacts",
            Topic=topic("/world/contacts"),
            Style="Spheres",
            **{"Size (m)": 0.2, "Color Transformer": "Intensity", "Channel Name": "contact"},
        ),
        display(
            "Odometry",
            "Navigator",
            Topic=topic("/navigator/odom"),
            Keep=1000,
            Shape={"Value": "Arrow", "Color": "255; 255; 255", "Shaft Length": 0.3},
            Covariance={"Value": False},
        ),
        *[robot(i) for i in range(n_followers)],
    ]
    return {
        "Panels": [
            {"Class": "rviz_common/Displays", "Name": "Displays"},
            {"Class": "rviz_common/Views", "Name": "Views"},
        ],
        "Visualization Manager": {
            "Class": "",
            "Displays": shown,
            "Enabled": True,
            "Global Options": {"Fixed Frame": "map", "Frame Rate": 30},
            "Name": "root",
            "Tools": [{"Class": "rviz_default_plugins/MoveCamera"}],
            "Value": True,
            "Views": {
                "Current": {
                    "Class": "rviz_default_plugins/TopDownOrtho",
                    "Name": "Current View",
                    "Scale": 40,
                    "X": 0,
                    "Y": 0,
                    "Target Frame": "navigator",
                },
                "Saved": None,
            },
        },
        "Window Geometry": {"Height": 900, "Width": 1400},
    }


def render(n_followers: int) -> str:
    head = f"# python -m formation_control.rviz_config --followers {n_followers} wrote this\n"
    return head + yaml.safe_dump(config(n_followers), sort_keys=False, width=99)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--followers", type=int, default=4, help="followers shown (default 4)")
    ap.add_argument("--out", type=Path, required=True, help="file to write (.rviz)")
    args = ap.parse_args()
    if not 1 <= args.followers <= 32:
        ap.error(f"--followers must be 1..32, got {args.followers}")
    args.out.write_text(render(args.followers))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
