"""The jitted noise draws are numpy's own: the same numbers from the same streams."""

import pickle

import numpy as np

from sim_world.bitgen import Streams, addresses, fill_normal
from sim_world.noise import BlockNormal


def test_fill_normal_draws_what_standard_normal_draws():
    """Enough draws that the ziggurat's rare wedge and tail cases (~0.7 %) are all taken."""
    fast = [np.random.default_rng(s) for s in range(3)]
    slow = [np.random.default_rng(s) for s in range(3)]
    rows = np.empty((3, 2, 200_000))
    fill_normal(addresses(fast), rows, np.array([0, 2]))
    assert np.array_equal(rows[0], slow[0].standard_normal((2, 200_000)))
    assert np.array_equal(rows[2], slow[2].standard_normal((2, 200_000)))
    # the streams advanced exactly as numpy's: world 1 untouched, the others in step
    assert [g.random() for g in fast] == [g.random() for g in slow]


def test_fill_normal_refuses_rows_it_cannot_fill_in_place():
    rows = np.empty((2, 8))[:, ::2]
    try:
        fill_normal(addresses([np.random.default_rng(0)] * 2), rows, np.arange(2))
    except ValueError as err:
        assert "C-contiguous float64" in str(err)
    else:
        raise AssertionError("a strided array was accepted")


def test_a_pickled_block_draws_on_from_its_own_generators():
    block = BlockNormal([np.random.default_rng(s) for s in range(2)], (3,), block=4)
    block.draw()
    copy = pickle.loads(pickle.dumps(block))
    for _ in range(9):  # across two refills
        assert np.array_equal(copy.draw(), block.draw())


def test_a_reseeded_stream_draws_from_its_new_generator():
    streams = Streams([np.random.default_rng(s) for s in range(2)])
    streams.reseed(1, np.random.default_rng(9))
    rows = np.empty((2, 16))
    fill_normal(streams.bits, rows, np.array([1]))
    assert np.array_equal(rows[1], np.random.default_rng(9).standard_normal(16))
