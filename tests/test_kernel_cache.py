"""numba's cache is keyed on the defining file only; musclesim.muscles.jitcache drops the cached
kernels (and the native dispatcher's) whenever any kernel source changes."""

from __future__ import annotations

import shutil
from pathlib import Path

from musclesim.muscles import jitcache


def _fake_package(tmp_path: Path) -> Path:
    here = Path(jitcache.__file__).resolve().parent
    pkg = tmp_path / "muscles"
    pkg.mkdir()
    for name in jitcache.KERNEL_MODULES:
        shutil.copy(here / f"{name}.py", pkg / f"{name}.py")
    return pkg


def test_every_kernel_file_exists_and_counts():
    here = Path(jitcache.__file__).resolve().parent
    assert all((here / f"{m}.py").is_file() for m in jitcache.KERNEL_MODULES)
    # every module of musclesim.muscles that defines numba kernels is in the digest
    jitted = {p.stem for p in here.glob("*.py") if "@njit" in p.read_text(encoding="utf-8")}
    assert jitted <= set(jitcache.KERNEL_MODULES)


def test_a_callee_edit_drops_the_callers_cache(tmp_path, monkeypatch):
    pkg = _fake_package(tmp_path)
    monkeypatch.setattr(jitcache, "_HERE", pkg)
    cache = tmp_path / "cache"
    cache.mkdir()
    planted = [cache / "kernels.step_any-10.py311.nbi", cache / "huxley.huxley_step-5.py311.1.nbc",
               cache / "native._handle-3.py311.1.nbc"]
    keep = cache / "other.f-1.py311.nbi"
    for f in planted + [keep]:
        f.write_bytes(b"x")
    assert jitcache.drop_stale(cache, ("kernels", "huxley"), "stamp")      # no stamp yet: dropped
    assert not planted[0].exists() and not planted[1].exists()
    assert planted[2].exists() and keep.exists()                           # not named: kept
    planted[0].write_bytes(b"x")
    assert not jitcache.drop_stale(cache, ("kernels", "huxley"), "stamp")  # same sources: kept
    assert planted[0].exists()
    with open(pkg / "elements.py", "a", encoding="utf-8") as fh:            # edit a callee only
        fh.write("\n# edited\n")
    assert jitcache.drop_stale(cache, ("kernels", "huxley"), "stamp")
    assert not planted[0].exists()
