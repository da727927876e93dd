"""The node's input checks, on plain objects (no ROS): each bad field named, good ones pass."""

import math
from types import SimpleNamespace as NS

import numpy as np
import pytest

from formation_control.nodes.checks import (
    ReasonThrottle,
    StampPeriod,
    odometry_problem,
    period_problem,
    scan_is_blind,
    scan_problem,
)


def scan(**kw):
    fields = dict(
        angle_min=-math.pi,
        angle_max=math.pi - math.radians(3),
        angle_increment=math.radians(3),
        range_min=0.0,
        range_max=2.0,
        ranges=[math.inf] * 120,
    )
    return NS(**{**fields, **kw})


@pytest.mark.parametrize(
    "fields, reason",
    [
        ({}, None),
        ({"angle_increment": math.nan}, "angle_increment is nan"),
        ({"range_max": math.inf}, "range_max is inf"),
        ({"ranges": []}, "0 readings"),
        ({"range_min": 2.0}, "range_min 2 m, range_max 2 m"),
        ({"angle_increment": 0.0}, "angle_increment is 0"),
        ({"ranges": [1.0] * 240}, "240 readings where the angles give 120"),
        ({"ranges": [1.0] * 121}, None),  # a driver's rounding of angle_max
        (
            {"angle_increment": math.radians(6), "angle_max": math.pi * 3, "ranges": [1.0] * 121},
            "121 readings of 0.10472 rad span more than a turn",
        ),
    ],
)
def test_scan_problem_names_the_bad_field(fields, reason):
    assert scan_problem(scan(**fields)) == reason


@pytest.mark.parametrize(
    "ranges, blind",
    [
        ([math.inf] * 4, False),  # open space (REP 117: no return)
        ([math.nan, math.nan, 1.0, math.nan], False),
        ([math.nan] * 4, True),
        ([-math.inf] * 4, True),
        ([0.05] * 4, True),  # all below range_min
        ([9.0] * 4, True),  # all above range_max
    ],
)
def test_a_scan_without_a_usable_reading_is_blind(ranges, blind):
    assert scan_is_blind(np.array(ranges), 0.12, 3.5) is blind


def odom(x=0.0, qw=1.0, vx=0.0):
    pose = NS(position=NS(x=x, y=0.0), orientation=NS(x=0.0, y=0.0, z=0.0, w=qw))
    twist = NS(linear=NS(x=vx), angular=NS(z=0.0))
    return NS(pose=NS(pose=pose), twist=NS(twist=twist))


def test_odometry_problem():
    assert odometry_problem(odom()) is None
    assert odometry_problem(odom(x=math.nan)) == "pose x is nan"
    assert odometry_problem(odom(qw=0.5)) == "orientation quaternion of norm 0.5"
    assert odometry_problem(odom(vx=math.inf)) == "twist x is inf"


def test_reason_throttle_says_each_reason_once_per_period():
    said, now = [], [0.0]
    warn = ReasonThrottle(said.append, lambda: now[0], period_s=5.0)
    for t in (0.0, 1.0, 2.0):
        now[0] = t
        warn("a")
        warn("b")
    now[0] = 5.5
    warn("a")
    assert said == ["a", "b", "a"]


def test_reason_throttle_takes_reasons_that_differ_in_numbers_for_one():
    said, now = [], [0.0]
    warn = ReasonThrottle(said.append, lambda: now[0], period_s=5.0)
    for norm in ("0.203", "0.204", "2e-05"):
        warn(f"odom: message dropped: orientation quaternion of norm {norm}")
    warn("odom: message dropped: pose x is nan")
    assert said == [
        "odom: message dropped: orientation quaternion of norm 0.203",
        "odom: message dropped: pose x is nan",
    ]


def test_stamp_period_is_the_median_of_its_last_intervals_and_restarts_on_a_stamp_going_back():
    rng = np.random.default_rng(0)
    period = StampPeriod(20)
    t_ns, got = 0, []
    for k in range(40):  # a 5 Hz lidar, +/-20 % jitter, one message lost at k = 30
        t_ns += int(0.2e9 * rng.uniform(0.8, 1.2)) * (2 if k == 30 else 1)
        got.append(period.add(t_ns))
    assert got[:20] == [None] * 20  # 21 stamps give the first 20 intervals
    assert all(abs(p - 0.2) < 0.02 for p in got[20:]), got[20:]
    assert period.add(t_ns) is None  # the same stamp again: a bag played twice, start over
    assert period.add(t_ns + 100_000_000) is None


def test_period_problem_names_the_rate_and_what_to_do_only_beyond_the_tolerance():
    assert period_problem(None, 0.1, 0.15) is None
    assert period_problem(0.114, 0.1, 0.15) is None
    assert period_problem(0.087, 0.1, 0.15) is None
    reason = period_problem(0.2, 0.1, 0.15)
    assert reason.startswith("period 0.200 s (median of its stamps), but dt_s is 0.100 s")
    assert "sync 'timer'" in reason and "10 Hz" in reason
    assert period_problem(0.08, 0.1, 0.15) is not None
