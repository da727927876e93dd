"""Per-world random streams.

Every world owns a ``numpy.random.SeedSequence(world_seed)`` spawned into independent
streams (scenario, process noise, lidar noise, sensing noise, navigator). The navigator's
own stream lets the ROS navigator node reproduce world ``s``'s navigator from the seed alone.
World ``s`` therefore sees the same obstacles, goals and noise whether it runs alone or in a
batch of 512, which is what makes "seed s" mean one world in evaluation, training and the ROS
simulator alike. Gaussian noise is drawn per world in blocks of ``block`` steps to amortise
call overhead.
"""

from __future__ import annotations

import numpy as np

from sim_world.threads import over_worlds

STREAMS = ("scenario", "process", "lidar", "sensing", "navigator")


def world_generators(seed: int) -> dict[str, np.random.Generator]:
    """The named generators of one world, all derived from its seed."""
    children = np.random.SeedSequence(seed).spawn(len(STREAMS))
    return {name: np.random.Generator(np.random.PCG64(c)) for name, c in zip(STREAMS, children)}


def fill_normal(generators: list[np.random.Generator], rows: np.ndarray, worlds) -> None:
    """``generators[w].standard_normal(out=rows[w])`` for each of ``worlds``, in order per world,
    the worlds split over the cores (``threads.over_worlds``: numpy releases the GIL while a
    Generator fills an array, and each world's stream is its own)."""

    def fill(chunk) -> None:
        for w in chunk:
            generators[w].standard_normal(out=rows[w])

    over_worlds(fill, list(worlds))


class BlockNormal:
    """Standard normal draws of shape ``(n_worlds, *shape)`` per step, one stream per world."""

    def __init__(
        self, generators: list[np.random.Generator], shape: tuple[int, ...], block: int = 64
    ) -> None:
        self._gens = generators
        self._block = block
        self._buf = np.empty((len(generators), block, *shape))  # (n_worlds, block, *shape)
        self._next = block

    def reseed(self, world: int, generator: np.random.Generator) -> None:
        """Give ``world`` a new stream from this step on: the rest of the current block is
        drawn from it now, so its draws are the new stream's in order, as for a fresh world."""
        self._gens[world] = generator
        if self._next < self._block:
            generator.standard_normal(out=self._buf[world, self._next :])

    def draw(self) -> np.ndarray:
        """Next step's draws, ``(n_worlds, *shape)`` (a view into the block)."""
        if self._next == self._block:
            # each world's block of steps in order, as its Generator draws them
            fill_normal(self._gens, self._buf, range(len(self._gens)))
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


class NormalPool:
    """Per-world pools of standard normal draws consumed a variable number at a time.

    The lidar adds noise to returns only, so how many draws a world uses per step depends
    on what it sees; each world consumes its own pool in order, which keeps every world's
    noise a function of its own seed and history alone. ``buffer`` (W, size) and
    ``cursor`` (W,) are handed to the numba kernel, which advances ``cursor``.
    """

    def __init__(self, generators: list[np.random.Generator], size: int = 8192) -> None:
        self._gens = generators
        self.buffer = np.empty((len(generators), size))  # (W, size)
        self.cursor = np.full(len(generators), size, dtype=np.int64)  # (W,) next unused draw

    def reseed(self, world: int, generator: np.random.Generator) -> None:
        """Give ``world`` a new stream; its pool is refilled from it at the next ``reserve``."""
        self._gens[world] = generator
        self.cursor[world] = self.buffer.shape[1]

    def reserve(self, n: int) -> None:
        """Make sure every world has at least ``n`` unused draws (refilling the whole pool)."""
        size = self.buffer.shape[1]
        if n > size:
            raise ValueError(f"cannot reserve {n} draws from a pool of {size}")
        low = np.flatnonzero(size - self.cursor < n)
        fill_normal(self._gens, self.buffer, low)
        self.cursor[low] = 0
