"""Stale numba caches: numba keys a cached kernel on its own file's timestamp only, so a kernel
that calls jitted code or reads constants from another file keeps its cached machine code when
that file changes (seen here: a changed ``avoidance/kernel.py`` left ``fast.py``'s batch kernel
running the old rules). Each module with cached kernels calls ``drop_stale_caches(__file__)``
before defining them: if any ``.py`` file of its package is newer than the module's cache files
(numba's default place, ``__pycache__`` beside the source), those files go and numba compiles
afresh. numpy only: no numba import here.
"""

from __future__ import annotations

from pathlib import Path


def drop_stale_caches(module_file: str) -> None:
    """Delete ``module_file``'s numba cache files (``__pycache__/<stem>.*.nbi|nbc``) when a
    ``.py`` file beside it has changed since the oldest of them was written."""
    source = Path(module_file)
    cache = source.parent / "__pycache__"
    files = [*cache.glob(f"{source.stem}.*.nbi"), *cache.glob(f"{source.stem}.*.nbc")]
    if not files:
        return
    try:
        written = min(f.stat().st_mtime for f in files)
    except FileNotFoundError:  # another process is dropping them
        return
    if max(p.stat().st_mtime for p in source.parent.glob("*.py")) > written:
        for f in files:
            f.unlink(missing_ok=True)
