"""The batched fast path of ``find_intervals`` + ``virtual_cylinders``: ``kernel.robot_cylinders``
compiled by numba and run over every robot of a batch in parallel.

``test_avoidance_fast.py`` checks it against the numpy reference on random and degenerate
scans. ``StreamAvoidance`` uses this path by default.
"""

from __future__ import annotations

import numba

from formation_control.avoidance.kernel import LoopCylinders, robot_cylinders
from sim_world.jit_cache import drop_stale_caches

drop_stale_caches(__file__)

_robot = numba.njit(cache=True)(robot_cylinders)


@numba.njit(parallel=True, cache=True)
def _kernel(
    ranges,
    near,
    order,
    cs,
    sn,
    i0,
    detect,
    gap,
    lsq,
    default_r,
    max_r,
    valid,
    start,
    end,
    centre,
    radius,
    rays,
    fitted,
):  # pragma: no cover - jit
    n_w, n_f, _ = ranges.shape
    for a in numba.prange(n_w * n_f):
        w, f = a // n_f, a % n_f
        _robot(
            ranges[w, f],
            near[w, f],
            order,
            cs,
            sn,
            i0,
            detect,
            gap,
            lsq,
            default_r,
            max_r,
            valid[w, f],
            start[w, f],
            end[w, f],
            centre[w, f],
            radius[w, f],
            rays[w, f],
            fitted[w, f],
        )


class FastCylinders(LoopCylinders):
    """``LoopCylinders`` with the robots' loop compiled and parallel."""

    _run = staticmethod(_kernel)
