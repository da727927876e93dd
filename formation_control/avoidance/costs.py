"""Per-step costs (rewards are their negatives): tracking eq. (7), stream eq. (9), and the
baselines' avoidance costs (APF with a safe distance, exponential). docs/ALGORITHM.md gives
the exact forms and their sources."""

from __future__ import annotations

import numpy as np

from formation_control.avoidance.cylinder import Cylinders

COSTS = ("stream", "apf-risk", "apf-stop", "exponential")


def tracking_cost(e_m: np.ndarray, q_diag: tuple[float, float] = (1.0, 1.0)) -> np.ndarray:
    """e^T Q_e e with Q_e = diag(q_diag) (positive definite; identity by default). (...)"""
    return q_diag[0] * e_m[..., 0] ** 2 + q_diag[1] * e_m[..., 1] ** 2


def stream_cost(
    avoid: np.ndarray,
    c: np.ndarray,
    c_desired: np.ndarray,
    cyl: Cylinders,
    d_risk_m: float,
    min_ray_m: float,
) -> np.ndarray:
    """Eq. (9): sum over sides of 1(avoid_s) (c_s - c_desired_s)^2 (1/||p_m|| - 1/d_risk), the last
    factor floored at 0 (a ray beyond d_risk adds nothing). (W, F)"""
    pm = np.maximum(cyl.shortest_m, min_ray_m)
    factor = np.maximum(1.0 / pm - 1.0 / d_risk_m, 0.0)
    return np.sum(np.where(avoid, (c - c_desired) ** 2 * factor, 0.0), axis=-1)


def closest_return(ranges_m: np.ndarray) -> np.ndarray:
    """Shortest reading of each scan (+inf without a return). (...)"""
    return np.min(ranges_m, axis=-1)


def apf_cost(
    ranges_m: np.ndarray, safe_m: float, gain: float = 1.0, min_ray_m: float = 0.05
) -> np.ndarray:
    """Repulsive potential (Khatib; as used by Samaniego et al. 2018):
    0.5 * gain * (1/rho - 1/safe)^2 for rho < safe, else 0, rho = the scan's closest return."""
    rho = np.maximum(closest_return(ranges_m), min_ray_m)
    return np.where(rho < safe_m, 0.5 * gain * (1.0 / rho - 1.0 / safe_m) ** 2, 0.0)


def exponential_cost(
    ranges_m: np.ndarray, range_max_m: float, gain: float = 1.0, scale_m: float = 0.2
) -> np.ndarray:
    """Exponential obstacle penalty in the spirit of Wang et al. (IEEE TVT 2019):
    gain * exp(-rho / scale) for a return rho within range, else 0 (see docs/ALGORITHM.md)."""
    rho = closest_return(ranges_m)
    return np.where(rho < range_max_m, gain * np.exp(-np.minimum(rho, range_max_m) / scale_m), 0.0)
