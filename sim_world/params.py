"""World parameters: the single source of every default (paper Table 1 and paper-notes §1-3).

The same dataclass feeds the offline simulator, the trainer and the ROS ``sim_world`` node.
YAML files use the ROS 2 layout ``<node_name>: {ros__parameters: {...}}`` so one file serves
``formation-control simulate --params`` and ``ros2 run ... --ros-args --params-file``.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, TypeVar

import yaml


@dataclass(frozen=True)
class ParamSpec:
    """Description and allowed range of one parameter (what a ROS node declares); ``dynamic``:
    a node takes a new value while it runs (``ros2 param set``), else the parameter is
    read-only there."""

    description: str
    min: float | None = None
    max: float | None = None
    dynamic: bool = False

    def allows(self, value: float) -> bool:
        """Within [min, max]; NaN never is (it fails every comparison)."""
        return (
            value == value
            and (self.min is None or value >= self.min)
            and (self.max is None or value <= self.max)
        )


def range_problem(params: Any, names: Any = None) -> str | None:
    """The first field of a parameter dataclass (of ``names``, default all) that is not an
    integer where its default is one, or lies outside its spec's range, as a phrase; or None."""
    for f in dataclasses.fields(params):
        s: ParamSpec | None = f.metadata.get("spec")
        value = getattr(params, f.name)
        if s is None or isinstance(value, tuple) or (names is not None and f.name not in names):
            continue
        if type(f.default) is int and (
            isinstance(value, bool) or not isinstance(value, numbers.Integral)
        ):
            return f"parameter {f.name}={value!r} must be an integer"
        if not s.allows(value):
            return f"parameter {f.name}={value} is outside [{s.min}, {s.max}]"
    return None


def spec(
    default: Any,
    description: str,
    lo: float | None = None,
    hi: float | None = None,
    dynamic: bool = False,
) -> Any:
    """A dataclass field carrying its ROS description and range in ``metadata``."""
    meta = {"spec": ParamSpec(description, lo, hi, dynamic)}
    if isinstance(default, (list, tuple)):
        return field(default_factory=lambda: tuple(default), metadata=meta)
    return field(default=default, metadata=meta)


@dataclass(frozen=True)
class WorldParams:
    """Every parameter of the simulated world, with the paper's defaults. SI units."""

    # --- time and formation (paper-notes §1, §3)
    dt_s: float = spec(0.1, "Step time [s] (the paper's k in eq. 5)", 1e-3, 1.0)
    n_followers: int = spec(4, "Number of follower robots", 1, 32)
    formation_radius_m: float = spec(
        2.1, "Radius of the formation circle around the navigator [m]", 0.0, 10.0
    )
    slot_angles_deg: tuple = spec(
        [0.0, 90.0, 180.0, 270.0],
        "Slot angles theta_i in the world frame [deg]; empty = evenly spaced for n_followers",
    )
    # --- follower limits (Table 1; acceleration limits decided, see docs/WORLD.md)
    v_max_mps: float = spec(
        0.5, "Follower maximum speed [m/s] (speed is kept in [0, v_max])", 0.0, 5.0
    )
    omega_max_radps: float = spec(0.2, "Follower maximum |angular velocity| [rad/s]", 0.0, 5.0)
    a_max_mps2: float = spec(
        0.3125,
        "Follower maximum |acceleration| [m/s^2]; 0.3125 stops from 0.5 m/s in d_stop = 0.4 m",
        0.0,
        10.0,
    )
    beta_max_radps2: float = spec(
        0.4, "Follower maximum |angular acceleration| [rad/s^2]", 0.0, 10.0
    )
    body_radius_m: float = spec(
        0.0707, "Footprint disc radius [m] (circumscribes the 0.1 m square)", 0.0, 1.0
    )
    # --- navigator (virtual agent 0)
    nav_v_max_mps: float = spec(0.35, "Navigator cruise speed, its top speed [m/s]", 0.0, 5.0)
    nav_omega_max_radps: float = spec(
        0.06, "Navigator maximum |angular velocity| [rad/s]", 0.0, 5.0
    )
    nav_a_max_mps2: float = spec(0.1, "Navigator acceleration when starting [m/s^2]", 0.0, 10.0)
    nav_heading_gain: float = spec(
        0.5, "Navigator heading gain: omega = k * heading error [1/s]", 0.0, 100.0
    )
    nav_goal_min_m: float = spec(
        10.0, "Minimum distance from a goal to the next goal [m]", 0.0, 1000.0
    )
    nav_goal_max_m: float = spec(
        20.0, "Maximum distance from a goal to the next goal [m]", 0.0, 1000.0
    )
    nav_goal_spread_deg: float = spec(
        60.0, "Next goal bearing drawn in +/- this angle of the current heading [deg]", 0.0, 180.0
    )
    nav_goal_tolerance_m: float = spec(
        1.0, "Distance at which a goal counts as reached [m]", 0.0, 100.0
    )
    # --- process noise (paper-notes §1): diag C of x, y, v, alpha, omega; std devs scaled by
    # noise_scale
    noise_scale: float = spec(
        1.0, "Multiplies the process noise std devs (1.0 = paper, 0.0 = noiseless)", 0.0, 100.0
    )
    process_noise_cov: tuple = spec(
        [1e-2, 1e-2, 1e-4, 3.2e-4, 3.2e-6],
        "Process noise covariance diag C [m^2, m^2, (m/s)^2, rad^2, (rad/s)^2] in the robot frame",
    )
    # --- lidar (paper-notes §2)
    lidar_n_beams: int = spec(120, "Number of lidar beams", 1, 4096)
    lidar_angle_min_deg: float = spec(
        -180.0, "Angle of the first beam in the robot frame [deg]", -360.0, 360.0
    )
    lidar_angle_increment_deg: float = spec(3.0, "Angle between beams [deg]", 1e-3, 360.0)
    lidar_range_min_m: float = spec(0.0, "Minimum lidar range [m]", 0.0, 100.0)
    lidar_range_max_m: float = spec(
        2.0, "Maximum lidar range [m]; a beam with no return reports +Inf", 0.01, 100.0
    )
    lidar_noise_std_m: float = spec(
        0.2, "Std dev of the additive Gaussian noise on lidar returns [m]", 0.0, 10.0
    )
    # --- range/bearing sensing (paper-notes §2)
    connection_zone_m: float = spec(
        7.0, "Connection zone delta: agents farther than this are not sensed [m]", 0.0, 1000.0
    )
    range_noise_std_m: float = spec(0.0, "Std dev of the range measurement noise [m]", 0.0, 10.0)
    bearing_noise_std_rad: float = spec(
        0.0, "Std dev of the bearing measurement noise [rad]", 0.0, 10.0
    )
    # --- obstacles (paper-notes §3)
    obstacles_min: int = spec(1, "Minimum number of obstacles per episode", 0, 64)
    obstacles_max: int = spec(5, "Maximum number of obstacles per episode", 0, 64)
    obstacle_radius_min_m: float = spec(0.1, "Minimum obstacle radius [m]", 0.0, 10.0)
    obstacle_radius_max_m: float = spec(0.5, "Maximum obstacle radius [m]", 0.0, 10.0)
    area_half_width_m: float = spec(
        7.0, "Half width of the obstacle square centred on the navigator [m]", 0.1, 1000.0
    )
    d_risk_m: float = spec(
        0.7,
        "Risk distance: avoidance starts; also start-slot clearance of obstacles [m]",
        0.0,
        10.0,
    )
    d_stop_m: float = spec(0.4, "Stop distance: minimum braking distance [m]", 0.0, 10.0)
    respawn_ahead_m: float = spec(
        4.2,
        "A respawned obstacle lies at least this far ahead of the navigator "
        "(slot radius + lidar range) [m]",
        0.0,
        1000.0,
    )

    def __post_init__(self) -> None:
        problem = range_problem(self)
        if problem:
            raise ValueError(problem)
        if self.slot_angles_deg and len(self.slot_angles_deg) != self.n_followers:
            raise ValueError(
                f"slot_angles_deg has {len(self.slot_angles_deg)} entries "
                f"but n_followers={self.n_followers} (slot_angles_deg=() spaces the slots evenly)"
            )
        if len(self.process_noise_cov) != 5 or min(self.process_noise_cov) < 0.0:
            raise ValueError(
                "process_noise_cov needs 5 non-negative entries (x, y, v, alpha, omega)"
            )
        if self.obstacles_min > self.obstacles_max:
            raise ValueError("obstacles_min must not exceed obstacles_max")
        if self.obstacle_radius_min_m > self.obstacle_radius_max_m:
            raise ValueError("obstacle_radius_min_m must not exceed obstacle_radius_max_m")
        if self.nav_goal_min_m > self.nav_goal_max_m:
            raise ValueError("nav_goal_min_m must not exceed nav_goal_max_m")

    @property
    def slot_angles_rad(self) -> tuple[float, ...]:
        if self.slot_angles_deg:
            return tuple(math.radians(a) for a in self.slot_angles_deg)
        return tuple(2.0 * math.pi * i / self.n_followers for i in range(self.n_followers))


P = TypeVar("P")


def param_specs(cls: type) -> dict[str, tuple[Any, ParamSpec]]:
    """``{name: (default, spec)}`` of a parameter dataclass, for declaring ROS parameters.
    Fields without a spec (a nested dataclass) are left out."""
    out = {}
    for f in dataclasses.fields(cls):
        if "spec" not in f.metadata:
            continue
        default = f.default if f.default is not dataclasses.MISSING else f.default_factory()  # type: ignore[misc]
        out[f.name] = (default, f.metadata["spec"])
    return out


def field_names(*classes: type) -> set[str]:
    """Names of the fields of parameter dataclasses (the keys a params YAML section may use)."""
    return {f.name for c in classes for f in dataclasses.fields(c)}


def from_mapping(cls: type[P], values: Mapping[str, Any], source: str = "parameters") -> P:
    """Build a parameter dataclass from a mapping, rejecting unknown keys with a one-line
    reason."""
    names = {f.name: f for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    unknown = sorted(set(values) - set(names))
    if unknown:
        raise ValueError(f"{source}: unknown parameter(s) {', '.join(unknown)}")
    kwargs = {}
    for key, value in values.items():
        default = param_specs(cls)[key][0]
        if isinstance(default, tuple):
            value = tuple(float(v) for v in value)
        elif isinstance(default, bool):
            value = bool(value)
        elif isinstance(default, int):
            if float(value) != int(value):
                raise ValueError(f"{source}: {key} must be an integer, got {value}")
            value = int(value)
        elif isinstance(default, float):
            value = float(value)
        kwargs[key] = value
    return cls(**kwargs)


def load_yaml(
    cls: type[P], path: str | Path, node_name: str, ignore: frozenset[str] = frozenset()
) -> P:
    """Read ``node_name.ros__parameters`` (or ``/**``) of a ROS 2 params file into ``cls``;
    keys in ``ignore`` belong to the node itself, not to ``cls``."""
    data = yaml.safe_load(Path(path).read_text()) or {}
    for key in (node_name, f"/{node_name}", "/**"):
        if key in data:
            section = data[key].get("ros__parameters", {})
            break
    else:
        raise ValueError(f"{path}: no '{node_name}: ros__parameters:' section")
    section = {k: v for k, v in section.items() if k != "use_sim_time" and k not in ignore}
    return from_mapping(cls, section, source=str(path))
