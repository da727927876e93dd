"""A module's numba cache files go when a file beside it changed after they were written, and
stay otherwise (numba itself looks at the module's own timestamp only)."""

from __future__ import annotations

import os

from sim_world.jit_cache import drop_stale_caches


def _package(tmp_path):
    (tmp_path / "__pycache__").mkdir()
    fast, kernel = tmp_path / "fast.py", tmp_path / "kernel.py"
    fast.write_text("")
    kernel.write_text("")
    caches = [
        tmp_path / "__pycache__" / "fast._kernel-17.py311.nbi",
        tmp_path / "__pycache__" / "fast._kernel-17.py311.1.nbc",
    ]
    other = tmp_path / "__pycache__" / "kernel.robot-3.py311.nbi"  # another module's: kept
    for f in [*caches, other]:
        f.write_text("")
    for f in (fast, kernel):
        os.utime(f, (1_000, 1_000))
    for f in [*caches, other]:
        os.utime(f, (2_000, 2_000))
    return fast, kernel, caches, other


def test_caches_older_than_a_changed_sibling_are_dropped(tmp_path):
    fast, kernel, caches, other = _package(tmp_path)
    os.utime(kernel, (3_000, 3_000))  # edited after the kernel was cached
    drop_stale_caches(str(fast))
    assert not any(f.exists() for f in caches)
    assert other.exists()


def test_caches_newer_than_every_source_stay(tmp_path):
    fast, _, caches, other = _package(tmp_path)
    drop_stale_caches(str(fast))
    assert all(f.exists() for f in caches) and other.exists()


def test_a_module_without_caches_is_left_alone(tmp_path):
    (tmp_path / "lone.py").write_text("")
    drop_stale_caches(str(tmp_path / "lone.py"))  # no __pycache__ at all
    assert not (tmp_path / "__pycache__").exists()
