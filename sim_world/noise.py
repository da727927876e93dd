"""The world's Gaussian noise: per-world blocks of standard normal draws (streams that kernels
draw from directly are ``bitgen.Streams``).

Each world draws from its own ``Generator`` (``rng.world_generators``), in order, so its noise
is a function of its seed and history alone, whatever batch it runs in. The draws are numpy's
own ziggurat run on each world's stream in jitted code (``bitgen.standard_normal``; blocks are
filled by ``bitgen.fill_normal``, the worlds over numba's threads): the numbers numpy's
``standard_normal`` would give, at a fraction of its per-call cost.
"""

from __future__ import annotations

import numpy as np

from sim_world.bitgen import Streams, fill_normal


class BlockNormal(Streams):
    """Standard normal draws of shape ``(n_worlds, *shape)`` per step, one stream per world,
    drawn ``block`` steps at a time (each world's block in step order, as its Generator
    would draw them one step at a time)."""

    def __init__(
        self, generators: list[np.random.Generator], shape: tuple[int, ...], block: int = 64
    ) -> None:
        super().__init__(generators)
        self._block = block
        self._buf = np.empty((len(generators), block, *shape))  # (n_worlds, block, *shape)
        self._all = np.arange(len(generators))  # (n_worlds,)
        self._next = block

    def reseed(self, world: int, generator: np.random.Generator) -> None:
        """Give ``world`` a new stream from this step on: the rest of the current block is
        drawn from it now, so its draws are the new stream's in order, as for a fresh world."""
        super().reseed(world, generator)
        if self._next < self._block:
            generator.standard_normal(out=self._buf[world, self._next :])

    def draw(self) -> np.ndarray:
        """Next step's draws, ``(n_worlds, *shape)`` (a view into the block)."""
        if self._next == self._block:
            fill_normal(self.bits, self._buf, self._all)
            self._next = 0
        out = self._buf[:, self._next]
        self._next += 1
        return out


class Zeros:
    """The draws of a noise whose std devs are all 0: zeros, and nothing drawn.

    Every world's streams are its own, so leaving one untouched changes no other draw, and
    0 x a draw is exactly 0: the world is bit for bit the one that drew and scaled them.
    """

    def __init__(self, n_worlds: int, shape: tuple[int, ...]) -> None:
        self._zeros = np.zeros((n_worlds, *shape))  # (n_worlds, *shape)
        self._zeros.flags.writeable = False

    def reseed(self, world: int, generator: np.random.Generator) -> None:
        """Nothing to reseed: no draw is ever taken."""

    def draw(self) -> np.ndarray:
        return self._zeros
