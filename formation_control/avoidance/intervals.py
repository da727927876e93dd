"""Scan intervals of the front semicircle (paper Section 4.1).

Each side is handled in its own "outward" coordinate u: u = angle for the LHS (angle > 0) and
u = -angle for the RHS, so on both sides the foremost interval is the one with the smallest
u > 0 and "start" is the ray nearest the heading. An interval whose start is the first beam of
its side and that carries on across the heading belongs to both sides: it is kept by the side
that holds more of its beams (ties: LHS), so the robot passes it on the other side, and the
other side drops it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Intervals:
    """Foremost interval per side; ``...`` = (W, F), axis -1 of the per-side arrays = side (2)."""

    valid: np.ndarray  # (..., 2) bool: the side has an interval (avoid flag of Algorithm 1)
    start: np.ndarray  # (..., 2) int: first index (in the side's u-ordered front beams)
    end: np.ndarray  # (..., 2) int: last index, inclusive
    u_rad: np.ndarray  # (2, S) outward angle of each front beam per side
    order: np.ndarray  # (2, S) beam index of each u-ordered front beam per side
    first_positive: int  # index of the first beam with u > 0
    hit: (
        np.ndarray | None
    )  # (..., 2, S) bool: a return closer than the detection range (reference path only)


def front_beams(angles_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """Per side, front beams (|angle| <= 90 deg) ordered by outward angle u.

    Returns ``order`` (2, S) beam indices, ``u`` (2, S) and the index of the first u > 0.
    """
    wrapped = np.angle(np.exp(1j * angles_rad))
    front = np.flatnonzero(np.abs(wrapped) <= np.pi / 2 + 1e-9)
    lhs = front[np.argsort(wrapped[front], kind="stable")]
    rhs = front[np.argsort(-wrapped[front], kind="stable")]
    order = np.stack([lhs, rhs])
    u = np.stack([wrapped[lhs], -wrapped[rhs]])
    first_positive = int(np.searchsorted(u[0], 1e-12))
    if first_positive != int(np.searchsorted(u[1], 1e-12)):
        raise ValueError("the lidar's front beams are not symmetric about the heading")
    return order, u, first_positive


def _bridge_gaps(hit: np.ndarray, gap: int) -> np.ndarray:
    """Fill misses that lie between two hits at most ``gap + 1`` beams apart (axis -1)."""
    out = hit.copy()
    n = hit.shape[-1]
    for a in range(1, gap + 1):
        for b in range(1, gap + 2 - a):
            # out[j] |= hit[j - a] & hit[j + b]
            out[..., a : n - b] |= hit[..., : n - a - b] & hit[..., a + b :]
    return out


def find_intervals(
    ranges_m: np.ndarray, angles_rad: np.ndarray, detect_range_m: float, gap_beams: int
) -> Intervals:
    """Foremost interval per side from scans ``ranges_m`` (..., B) with beam angles (B,)."""
    order, u, i0 = front_beams(angles_rad)
    hit = ranges_m[..., order] < detect_range_m  # (..., 2, S)
    filled = _bridge_gaps(hit, gap_beams)
    S = order.shape[1]
    idx = np.arange(S)
    positive = filled & (idx >= i0)
    valid = positive.any(axis=-1)
    start = np.argmax(positive, axis=-1)  # (..., 2)
    after = ~filled & (idx > start[..., None])
    end = np.where(after.any(axis=-1), np.argmax(after, axis=-1) - 1, S - 1)
    # carry an interval that starts at the first beam of its side back across the heading
    back = filled[..., :i0][..., ::-1]  # (..., 2, i0) nearest-first
    n_back = np.where((~back).any(axis=-1), np.argmax(~back, axis=-1), i0)
    merged = valid & (start == i0) & (n_back > 0)
    start = np.where(merged, i0 - n_back, start)
    both = merged[..., 0] & merged[..., 1]
    keep_lhs = (end[..., 0] - i0) >= (end[..., 1] - i0)
    valid = valid.copy()
    valid[..., 0] &= ~(both & ~keep_lhs)
    valid[..., 1] &= ~(both & keep_lhs)
    return Intervals(valid, start, end, u, order, i0, hit)


def interval_points(
    ranges_m: np.ndarray, angles_rad: np.ndarray, iv: Intervals
) -> tuple[np.ndarray, np.ndarray]:
    """Points of each side's interval in the robot frame and their mask.

    Returns ``xy`` (..., 2, S, 2) and ``mask`` (..., 2, S) (true returns inside [start, end]).
    """
    r = ranges_m[..., iv.order]  # (..., 2, S)
    ang = angles_rad[iv.order]  # (2, S)
    idx = np.arange(iv.order.shape[1])
    inside = (idx >= iv.start[..., None]) & (idx <= iv.end[..., None]) & iv.valid[..., None]
    mask = inside & iv.hit
    rr = np.where(mask, r, 0.0)
    xy = np.stack([rr * np.cos(ang), rr * np.sin(ang)], axis=-1)
    return xy, mask
