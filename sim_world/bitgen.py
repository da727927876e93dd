"""numpy Generators drawn from inside jitted code, draw for draw as numpy draws them.

A numba kernel cannot hold a list of Generators, and handing it one Generator at a time
costs ~13 us of unboxing per call (more than the work). Instead a kernel gets each world's
``BitGenerator`` as two addresses, its C ``next_double`` and its state, and calls it through
an intrinsic; ``uniform`` then computes ``low + (high - low) * next_double()``, numpy's own
``random_uniform``, so the stream advances and reads exactly as ``Generator.uniform`` would.
The addresses are arguments, not globals, so the kernels stay cacheable.
"""

from __future__ import annotations

import ctypes

import numba
import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from sim_world.jit_cache import drop_stale_caches

drop_stale_caches(__file__)


def addresses(generators: list[np.random.Generator]) -> np.ndarray:
    """(n, 2) uint64: each generator's ``next_double`` function and state addresses."""
    out = np.empty((len(generators), 2), dtype=np.uint64)
    for k, g in enumerate(generators):
        bits = g.bit_generator.ctypes
        out[k] = ctypes.cast(bits.next_double, ctypes.c_void_p).value, bits.state_address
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


@numba.njit(cache=True, inline="always")
def uniform(bitgen, low, high):  # pragma: no cover - jit
    """``Generator.uniform(low, high)`` of the generator whose ``addresses`` row is ``bitgen``."""
    return low + (high - low) * _next_double(bitgen[0], bitgen[1])
