"""Draws docs/img/virtual_cylinder.png from the project's own code: a noiseless scan of a disc,
its interval's key rays, the fitted virtual cylinder, streamlines of eq. (4) and c_bound."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from formation_control.avoidance.params import AvoidanceParams  # noqa: E402
from formation_control.avoidance.stream import StreamAvoidance, bound_value, stream_value  # noqa: E402
from sim_world.lidar import BeamGeometry, cast  # noqa: E402


def main(out: Path) -> None:
    geom = BeamGeometry(120, -math.pi, math.radians(3.0), 0.0, 2.0)
    disc_c, disc_r = np.array([0.95, -0.25]), 0.3
    ranges = cast(
        np.zeros((1, 1, 2)), np.zeros((1, 1)), disc_c[None, None], np.array([[disc_r]]), 0.0, geom
    )
    p = AvoidanceParams()
    av = StreamAvoidance(p, geom.angles_rad)
    iv, cyl, c = av.update(ranges)
    side = int(np.argmax(av.avoid[0, 0]))
    centre, r = cyl.centre_m[0, 0, side], cyl.radius_m[0, 0, side]
    fig, ax = plt.subplots(figsize=(6, 5))
    gx, gy = np.meshgrid(np.linspace(-0.5, 2.5, 300), np.linspace(-1.5, 1.0, 250))
    psi = stream_value(gx - centre[0], gy - centre[1], r, p.flow_speed)
    ax.contour(gx, gy, psi, levels=np.linspace(-1.2, 1.2, 25), colors="0.75", linewidths=0.6)
    c_bound = bound_value(cyl.radius_m, p.d_stop_m, p.flow_speed)[0, 0, side]
    ax.contour(gx, gy, psi, levels=[c_bound], colors="tab:red", linewidths=1.2)
    ax.contour(
        gx,
        gy,
        psi,
        levels=[av.c_desired[0, 0, side]],
        colors="tab:green",
        linewidths=1.5,
        linestyles="--",
    )
    ax.add_patch(plt.Circle(disc_c, disc_r, color="0.4", alpha=0.5, label="obstacle"))
    ax.add_patch(
        plt.Circle(centre, r, fill=False, ec="tab:blue", lw=1.5, label="virtual cylinder")
    )
    ang = geom.angles_rad
    hits = np.isfinite(ranges[0, 0]) & (np.abs(ang) <= math.pi / 2)
    ax.plot(
        ranges[0, 0, hits] * np.cos(ang[hits]),
        ranges[0, 0, hits] * np.sin(ang[hits]),
        ".",
        color="k",
        ms=4,
        label="lidar returns",
    )
    for (d, a), name in zip(cyl.rays[0, 0, side], ("start", "m", "end")):
        ax.plot([0, d * math.cos(a)], [0, d * math.sin(a)], lw=1, color="tab:orange")
        ax.annotate(name, (d * math.cos(a), d * math.sin(a)), fontsize=8)
    ax.plot(0, 0, "k^", ms=9, label="robot (heading +x)")
    ax.plot([], [], color="tab:red", label="c_bound (d_stop from surface)")
    ax.plot([], [], color="tab:green", ls="--", label="c_desired")
    ax.set_aspect("equal")
    ax.set_xlim(-0.5, 2.5)
    ax.set_ylim(-1.5, 1.0)
    ax.set_xlabel("x [m] (robot frame, forward)")
    ax.set_ylabel("y [m] (left)")
    ax.legend(fontsize=7, loc="upper right")
    ax.set_title("Virtual cylinder and streamlines (RHS obstacle)")
    fig.tight_layout()
    fig.savefig(out, dpi=110)


if __name__ == "__main__":
    main(
        Path(sys.argv[1])
        if len(sys.argv) > 1
        else Path(__file__).parent / "img" / "virtual_cylinder.png"
    )
