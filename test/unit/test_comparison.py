"""The paired comparison behind the target lines: difference of means and its interval."""

import numpy as np
import pytest

from formation_control.comparison import (
    MIN_WORLDS,
    difference_text,
    interval_note,
    paired_clause,
    paired_difference,
)


def test_a_shift_beyond_the_spread_is_found():
    rng = np.random.default_rng(3)
    theirs = rng.normal(1.0, 0.3, 50)  # worlds differ a lot from each other ...
    ours = theirs + 0.05 + rng.normal(0.0, 0.01, 50)  # ... but ours is always a little worse
    d = paired_difference(ours, theirs)
    assert d.value == pytest.approx(np.mean(ours - theirs))
    assert 0.0 < d.low < d.value < d.high and d.beyond_spread
    assert d.n == 50


def test_the_pairing_matters_and_noise_is_within():
    rng = np.random.default_rng(4)
    theirs = rng.normal(1.0, 0.3, 50)
    ours = theirs + rng.normal(0.0, 0.1, 50)  # the same method, other noise
    d = paired_difference(ours, theirs)
    assert d.low < 0.0 < d.high and not d.beyond_spread
    shuffled = paired_difference(ours, rng.permutation(theirs))  # pairs broken: wider
    assert shuffled.high - shuffled.low > 2 * (d.high - d.low)


def test_factor_and_identical_methods():
    x = np.array([0.0, 0.0, 0.2, 0.0])
    same = paired_difference(x, x)
    assert (same.value, same.low, same.high) == (0.0, 0.0, 0.0) and not same.beyond_spread
    scaled = paired_difference(1.05 * x, x, factor=1.05)
    assert scaled.value == pytest.approx(0.0) and not scaled.beyond_spread
    assert paired_difference(x, 2 * x) == paired_difference(x, 2 * x)  # seeded: repeatable


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match="one value per world"):
        paired_difference([1.0, 2.0], [1.0])
    with pytest.raises(ValueError, match="one value per world"):
        paired_difference([], [])


def test_clause_text_and_missing_methods():
    per = {
        "a": {"collision_rate_pct": [0.1, 0.2, 0.3, 0.1] * 3},
        "b": {"collision_rate_pct": [0.0, 0.1, 0.2, 0.0] * 3},
        "few": {"collision_rate_pct": [0.1, 0.2]},
        "fewer": {"collision_rate_pct": [0.0, 0.2]},
    }
    text = paired_clause(per, "a", "b")("collision_rate_pct", "%")
    assert text == (
        "; difference +0.1000 %, 95% CI [+0.1000, +0.1000] over 12 paired worlds: "
        "beyond the worlds' spread"
    )
    assert paired_clause(per, "a", "c")("collision_rate_pct", "%") == ""
    assert paired_clause(per, "few", "fewer")("collision_rate_pct", "%") == (
        "; difference +0.0500 % over 2 worlds: too few for an interval"
    )
    assert paired_clause(per, "a", "a")("collision_rate_pct", "%") == (
        "; no difference in any of the 12 paired worlds"
    )


def test_a_last_bit_negative_is_written_as_zero():
    x = np.array([0.1, 0.2, 0.3] * 4)
    d = difference_text(paired_difference(x, x + 1e-17), "%")  # -0.0 after rounding
    assert "-0.0000" not in d


def test_the_note_promises_an_interval_only_where_the_lines_give_one():
    assert "95% bootstrap interval" in interval_note(MIN_WORLDS)
    few = interval_note(MIN_WORLDS - 1)
    assert "no interval" in few and "bootstrap" not in few
