"""Paired comparison of two methods run on the same worlds: the difference of their means and a
bootstrap confidence interval over the worlds.

Every protocol runs every method on the same world seeds, so the per-world values are paired.
Resampling worlds (the pairs together, not each method's episodes apart) keeps what a world
gives both methods alike (its obstacles, its navigator's path) out of the spread. The interval
is the percentile bootstrap of the mean difference, the kind of interval estimate rliable
(Agarwal et al. 2021) reports in place of a bare mean; it is drawn from a seeded Generator, so
the same report always gives the same interval. With 50-100 worlds and collision rates that are
0 in most episodes it is an approximate interval, not a test at an exact level.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

CONFIDENCE = 0.95
RESAMPLES = 10_000
MIN_WORLDS = 10  # fewer paired worlds give no interval worth the name


@dataclass(frozen=True)
class Difference:
    """mean(ours) - factor x mean(theirs) over n paired worlds, with its interval [low, high]."""

    value: float
    low: float
    high: float
    n: int

    @property
    def beyond_spread(self) -> bool:
        """True when the interval excludes 0: the sign of the difference is not the worlds'
        chance."""
        return self.low > 0.0 or self.high < 0.0


def paired_difference(
    ours: np.ndarray,
    theirs: np.ndarray,
    factor: float = 1.0,
    confidence: float = CONFIDENCE,
    resamples: int = RESAMPLES,
    seed: int = 0,
) -> Difference:
    """``ours`` and ``theirs``: one value per world, (N,), world k of both the same world."""
    ours, theirs = np.asarray(ours, dtype=float), np.asarray(theirs, dtype=float)
    if ours.ndim != 1 or ours.shape != theirs.shape or ours.size == 0:
        raise ValueError(
            f"need one value per world for both methods, got shapes {ours.shape} and "
            f"{theirs.shape}"
        )
    diff = ours - factor * theirs  # (N,)
    rng = np.random.default_rng(seed)
    means = diff[rng.integers(0, diff.size, size=(resamples, diff.size))].mean(axis=1)
    low, high = np.quantile(means, [(1.0 - confidence) / 2.0, (1.0 + confidence) / 2.0])
    return Difference(float(diff.mean()), float(low), float(high), int(diff.size))


def difference_text(d: Difference, unit: str) -> str:
    """One clause for a target line: the difference, its interval and whether it is beyond the
    worlds' spread (no interval from fewer than ``MIN_WORLDS`` worlds)."""

    def signed(x: float) -> str:
        return f"{round(x, 9) + 0.0:+.4f}"  # + 0.0: no '-0.0000' from a last-bit negative

    if d.n < MIN_WORLDS:
        return f"difference {signed(d.value)} {unit} over {d.n} worlds: too few for an interval"
    if d.low == d.high == 0.0:
        return f"no difference in any of the {d.n} paired worlds"
    verdict = "beyond" if d.beyond_spread else "within"
    return (
        f"difference {signed(d.value)} {unit}, {CONFIDENCE:.0%} CI [{signed(d.low)}, "
        f"{signed(d.high)}] over {d.n} paired worlds: {verdict} the worlds' spread"
    )


def interval_note(n_worlds: int) -> str:
    """What the target lines' intervals mean, for a results page."""
    if n_worlds < MIN_WORLDS:
        return (
            f"A comparison of two methods also gives their mean difference over the "
            f"{n_worlds} worlds, but no interval: fewer than {MIN_WORLDS} worlds give none "
            "worth the name (`formation_control/comparison.py`)."
        )
    return (
        f"A comparison of two methods also gives their paired difference over the {n_worlds} "
        f"worlds and its {CONFIDENCE:.0%} bootstrap interval (`formation_control/comparison.py`). "
        "'Within the worlds' spread': the interval includes 0, so these worlds do not show "
        "which of the two is better, whether the target is marked met or not."
    )


def paired_clause(
    per_episode: dict[str, dict[str, list[float]]], ours: str, theirs: str
) -> Callable[..., str]:
    """``clause(metric, unit, factor=1)``: '; difference ..., CI ...' of ``ours`` minus
    ``factor`` x ``theirs`` over their paired worlds, or '' when the report
    has no per-world values of both (a report written before they were kept)."""

    def clause(metric: str, unit: str, factor: float = 1.0) -> str:
        if ours not in per_episode or theirs not in per_episode:
            return ""
        d = paired_difference(per_episode[ours][metric], per_episode[theirs][metric], factor)
        return "; " + difference_text(d, unit)

    return clause
