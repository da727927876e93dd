"""Checks of what a robot's drivers send, before a message reaches the controller.

Standard library and numpy only (the messages are read by attribute, so the tests hand in
plain objects): each check returns ``None`` for a usable message or a short reason that the
node logs (throttled, per reason) when it drops the message. A dropped message counts as
missing data, so the watchdog stops the robot if no good one follows. The suite's own
measurement formats check themselves (``problem`` in ``formation_control.wire.relative`` and
``.bearings``).
"""

from __future__ import annotations

import math
import re
from collections import deque
from typing import Callable

import numpy as np

MAX_BEAMS = 100_000  # more readings than any 2-D lidar has: a corrupt message
ANGLE_SLACK = 1  # readings the header's angles may disagree by (drivers round angle_max)
QUATERNION_TOLERANCE = 1e-2  # |q| may differ from 1 by this much (float32 drivers)


def _finite(msg, names: tuple[str, ...]) -> str | None:
    for name in names:
        value = float(getattr(msg, name))
        if not math.isfinite(value):
            return f"{name} is {value}"
    return None


def scan_problem(msg) -> str | None:
    """A LaserScan whose header fields cannot place its readings (REP 117 governs the readings
    themselves: those are judged by ``scan_is_blind``)."""
    reason = _finite(msg, ("angle_min", "angle_max", "angle_increment", "range_min", "range_max"))
    if reason:
        return reason
    n = len(msg.ranges)
    if not 1 <= n <= MAX_BEAMS:
        return f"{n} readings"
    if not 0.0 <= msg.range_min < msg.range_max:
        return f"range_min {msg.range_min:g} m, range_max {msg.range_max:g} m"
    if msg.angle_increment == 0.0:
        return "angle_increment is 0"
    expected = round((msg.angle_max - msg.angle_min) / msg.angle_increment) + 1
    if abs(expected - n) > ANGLE_SLACK:
        return f"{n} readings where the angles give {expected}"
    if abs(msg.angle_increment) * (n - 1) > 2.0 * math.pi + abs(msg.angle_increment):
        return f"{n} readings of {msg.angle_increment:g} rad span more than a turn"
    return None


def scan_is_blind(ranges: np.ndarray, range_min_m: float, range_max_m: float) -> bool:
    """No reading says anything about the space around: none within [range_min, range_max]
    and none +Inf (REP 117: no return, i.e. clear to range_max). All NaN (errors), all -Inf
    (too close to measure) or all below range_min is a blind lidar, not open space."""
    r = np.asarray(ranges, dtype=np.float64)
    valid = (r >= range_min_m) & (r <= range_max_m)  # False for NaN
    return not bool(np.any(valid | np.isposinf(r)))


def odometry_problem(msg) -> str | None:
    """nav_msgs/Odometry with a usable planar pose and twist."""
    pose, twist = msg.pose.pose, msg.twist.twist
    reason = _finite(pose.position, ("x", "y")) or _finite(pose.orientation, ("x", "y", "z", "w"))
    if reason:
        return f"pose {reason}"
    q = pose.orientation
    norm = math.sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w)
    if abs(norm - 1.0) > QUATERNION_TOLERANCE:
        return f"orientation quaternion of norm {norm:.3g}"
    reason = _finite(twist.linear, ("x",)) or _finite(twist.angular, ("z",))
    return f"twist {reason}" if reason else None


_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:e[-+]?\d+)?")  # in a reason


class ReasonThrottle:
    """Says each reason at once, then at most once per ``period_s`` (per kind of reason, so a
    second fault is never hidden behind the first); ``now_s`` is any monotonic clock. Reasons
    that differ only in their numbers are one kind: a quaternion of norm 0.203, then 0.204, is
    the same fault, said once."""

    def __init__(self, say: Callable[[str], None], now_s: Callable[[], float], period_s: float):
        self.say, self.now_s, self.period_s = say, now_s, period_s
        self.last: dict[str, float] = {}

    def __call__(self, reason: str) -> None:
        t, kind = self.now_s(), _NUMBER.sub("#", reason)
        if kind not in self.last or t - self.last[kind] >= self.period_s:
            self.last[kind] = t
            self.say(reason)


class StampPeriod:
    """The period of a stamped stream [s]: the median of its last ``n`` stamp intervals, None
    until there are ``n``. A stamp that does not move forward (a bag played again, a driver
    restarted) starts it over. The median, not the mean: a driver's jitter and one dropped
    message must not make a healthy stream look slow."""

    def __init__(self, n: int) -> None:
        self.n = n
        self.last_ns: int | None = None
        self.intervals_s: deque[float] = deque(maxlen=n)

    def add(self, t_ns: int) -> float | None:
        if self.last_ns is not None and t_ns <= self.last_ns:
            self.intervals_s.clear()
        elif self.last_ns is not None:
            self.intervals_s.append((t_ns - self.last_ns) * 1e-9)
        self.last_ns = t_ns
        return float(np.median(self.intervals_s)) if len(self.intervals_s) == self.n else None


def period_problem(period_s: float | None, dt_s: float, tolerance: float) -> str | None:
    """Why a scan ``period_s`` cannot pace the control loop (``sync: scan``: one step per scan),
    or None. The controller, its estimators and a policy were made for one step every ``dt_s``:
    at another rate the accelerations are held for the wrong time and the velocity estimates
    are off by the ratio."""
    if period_s is None or abs(period_s - dt_s) <= tolerance * dt_s:
        return None
    return (
        f"period {period_s:.3f} s (median of its stamps), but dt_s is {dt_s:.3f} s: with sync "
        f"'scan' each scan is one control step, so the controller runs at the wrong rate; use "
        f"sync 'timer' (steps every dt_s from the latest scan) or a lidar at {1.0 / dt_s:g} Hz"
    )
