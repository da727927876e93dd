import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from formation_control.avoidance.costs import (
    apf_cost,
    exponential_cost,
    stream_cost,
    tracking_cost,
)
from formation_control.avoidance.cylinder import circumcircle, lsq_circle, virtual_cylinders
from formation_control.avoidance.intervals import find_intervals, front_beams
from formation_control.avoidance.observation import E_OBS_MAX_M, clip_norm
from formation_control.avoidance.params import AvoidanceParams
from formation_control.avoidance.stream import (
    StreamAvoidance,
    bound_value,
    robot_stream_value,
    stream_value,
)
from formation_control.controllers.stream import flow_direction
from sim_world.lidar import BeamGeometry, cast

GEOM = BeamGeometry(120, -math.pi, math.radians(3.0), 0.0, 2.0)
ANGLES = GEOM.angles_rad


def scan_of(centre, radius, geom=GEOM):
    """Noiseless scan (1, 1, B) of one disc seen from the origin, heading +x."""
    return cast(
        np.zeros((1, 1, 2)),
        np.zeros((1, 1)),
        np.array([[centre]], float),
        np.array([[radius]], float),
        0.0,
        geom,
    )


def test_front_beams_are_ordered_outward():
    order, u, i0 = front_beams(ANGLES)
    assert np.all(np.diff(u[0]) > 0) and np.all(np.diff(u[1]) > 0)
    assert u[0, i0] == pytest.approx(math.radians(3.0)) and u[0, i0 - 1] == pytest.approx(0.0)
    assert np.all(np.abs(u) <= math.pi / 2 + 1e-9)


def test_circumcircle_of_exact_points():
    c, r = np.array([0.3, -1.2]), 0.7
    pts = [c + r * np.array([math.cos(t), math.sin(t)]) for t in (0.1, 1.9, 4.0)]
    centre, radius, ok = circumcircle(*[np.asarray(p) for p in pts])
    assert ok and radius == pytest.approx(r) and centre == pytest.approx(c)
    _, _, ok = circumcircle(np.array([0.0, 0.0]), np.array([1.0, 1.0]), np.array([2.0, 2.0]))
    assert not ok


def test_lsq_circle_of_exact_points():
    c, r = np.array([1.0, 0.5]), 0.4
    t = np.linspace(2.0, 3.5, 9)
    xy = c + r * np.stack([np.cos(t), np.sin(t)], -1)
    centre, radius, ok = lsq_circle(xy, np.ones(9, bool))
    assert ok and radius == pytest.approx(r) and centre == pytest.approx(c)


@pytest.mark.parametrize("fit", ["lsq", "triangle"])
@pytest.mark.parametrize(
    "centre,radius", [((0.9, 0.45), 0.3), ((0.8, -0.5), 0.4), ((0.6, 0.35), 0.15)]
)
def test_cylinder_recovered_from_noiseless_scan(fit, centre, radius):
    p = AvoidanceParams(circle_fit=fit, detect_range_m=2.0)
    ranges = scan_of(centre, radius)
    iv = find_intervals(ranges, ANGLES, p.detect_range_m, p.gap_beams)
    side = 0 if centre[1] > 0 else 1
    assert iv.valid[0, 0, side] and not iv.valid[0, 0, 1 - side]
    cyl = virtual_cylinders(ranges, ANGLES, iv, p)
    assert cyl.fitted[0, 0, side]
    assert np.hypot(*(cyl.centre_m[0, 0, side] - centre)) < 0.03
    assert abs(cyl.radius_m[0, 0, side] - radius) < 0.03


def test_obstacle_across_both_sides_goes_to_one_side():
    p = AvoidanceParams(detect_range_m=2.0)
    ranges = scan_of((1.0, 0.1), 0.4)  # more of it on the left
    iv = find_intervals(ranges, ANGLES, p.detect_range_m, p.gap_beams)
    assert iv.valid[0, 0].tolist() == [True, False]
    cyl = virtual_cylinders(ranges, ANGLES, iv, p)
    assert np.hypot(*(cyl.centre_m[0, 0, 0] - [1.0, 0.1])) < 0.03
    mirrored = scan_of((1.0, -0.1), 0.4)
    assert find_intervals(mirrored, ANGLES, 2.0, 1).valid[0, 0].tolist() == [False, True]


def test_foremost_interval_is_nearest_the_heading():
    centres = np.array([[[0.6, 0.25], [0.2, 0.6]]])
    ranges = cast(
        np.zeros((1, 1, 2)), np.zeros((1, 1)), centres, np.array([[0.1, 0.1]]), 0.0, GEOM
    )
    iv = find_intervals(ranges, ANGLES, 2.0, 0)
    u_start = iv.u_rad[0, iv.start[0, 0, 0]]
    assert u_start < math.atan2(0.6, 0.2) - 0.2  # the obstacle near the heading, not the one abeam


def test_stream_function_zero_on_surface_and_axis():
    r = 0.4
    t = np.linspace(0, 2 * np.pi, 50)
    assert np.allclose(stream_value(r * np.cos(t), r * np.sin(t), r, 1.0), 0.0, atol=1e-12)
    assert np.allclose(stream_value(np.linspace(-3, 3, 11), np.zeros(11), r, 1.0), 0.0)
    assert stream_value(np.array(-5.0), np.array(1.0), r, 1.0) == pytest.approx(1.0 - r * r / 26.0)


def test_bound_is_d_stop_from_the_surface_abeam():
    r = np.array([[0.3, 0.3]])
    c = bound_value(r, 0.4, 1.0)
    y = np.array([-0.7, 0.7])
    assert c[0] == pytest.approx(y - 0.09 / y)
    assert c[0, 0] < 0 < c[0, 1]


def follow_streamline(start_xy, r, d_stop, dt=0.01, steps=4000):
    """Integrate the flow field from a start point (cylinder frame); return min surface
    distance."""
    x, y = start_xy
    closest = np.inf
    for _ in range(steps):
        angle = flow_direction(np.array([-x, -y]), np.array(r))
        x, y = x + dt * math.cos(angle), y + dt * math.sin(angle)
        closest = min(closest, math.hypot(x, y) - r)
        if x > 3.0:
            break
    return closest


@pytest.mark.parametrize("r", [0.1, 0.3, 0.5])
def test_robot_on_its_bounded_streamline_keeps_d_stop(r):
    d_stop = 0.4
    c_bound = float(
        bound_value(np.array([r, r]), d_stop, 1.0)[1]
    )  # RHS: pass on the left, psi > 0
    # start 2 m upstream on the streamline psi = c_bound:
    # solve y (1 - r^2 / (x^2 + y^2)) = c_bound for y
    x0 = -2.0
    ys = np.linspace(0.01, 2.0, 20001)
    y0 = ys[np.argmin(np.abs(stream_value(np.full_like(ys, x0), ys, r, 1.0) - c_bound))]
    assert follow_streamline((x0, y0), r, d_stop) >= d_stop - 0.01


def test_c_desired_keeps_the_bound_and_holds_while_passing():
    p = AvoidanceParams(detect_range_m=2.0)
    av = StreamAvoidance(p, ANGLES)
    # an obstacle dead ahead-right, slightly off the axis: the robot's own streamline is too close
    iv, cyl, c = av.update(scan_of((1.0, -0.3), 0.3))
    assert av.avoid[0, 0].tolist() == [False, True]
    c_bound = bound_value(cyl.radius_m, p.d_stop_m, 1.0)[0, 0, 1]
    assert av.c_desired[0, 0, 1] == pytest.approx(max(c[0, 0, 1], c_bound))
    first = av.c_desired.copy()
    # one step later the robot moved 5 cm forward: same obstacle, c_desired unchanged
    av.update(scan_of((0.95, -0.3), 0.3))
    assert av.c_desired[0, 0, 1] == pytest.approx(first[0, 0, 1])


def test_costs():
    assert tracking_cost(np.array([3.0, 4.0])) == pytest.approx(25.0)
    ranges = np.full((1, 1, 120), np.inf)
    assert apf_cost(ranges, 0.7)[0, 0] == 0.0 and exponential_cost(ranges, 2.0)[0, 0] == 0.0
    ranges[0, 0, 60] = 0.35
    assert apf_cost(ranges, 0.7)[0, 0] == pytest.approx(0.5 * (1 / 0.35 - 1 / 0.7) ** 2)
    assert apf_cost(ranges, 0.4)[0, 0] == pytest.approx(0.5 * (1 / 0.35 - 1 / 0.4) ** 2)
    assert exponential_cost(ranges, 2.0)[0, 0] == pytest.approx(math.exp(-0.35 / 0.2))


scan_values = st.one_of(st.just(np.inf), st.floats(0.0, 2.5))


@settings(max_examples=300, deadline=None)
@given(
    st.lists(scan_values, min_size=120, max_size=120),
    st.sampled_from(["lsq", "triangle"]),
    st.integers(0, 2),
)
def test_random_scans_never_give_nan_and_stay_consistent(values, fit, gap):
    p = AvoidanceParams(circle_fit=fit, gap_beams=gap)
    ranges = np.asarray(values, float)[None, None]
    av = StreamAvoidance(p, ANGLES)
    for _ in range(2):
        iv, cyl, c = av.update(ranges)
        for arr in (cyl.centre_m, cyl.radius_m, cyl.rays, c, av.c_desired):
            assert np.all(np.isfinite(arr))
        assert np.all(cyl.radius_m[~av.avoid] == 0.0)
        assert np.all(av.c_desired[~av.avoid] == 0.0)
        assert np.all(cyl.radius_m[av.avoid] > 0.0)
        assert np.all(cyl.radius_m <= p.max_radius_m)
        cost = stream_cost(av.avoid, c, av.c_desired, cyl, p.d_risk_m, p.min_ray_m)
        assert np.all(np.isfinite(cost)) and np.all(cost >= 0.0)
        front = (np.abs(ANGLES) <= math.pi / 2 + 1e-9) & (np.abs(ANGLES) > 1e-9)
        lhs_hit = (ranges[0, 0, front & (ANGLES > 0)] < p.detect_range_m).any()
        rhs_hit = (ranges[0, 0, front & (ANGLES < 0)] < p.detect_range_m).any()
        if lhs_hit or rhs_hit:
            assert av.avoid.any()  # a return in front is never ignored by both sides
        beams = [
            set(iv.order[k, iv.start[0, 0, k] : iv.end[0, 0, k] + 1])
            if av.avoid[0, 0, k]
            else set()
            for k in (0, 1)
        ]
        for k, sign in ((0, 1.0), (1, -1.0)):  # LHS = angle > 0, RHS = angle < 0 (REP 103)
            if not av.avoid[0, 0, k]:
                continue
            own = np.array(sorted(beams[k]))
            assert np.all(np.abs(ANGLES[own]) <= math.pi / 2 + 1e-9)  # front semicircle only
            hits = own[ranges[0, 0, own] < p.detect_range_m]
            assert len(hits) > 0  # a flag needs a return of its own
            # on its own side, or an obstacle across the heading given to this side
            assert np.any(sign * ANGLES[hits] >= -1e-9) or np.any(np.abs(ANGLES[own]) < 1e-9)
        assert (
            not beams[0] & beams[1]
        )  # an obstacle across the heading is avoided on one side only


@pytest.mark.parametrize("case", ["all-miss", "all-hit", "one-ray", "two-rays", "collinear"])
def test_degenerate_scans(case):
    ranges = np.full((1, 1, 120), np.inf)
    if case == "all-hit":
        ranges[:] = 0.5
    elif case == "one-ray":
        ranges[0, 0, 65] = 0.5
    elif case == "two-rays":
        ranges[0, 0, 65:67] = 0.5
    elif case == "collinear":  # a flat wall 0.5 m ahead: points on the line x = 0.5
        ang = ANGLES[55:66]
        ranges[0, 0, 55:66] = 0.5 / np.cos(ang)
    p = AvoidanceParams()
    av = StreamAvoidance(p, ANGLES)
    iv, cyl, c = av.update(ranges)
    assert np.all(np.isfinite(c)) and np.all(np.isfinite(cyl.centre_m))
    if case == "all-miss":
        assert not av.avoid.any()
    else:
        assert av.avoid.any()
        s = int(np.argmax(av.avoid[0, 0]))
        assert 0.0 < cyl.radius_m[0, 0, s] <= p.max_radius_m
        assert (
            np.hypot(*cyl.centre_m[0, 0, s]) > cyl.shortest_m[0, 0, s]
        )  # centre behind the nearest point
    if case in ("one-ray", "two-rays"):
        assert not cyl.fitted.any()  # default cylinder
    assert np.all(np.isfinite(robot_stream_value(cyl, 1.0)))


def test_observation_clips_the_error_norm_and_keeps_its_direction():
    e = np.array([[[6.0, -8.0], [0.3, 0.4], [0.0, 0.0]]])  # (W=1, F=3, 2)
    out = clip_norm(e, E_OBS_MAX_M)
    assert np.allclose(out[0, 0], [0.6 * E_OBS_MAX_M, -0.8 * E_OBS_MAX_M])
    assert np.array_equal(out[0, 1:], e[0, 1:])
