"""Keep numba's on-disk caches of the kernels consistent with their sources.

numba keys a cached function on the file that defines it, not on the functions it calls in other
files: after an edit of ``huxley.py``, the cached ``kernels.step_any`` (or the native dispatcher in
:mod:`musclesim.sim.native`) would keep running the old Huxley code. :func:`drop_stale` keeps a
digest of every kernel source (:data:`KERNEL_MODULES`) beside a cache folder and deletes the
folder's cache entries of the named modules when the digest changes. The package
``musclesim.muscles`` calls it on import, before any kernel can be compiled or loaded; every other
module with cached functions that call the kernels (the native dispatcher, the wrist model's
``_run``) calls :func:`drop_stale_beside` for its own cache. :func:`cache_dir` finds the folder the
way numba does (``NUMBA_CACHE_DIR`` when set). (Best effort: a read-only install simply keeps its
cache.)
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path
from typing import Iterable

__all__ = ["KERNEL_MODULES", "kernel_digest", "cache_dir", "drop_stale", "drop_stale_beside"]

#: every module of musclesim.muscles with numba kernels, callers and callees alike
KERNEL_MODULES = ("jit", "layout", "elements", "activation", "hill", "huxley_transport", "huxley", "huxley_thesis",
                  "huxley_dm", "kernels", "srs")

_HERE = Path(__file__).resolve().parent


def kernel_digest(also: Iterable[str | Path] = ()) -> str:
    """SHA-256 (20 hex digits) of the kernel sources, in :data:`KERNEL_MODULES` order, then of the
    files ``also``."""
    h = hashlib.sha256()
    for name in KERNEL_MODULES:
        h.update(name.encode() + b"\0")
        h.update((_HERE / f"{name}.py").read_bytes())
    for path in also:
        h.update(Path(path).name.encode() + b"\0")
        h.update(Path(path).read_bytes())
    return h.hexdigest()[:20]


def cache_dir(source: str | Path) -> Path:
    """The folder numba keeps the cached functions of the file ``source`` in: under
    ``NUMBA_CACHE_DIR`` (numba's own sub-folder name for the file's folder) when that is set, else
    ``__pycache__`` beside the file. (numba's last resort, a user-wide folder when ``__pycache__`` is
    not writable, is not followed: nothing could be dropped there from a read-only tree's sources.)"""
    from numba import config
    from numba.core import caching

    source = os.path.abspath(source)
    if config.CACHE_DIR:
        try:
            sub = caching._CacheLocator.get_suitable_cache_subpath(source)
        except AttributeError:  # pragma: no cover - a numba without it: its name for the folder
            folder = os.path.dirname(source)
            sub = f"{os.path.basename(folder)}_{hashlib.sha1(folder.encode()).hexdigest()}"
        return Path(config.CACHE_DIR) / sub
    return Path(source).parent / "__pycache__"


def drop_stale(cache: Path, modules: Iterable[str], stamp: str, also: Iterable[str | Path] = ()) -> bool:
    """Delete ``cache/<module>.*.nbi|nbc`` for each of ``modules`` unless ``cache/<stamp>`` holds the
    current :func:`kernel_digest` (of the kernels and the files ``also``), then write it there.
    Returns whether anything was dropped."""
    digest = kernel_digest(also)
    path = Path(cache) / stamp
    try:
        if path.read_text() == digest:
            return False
    except OSError:
        pass
    try:
        Path(cache).mkdir(parents=True, exist_ok=True)
        for module in modules:
            for f in Path(cache).glob(f"{module}.*.nb[ic]"):
                f.unlink()
        path.write_text(digest)
    except OSError:
        pass
    return True


def drop_stale_kernels() -> bool:
    """:func:`drop_stale` for the kernel modules' own cache (``musclesim/muscles/__pycache__``)."""
    return drop_stale(cache_dir(_HERE / "kernels.py"), KERNEL_MODULES, "kernels.sources-digest")


def drop_stale_beside(source: str | Path, also: Iterable[str | Path] = ()) -> bool:
    """:func:`drop_stale` for one module outside :data:`KERNEL_MODULES` (its file ``source``, e.g. a
    module's ``__file__``) whose cached functions call the kernels (or code in the files ``also``,
    e.g. the intrinsics of :mod:`musclesim.sim.cptr`): its entries go when one of those sources
    changes (stamp ``<module>.kernels-digest`` in its cache folder)."""
    stem = Path(source).stem
    return drop_stale(cache_dir(source), (stem,), f"{stem}.kernels-digest", also)
