"""One pool of threads per process for numpy work that releases the GIL (each world's
Generator filling its noise block), so that a batch of worlds uses every core with numpy's own
results, bit for bit, whatever thread computes them. numpy only."""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor

THREADS = os.cpu_count() or 1
THREADED_MIN_WORLDS = 64  # below this, a thread hand-off costs more than the work
_POOL: ThreadPoolExecutor | None = None


def _pool() -> ThreadPoolExecutor:
    global _POOL
    if _POOL is None:
        _POOL = ThreadPoolExecutor(max_workers=THREADS, thread_name_prefix="sim_world")
    return _POOL


def _forget_pool() -> None:
    """A forked child has none of the parent's threads: it starts its own pool."""
    global _POOL
    _POOL = None


os.register_at_fork(after_in_child=_forget_pool)


def over_worlds(work: Callable[[Sequence[int]], None], worlds: Sequence[int]) -> None:
    """``work(chunk)`` for the worlds split into one run of consecutive entries per thread (in
    this thread alone below ``THREADED_MIN_WORLDS``); returns when every chunk is done."""
    n = len(worlds)
    if n < THREADED_MIN_WORLDS or THREADS == 1:
        work(worlds)
        return
    list(
        _pool().map(
            work, [worlds[k * n // THREADS : (k + 1) * n // THREADS] for k in range(THREADS)]
        )
    )
