"""Pictures of a recorded episode: trajectory plot (PNG) and animation (GIF)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.animation import FuncAnimation, PillowWriter  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402

from formation_control.rollout import Recording  # noqa: E402


def _obstacle_patches(ax, obstacles: np.ndarray, **kw) -> list:
    return [ax.add_patch(Circle((x, y), r, **kw)) for x, y, r in obstacles if r > 0]


def plot_trajectories(rec: Recording, path: Path, title: str = "") -> None:
    """Follower and navigator paths, every obstacle position seen, collisions marked."""
    a = rec.arrays()
    fig, ax = plt.subplots(figsize=(7, 7))
    seen = np.unique(a["obstacles"].reshape(-1, 3), axis=0)
    _obstacle_patches(ax, seen, color="0.6", alpha=0.7)
    ax.plot(*a["navigator_m"].T, "k--", lw=1, label="navigator")
    for i in range(a["followers_m"].shape[1]):
        ax.plot(*a["followers_m"][:, i].T, lw=1, label=f"robot_{i}")
    hits = np.argwhere(a["contact"])
    if len(hits):
        pts = a["followers_m"][hits[:, 0] + 1, hits[:, 1]]
        ax.plot(*pts.T, "rx", ms=6, label="collision")
    ax.plot(*(a["navigator_m"][-1] + rec.slots_m).T, "o", mfc="none", mec="k", label="final slots")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(title or f"{len(a['contact'])} steps")
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def animate_episode(
    rec: Recording,
    path: Path,
    dt_s: float,
    every: int = 5,
    fps: int = 10,
    max_steps: int | None = None,
    size_in: float = 5.0,
    title: str = "",
    dpi: int = 100,
) -> None:
    """GIF of the episode around the navigator: robots, slots, obstacles, collisions in red."""
    a = rec.arrays()
    end = len(a["navigator_m"]) if max_steps is None else min(len(a["navigator_m"]), max_steps + 1)
    frames = range(0, end, every)
    fig, ax = plt.subplots(figsize=(size_in, size_in))

    def draw(k: int) -> None:
        ax.clear()
        nav = a["navigator_m"][k]
        _obstacle_patches(ax, a["obstacles"][k], color="0.5")
        trail = a["followers_m"][max(0, k - 100) : k + 1]  # (t, F, 2)
        for i in range(trail.shape[1]):
            ax.plot(trail[:, i, 0], trail[:, i, 1], lw=0.5, color="0.7")
        ax.plot(*(nav + rec.slots_m).T, "o", mfc="none", mec="tab:blue", ms=8)
        hit = a["contact"][k - 1] if k > 0 else np.zeros(len(rec.slots_m), bool)
        ax.scatter(*a["followers_m"][k].T, c=np.where(hit, "red", "tab:green"), s=30, zorder=3)
        ax.plot(*nav, "k*", ms=10)
        ax.set_xlim(nav[0] - 5, nav[0] + 5)
        ax.set_ylim(nav[1] - 5, nav[1] + 5)
        ax.set_aspect("equal")
        ax.set_title(f"{title}  step {k}  t = {k * dt_s:.1f} s".strip(), fontsize=9)

    anim = FuncAnimation(fig, draw, frames=frames)
    anim.save(path, writer=PillowWriter(fps=fps), dpi=dpi)
    plt.close(fig)


def plot_trial(
    followers_m: np.ndarray,
    navigator_m: np.ndarray,
    path: Path,
    title: str,
    obstacles: list | None = None,
    contacts: np.ndarray | None = None,
    slots_m: np.ndarray | None = None,
    cylinders: np.ndarray | None = None,
) -> None:
    """Paths of a recorded trial: followers (K, F, 2) and navigator (K, 2) at matched stamps;
    the virtual cylinders the followers avoided (``cylinders`` (N, 4): world x, y, radius,
    robot index) as thin circles in the robot's colour;
    every obstacle position the trial had (``obstacles``: lists of (x, y, r), one per stamp;
    a respawned obstacle shows where it was and where it went), contacts (K, F) (nonzero = in
    contact after that step) as red crosses, and the slots around the navigator's last position."""
    fig, ax = plt.subplots(figsize=(7, 7))
    if obstacles:
        seen = np.unique(
            np.array([o for per in obstacles for o in per], dtype=float).reshape(-1, 3), axis=0
        )
        _obstacle_patches(ax, seen, color="0.6", alpha=0.7)
    ax.plot(*navigator_m.T, "k--", lw=1, label="navigator")
    colours = []
    for i in range(followers_m.shape[1]):
        colours.append(ax.plot(*followers_m[:, i].T, lw=1, label=f"robot_{i}")[0].get_color())
    if cylinders is not None and len(cylinders):
        for x, y, r, i in cylinders:
            ax.add_patch(
                plt.Circle((x, y), r, fill=False, lw=0.5, alpha=0.3, color=colours[int(i)])
            )
        ax.plot([], [], "o", mfc="none", mec="0.3", label=f"virtual cylinders ({len(cylinders)})")
    if contacts is not None and len(followers_m):
        hits = np.argwhere(contacts[: len(followers_m)] != 0)
        if len(hits):
            ax.plot(
                *followers_m[hits[:, 0], hits[:, 1]].T,
                "rx",
                ms=6,
                label=f"contact ({len(hits)} follower-steps)",
            )
    if slots_m is not None and len(navigator_m):
        ax.plot(
            *(navigator_m[-1] + slots_m).T, "o", mfc="none", mec="k", ms=9, label="final slots"
        )
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(title)
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def plot_training_curves(logs: dict[str, Path], path: Path, window: int = 10) -> None:
    """Fig. 2 analogue: per-episode tracking error of each training log (rolling mean over
    ``window`` logged episodes) against world episodes, one line per run."""
    import csv

    fig, ax = plt.subplots(figsize=(7, 4))
    for name, log in logs.items():
        with open(log) as f:
            rows = list(csv.DictReader(f))
        x = np.array([float(r["world_episodes"]) for r in rows])
        y = np.array([float(r["tracking_error_m"]) for r in rows])
        k = min(window, len(y))
        smooth = np.convolve(y, np.ones(k) / k, mode="valid")
        ax.plot(x[k - 1 :], smooth, lw=1.2, label=name)
    ax.set_xlabel("training episodes (worlds x 250 steps)")
    ax.set_ylabel(f"tracking error [m] (mean of {window})")
    ax.set_yscale("log")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def plot_error_over_time(
    errors_m: dict[str, np.ndarray], dt_s: float, path: Path, title: str
) -> None:
    """Fig. 3 analogue: mean over followers of ||e_i(k)|| against time, one line per method.
    ``errors_m`` maps a method to its (T, F) errors in one world."""
    fig, ax = plt.subplots(figsize=(8, 4))
    for name, err in errors_m.items():
        ax.plot(np.arange(1, len(err) + 1) * dt_s, err.mean(axis=1), lw=0.8, label=name)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("mean tracking error [m]")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
