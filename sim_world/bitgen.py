"""numpy Generators drawn from inside jitted code, draw for draw as numpy draws them.

A numba kernel cannot hold a list of Generators, and handing it one Generator at a time
costs ~13 us of unboxing per call (more than the work). Instead a kernel gets each world's
``BitGenerator`` as two addresses, its C ``next_double`` and its state, and calls it through
an intrinsic; ``uniform`` then computes ``low + (high - low) * next_double()``, numpy's own
``random_uniform``, so the stream advances and reads exactly as ``Generator.uniform`` would, and
``standard_normal`` is numpy's ziggurat (``random_standard_normal``, with its tables as numba
carries them), so it reads what ``Generator.standard_normal`` would. ``fill_normal`` fills
whole worlds' noise blocks this way, the worlds over numba's threads. The addresses are
arguments, not globals, so the kernels stay cacheable.
"""

from __future__ import annotations

import ctypes
import math

import numba
import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic
from numba.np.random._constants import (
    fi_double,
    ki_double,
    wi_double,
    ziggurat_nor_inv_r,
    ziggurat_nor_r,
)

from sim_world.jit_cache import drop_stale_caches

drop_stale_caches(__file__)


class Streams:
    """Per-world generators with their ``addresses`` (``bits`` (W, 3)) for the kernels, kept
    together: the addresses point into these very generators, so a copy or pickle takes its
    own, and a reseed changes both."""

    def __init__(self, generators: list[np.random.Generator]) -> None:
        self.generators = list(generators)  # (W,)
        self.bits = addresses(self.generators)  # (W, 3)

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        del state["bits"]
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self.bits = addresses(self.generators)

    def reseed(self, world: int, generator: np.random.Generator) -> None:
        """Give ``world`` a new stream: its next draw is the new stream's first."""
        self.generators[world] = generator
        self.bits[world] = addresses([generator])[0]


def addresses(generators: list[np.random.Generator]) -> np.ndarray:
    """(n, 3) uint64: each generator's ``next_double`` function, state and ``next_uint64``
    function addresses."""
    out = np.empty((len(generators), 3), dtype=np.uint64)
    for k, g in enumerate(generators):
        bits = g.bit_generator.ctypes
        out[k] = (
            ctypes.cast(bits.next_double, ctypes.c_void_p).value,
            bits.state_address,
            ctypes.cast(bits.next_uint64, ctypes.c_void_p).value,
        )
    return out


@intrinsic
def _next_double(typingctx, fn_addr, state_addr):  # pragma: no cover - jit
    """Call the C ``double next_double(void *state)`` at ``fn_addr`` on ``state_addr``."""
    sig = types.float64(types.uint64, types.uint64)

    def codegen(context, builder, signature, args):
        void_p = ir.IntType(8).as_pointer()
        fn_type = ir.FunctionType(ir.DoubleType(), [void_p])
        fn = builder.inttoptr(args[0], fn_type.as_pointer())
        return builder.call(fn, [builder.inttoptr(args[1], void_p)])

    return sig, codegen


@intrinsic
def _next_uint64(typingctx, fn_addr, state_addr):  # pragma: no cover - jit
    """Call the C ``uint64_t next_uint64(void *state)`` at ``fn_addr`` on ``state_addr``."""
    sig = types.uint64(types.uint64, types.uint64)

    def codegen(context, builder, signature, args):
        void_p = ir.IntType(8).as_pointer()
        fn_type = ir.FunctionType(ir.IntType(64), [void_p])
        fn = builder.inttoptr(args[0], fn_type.as_pointer())
        return builder.call(fn, [builder.inttoptr(args[1], void_p)])

    return sig, codegen


@numba.njit(cache=True, inline="always")
def uniform(bitgen, low, high):  # pragma: no cover - jit
    """``Generator.uniform(low, high)`` of the generator whose ``addresses`` row is ``bitgen``."""
    return low + (high - low) * _next_double(bitgen[0], bitgen[1])


@numba.njit(cache=True, inline="always")
def standard_normal(fn_double, state, fn_uint64):  # pragma: no cover - jit
    """``Generator.standard_normal()`` of the generator whose ``addresses`` row is
    (``fn_double``, ``state``, ``fn_uint64``): numpy's ziggurat step for step (a 52-bit
    magnitude, a sign bit and a layer index from one ``next_uint64``; the rare wedge and tail
    cases from ``next_double``), so the same draws, in the same order, from the same stream.
    The addresses come as scalars: a row of the array per draw would cost a reference count."""
    while True:
        r = _next_uint64(fn_uint64, state)
        idx = np.intp(r & np.uint64(0xFF))
        magnitude = (r >> np.uint64(9)) & np.uint64(0x000FFFFFFFFFFFFF)  # 52 bits
        # converted through int64, exact for 52 bits as numpy's unsigned conversion, and one
        # instruction where the unsigned one is a dozen
        x = np.int64(magnitude) * wi_double[idx]
        if (r >> np.uint64(8)) & np.uint64(1):
            x = -x
        if magnitude < ki_double[idx]:
            return x
        if idx == 0:
            while True:  # the tail beyond r, 1 - U so that log never sees 0
                xx = -ziggurat_nor_inv_r * math.log1p(-_next_double(fn_double, state))
                yy = -math.log1p(-_next_double(fn_double, state))
                if yy + yy > xx * xx:
                    tail = ziggurat_nor_r + xx
                    return -tail if (magnitude >> np.uint64(8)) & np.uint64(1) else tail
        elif (fi_double[idx - 1] - fi_double[idx]) * _next_double(fn_double, state) + fi_double[
            idx
        ] < math.exp(-0.5 * x * x):
            return x


@numba.njit(parallel=True, cache=True)
def _fill_rows(bitgens, rows, worlds):  # pragma: no cover - jit
    for k in numba.prange(worlds.size):
        w = worlds[k]
        fn_double, state, fn_uint64 = bitgens[w, 0], bitgens[w, 1], bitgens[w, 2]
        for j in range(rows.shape[1]):
            rows[w, j] = standard_normal(fn_double, state, fn_uint64)


def fill_normal(bitgens: np.ndarray, rows: np.ndarray, worlds: np.ndarray) -> None:
    """``generator[w].standard_normal(out=rows[w])`` for each of ``worlds`` (int indices), each
    world's draws in order from its own stream, the worlds over numba's threads. ``bitgens``
    (W, 3) from ``addresses``; ``rows`` (W, ...) C-contiguous float64, filled in place."""
    if not rows.flags.c_contiguous or rows.dtype != np.float64:
        raise ValueError("rows must be a C-contiguous float64 array")
    _fill_rows(bitgens, rows.reshape(rows.shape[0], -1), np.asarray(worlds, dtype=np.int64))
