"""The kernel cache's housekeeping: the folder in use is marked, stale folders of other sources go."""

import os
import time

from ivdc_bench import _jit


def _folder(root, name, age_days, now):
    path = root / name
    (path / "x").mkdir(parents=True)
    (path / "x" / "loop.advance-1.py311.nbi").write_bytes(b"index")
    t = now - age_days * 86400.0
    os.utime(path, (t, t))
    return path


def test_stale_kernel_caches_of_other_sources_are_deleted_and_the_current_one_is_kept(tmp_path):
    now = time.time()
    current = _folder(tmp_path, "numba-0123456789abcdef", 400, now)   # old, but it is the one in use
    recent = _folder(tmp_path, "numba-1111111111111111", 3, now)
    stale = _folder(tmp_path, "numba-2222222222222222", 31, now)
    other = _folder(tmp_path, "templates", 400, now)                   # not a kernel cache
    odd = _folder(tmp_path, "numba-not-a-hash", 400, now)
    deleted = _jit.tidy_kernel_caches(current, now)
    assert deleted == [stale]
    assert not stale.exists()
    assert current.is_dir() and recent.is_dir() and other.is_dir() and odd.is_dir()
    assert abs(current.stat().st_mtime - now) < 1.0          # marked as used now
    assert _jit.tidy_kernel_caches(current, now) == []


def test_a_missing_cache_root_is_no_error(tmp_path):
    assert _jit.tidy_kernel_caches(tmp_path / "none" / "numba-0123456789abcdef") == []
