"""The kernel cache's housekeeping: the folder in use is marked, stale folders of other sources go."""

import os
import time
from pathlib import Path

from ivdc_bench._kernels import cache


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
    deleted = cache.tidy_kernel_caches(current, now)
    assert deleted == [stale]
    assert not stale.exists()
    assert current.is_dir() and recent.is_dir() and other.is_dir() and odd.is_dir()
    assert abs(current.stat().st_mtime - now) < 1.0          # marked as used now
    assert cache.tidy_kernel_caches(current, now) == []


def test_a_missing_cache_root_is_no_error(tmp_path):
    assert cache.tidy_kernel_caches(tmp_path / "none" / "numba-0123456789abcdef") == []


_LOAD_A_KERNEL = (
    "import sys\n"
    "import ivdc_bench._kernels.jit as j\n"
    "{patch}"
    "from ivdc_bench.plant import tire\n"
    "p = tire.make_tire_params(4000.0, 20.0, 1.6, 1.3, -1.0, 15.0, 1.6, 0.0, -0.1, 1.0)\n"
    "fx, fy = tire.forces(0.01, 0.05, 4000.0, 1.0, p)\n"
    "print('no-jit' if j.NO_JIT else 'ok', round(float(fx), 6), round(float(fy), 6),\n"
    "      'numba.np.npyimpl' in sys.modules)\n"
)


def _run_kernel_process(tmp_path, patch=""):
    import subprocess
    import sys

    env = dict(os.environ, IVDC_CACHE_DIR=str(tmp_path))
    env.pop("NUMBA_CACHE_DIR", None)
    out = subprocess.run([sys.executable, "-c", _LOAD_A_KERNEL.format(patch=patch)], env=env,
                         capture_output=True, text=True, check=True)
    return out.stdout.split()


def test_a_cached_kernel_loads_without_numbas_compiler_registries(tmp_path):
    """A kernel loaded from the cache needs none of numba's lowering registries (0.4 s of a run's
    start), which numba's own cache load imports; the first process compiles and imports them."""
    first = _run_kernel_process(tmp_path)
    if first[0] == "no-jit":
        return
    assert first[3] == "True"                       # a compile loads the registries
    second = _run_kernel_process(tmp_path)
    assert second[:3] == first[:3]                  # the same forces from the cached code
    assert second[3] == "False"


def test_a_failed_light_load_falls_back_to_numbas_own(tmp_path):
    """Should the lighter load fail, numba's own load (registries first) is used: same forces."""
    first = _run_kernel_process(tmp_path)
    if first[0] == "no-jit":
        return
    patch = ("from numba.core import caching\n"
             "_orig, _calls = caching.FunctionCache._load_overload, []\n"
             "def _once(self, sig, ctx):\n"
             "    _calls.append(sig)\n"
             "    if len(_calls) == 1:\n"
             "        raise RuntimeError('simulated failure')\n"
             "    return _orig(self, sig, ctx)\n"
             "caching.FunctionCache._load_overload = _once\n")
    second = _run_kernel_process(tmp_path, patch)
    assert second[:3] == first[:3]
    assert second[3] == "True"                      # numba's own load refreshed its registries


def test_the_cache_is_keyed_on_every_kernel_module(tmp_path):
    """An edit of any kernel module (here the tire's, not the loop's) gives another cache folder;
    an untouched copy of the package the same one."""
    import shutil

    package = Path(cache.__file__).parents[1]
    copy = tmp_path / "ivdc_bench"
    shutil.copytree(package, copy, ignore=shutil.ignore_patterns("__pycache__"))
    assert cache.source_hash(copy) == cache.source_hash()
    tire = copy / "plant" / "tire.py"
    tire.write_text(tire.read_text() + "\n# an edit\n")
    assert cache.source_hash(copy) != cache.source_hash()
    assert all((package / rel).is_file() for rel in cache.KERNEL_MODULES)


def test_numba_cache_dir_wins(monkeypatch, tmp_path):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    cache.kernel_cache_folder.cache_clear()
    try:
        assert cache.kernel_cache_folder() is None           # numba's own variable decides
        monkeypatch.delenv("NUMBA_CACHE_DIR")
        monkeypatch.setenv("IVDC_CACHE_DIR", str(tmp_path / "bench"))
        cache.kernel_cache_folder.cache_clear()
        assert cache.kernel_cache_folder() == str(tmp_path / "bench" / f"numba-{cache.source_hash()}")
    finally:
        cache.kernel_cache_folder.cache_clear()
