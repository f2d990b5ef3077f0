"""numba's cache is keyed on the defining file only; musclesim.muscles.jitcache drops the cached
kernels (and the native dispatcher's) whenever any kernel source changes."""

from __future__ import annotations

import re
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
    jitted = {p.stem for p in here.glob("*.py")
              if any(d in p.read_text(encoding="utf-8") for d in ("@njit", "@kernel"))}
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


def _jit_modules() -> list[str]:
    """Every module of musclesim whose source defines numba functions."""
    root = Path(jitcache.__file__).resolve().parents[1]
    found = []
    for p in sorted(root.rglob("*.py")):
        if re.search(r"^\s*@(njit|jit|cfunc|kernel)\b|[^_.\w]cfunc\(", p.read_text(encoding="utf-8"), re.M):
            found.append(".".join(("musclesim",) + p.relative_to(root).with_suffix("").parts))
    return found


def test_every_numba_function_is_disk_cached():
    """A jitted function without ``cache=True`` is compiled again by every process (the wrist model's
    ``_run`` was, on every ``musclesim run wrist``). Every numba dispatcher defined in musclesim has a
    disk cache; every module outside musclesim.muscles with one drops it when the kernels change."""
    import importlib

    from numba.core.caching import NullCache
    from numba.core.registry import CPUDispatcher

    mods = _jit_modules()
    assert "musclesim.wrist.model" in mods and "musclesim.sim.native" in mods
    n = 0
    for name in mods:
        mod = importlib.import_module(name)
        n_mod = 0
        for attr, obj in vars(mod).items():
            if isinstance(obj, CPUDispatcher) and obj.py_func.__module__ == name:
                assert not isinstance(obj._cache, NullCache), f"{name}.{attr}: @njit without cache=True"
                n_mod += 1
        n += n_mod
        # (the engine plugins' callbacks, musclesim.sim.plugin_native, are compiled in memory at import)
        if n_mod and not name.startswith("musclesim.muscles."):
            assert "maintain_beside(__file__" in Path(mod.__file__).read_text(encoding="utf-8"), name
    assert n > 50


def test_cache_dir_is_numbas(tmp_path, monkeypatch):
    """jitcache drops entries where numba keeps them: beside the source, or under NUMBA_CACHE_DIR."""
    from numba import config
    from numba.core import caching

    src = Path(jitcache.__file__).resolve().parent / "kernels.py"
    monkeypatch.setattr(config, "CACHE_DIR", "")
    assert jitcache.cache_dir(src) == src.parent / "__pycache__"
    monkeypatch.setattr(config, "CACHE_DIR", str(tmp_path))
    cls = getattr(caching, "UserProvidedCacheLocator", None) or caching._UserProvidedCacheLocator  # older numba
    locator = cls.from_function(_fake_package, str(src))
    assert jitcache.cache_dir(src) == Path(locator.get_cache_path())
    assert jitcache.cache_dir(src).parent == tmp_path
