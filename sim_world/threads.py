"""Threads of the world's parallel kernels (numba ``parallel=True``).

numba starts one worker per core in every process. Two processes that each step worlds on the
same cores (two evaluations at once, Ray tasks of one CPU each) then run twice as many
workers as cores, and the workers wait on each other: on this 2-core machine two
evaluations side by side ran 3-5x slower each than with one thread each (docs/PERFORMANCE.md),
and a busy neighbour of any kind slows the default as much. A process that shares its cores
sets its own count here (``evaluate`` runs one thread unless told otherwise).
"""

from __future__ import annotations


def set_kernel_threads(n: int) -> int:
    """Use ``n`` threads (at least 1, at most the workers numba started with) in this thread's
    parallel kernels; returns the number set."""
    import numba

    n = max(1, min(int(n), numba.config.NUMBA_NUM_THREADS))
    numba.set_num_threads(n)
    return n
