"""Parameters of the avoidance layer: one source of defaults (docs/ALGORITHM.md explains each)."""

from __future__ import annotations

from dataclasses import dataclass

from sim_world.params import spec

CIRCLE_FITS = ("lsq", "triangle")


@dataclass(frozen=True)
class AvoidanceParams:
    d_risk_m: float = spec(
        0.7,
        "Risk distance: a side avoids while its interval has a return closer than this [m]",
        0.0,
        10.0,
    )
    d_stop_m: float = spec(
        0.4,
        "Stop distance: c_bound keeps the robot this far from the cylinder surface abeam [m]",
        0.0,
        10.0,
    )
    detect_range_m: float = spec(
        0.7, "Returns closer than this form scan intervals [m] (default d_risk)", 0.0, 100.0
    )
    gap_beams: int = spec(
        1, "Beams without a return bridged inside one interval (lidar noise)", 0, 10
    )
    circle_fit: str = spec(
        "lsq",
        "Virtual cylinder estimate: 'lsq' (least squares over the interval) or 'triangle' (paper)",
    )
    default_radius_m: float = spec(
        0.1, "Radius of the default cylinder when no circle can be fitted [m]", 0.0, 10.0
    )
    max_radius_m: float = spec(
        1.0, "A fitted circle larger than this falls back to the default cylinder [m]", 0.0, 100.0
    )
    flow_speed: float = spec(1.0, "Strength U of the uniform flow in eq. (4) [m/s]", 1e-6, 100.0)
    same_tolerance_deg: float = spec(
        3.0,
        "The cylinder is the same while |alpha_start| does not shrink by more than this [deg]",
        0.0,
        90.0,
    )
    min_ray_m: float = spec(
        0.05, "Floor on ||p_m|| in the 1/||p_m|| factor of eq. (9) [m]", 1e-6, 10.0
    )

    def __post_init__(self) -> None:
        if self.circle_fit not in CIRCLE_FITS:
            raise ValueError(
                f"circle_fit must be one of {', '.join(CIRCLE_FITS)}, got '{self.circle_fit}'"
            )
