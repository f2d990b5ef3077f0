"""Keep numba's on-disk caches of the kernels consistent with their sources.

numba keys a cached function on the file that defines it, not on the functions it calls in other
files: after an edit of ``huxley.py``, the cached ``kernels.step_any`` (or the native dispatcher in
:mod:`musclesim.sim.native`) would keep running the old Huxley code. :func:`drop_stale` keeps a
digest of every kernel source (:data:`KERNEL_MODULES`) beside a cache folder and deletes the
folder's cache entries of the named modules when the digest changes. :func:`cache_dir` finds the
folder the way numba does (``NUMBA_CACHE_DIR`` when set). (Best effort: a read-only install simply
keeps its cache.)

Nothing of this runs at import. The kernels' own cache, and that of every other module with cached
functions that call the kernels (the native dispatcher, the wrist model's ``_run``; each names
itself with :func:`maintain_beside` when imported, which only records it), is maintained when numba
is first about to compile or load a function from its cache: numba takes its compiler lock before
either, and :func:`install` (called by :mod:`musclesim.muscles`) registers a listener of that event
that runs what is pending (:func:`run_pending`) and is a list check afterwards. Compiles inside
:func:`in_memory` (functions numba keeps in memory only, such as the engine plugins' callbacks that
``import musclesim`` registers) leave the maintenance pending: they read and write no cache.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import pickle
import threading
from pathlib import Path
from typing import Any, Callable, Iterable

from numba.core import event

__all__ = ["KERNEL_MODULES", "kernel_digest", "cache_dir", "drop_stale", "drop_stale_kernels", "drop_stale_beside",
           "maintain_beside", "run_pending", "in_memory", "install",
           "heal_damaged_entries"]

#: every module of musclesim.muscles with numba kernels, callers and callees alike (and memops's intrinsics)
KERNEL_MODULES = ("jit", "layout", "memops", "elements", "activation", "hill", "huxley_transport", "huxley",
                  "huxley_thesis", "huxley_dm", "kernels", "srs", "entry")

_HERE = Path(__file__).resolve().parent


def kernel_digest(extra: Iterable[str | Path] = ()) -> str:
    """SHA-256 (20 hex digits) of the kernel sources, in :data:`KERNEL_MODULES` order, then of the
    files ``extra`` (other sources a cached function compiles in, e.g. constants it reads)."""
    h = hashlib.sha256()
    for name in KERNEL_MODULES:
        h.update(name.encode() + b"\0")
        h.update((_HERE / f"{name}.py").read_bytes())
    for path in extra:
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


def drop_stale(cache: Path, modules: Iterable[str], stamp: str, extra: Iterable[str | Path] = ()) -> bool:
    """Delete ``cache/<module>.*.nbi|nbc`` for each of ``modules`` unless ``cache/<stamp>`` holds the
    current :func:`kernel_digest` (with ``extra``), then write it there. Returns whether anything was dropped."""
    digest = kernel_digest(tuple(extra))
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


def drop_stale_beside(source: str | Path, extra: Iterable[str | Path] = ()) -> bool:
    """:func:`drop_stale` for one module outside :data:`KERNEL_MODULES` (its file ``source``, e.g. a
    module's ``__file__``) whose cached functions call the kernels: its entries go when a kernel
    source (or one of ``extra``) changes (stamp ``<module>.kernels-digest`` in its cache folder)."""
    stem = Path(source).stem
    return drop_stale(cache_dir(source), (stem,), f"{stem}.kernels-digest", extra)


#: maintenance still to run: the kernels' own cache first, then every module named by maintain_beside
_PENDING: list[tuple[Callable[..., bool], tuple[Any, ...]]] = [(drop_stale_kernels, ())]
_PENDING_LOCK = threading.Lock()


def maintain_beside(source: str | Path, extra: Iterable[str | Path] = ()) -> None:
    """Record that the module of file ``source`` has cached functions that call the kernels (and compile
    in ``extra``): :func:`drop_stale_beside` runs for it before numba next compiles or loads anything.
    Touches no file."""
    with _PENDING_LOCK:
        _PENDING.append((drop_stale_beside, (str(source), tuple(str(p) for p in extra))))


def run_pending() -> int:
    """Run the recorded maintenance now (idempotent: each entry once); returns how many ran."""
    with _PENDING_LOCK:  # held throughout: another thread about to load a function waits for the drop
        todo = list(_PENDING)
        _PENDING.clear()
        for fn, args in todo:
            fn(*args)
    return len(todo)


_LOCAL = threading.local()


@contextlib.contextmanager
def in_memory():
    """A block whose numba compiles are not cached (``cache=False``): the maintenance stays pending
    for the next compile or load that touches the cache, so the block writes no file."""
    depth = getattr(_LOCAL, "depth", 0)
    _LOCAL.depth = depth + 1
    try:
        yield
    finally:
        _LOCAL.depth = depth


class _BeforeCompile(event.Listener):
    """numba's ``numba:compiler_lock`` starts before every compilation and every cache load."""

    def on_start(self, ev: event.Event) -> None:
        if not getattr(_LOCAL, "depth", 0):
            run_pending()  # an uncontended lock and an empty list once done

    def on_end(self, ev: event.Event) -> None:
        pass


_installed = False


def install() -> None:
    """Register the listener that runs :func:`run_pending` before numba compiles or loads a function
    (idempotent; an in-memory registration: no file is read or written)."""
    global _installed
    if not _installed:
        # numba takes its compiler lock once more, when its CPU target is first set up (by the first
        # njit decoration, at import): do that first, so the listener hears compiles and loads only
        from numba.core.registry import cpu_target

        cpu_target.target_context  # noqa: B018 -- the set-up is the point
        event.register("numba:compiler_lock", _BeforeCompile())
        _installed = True


#: what reading a truncated or corrupt pickle raises
_DAMAGED = (OSError, EOFError, ValueError, TypeError, AttributeError, ImportError, IndexError, pickle.UnpicklingError)


def _drop_damaged(path: str, exc: BaseException) -> None:
    """Remove a damaged cache file (best effort) and say so once per file."""
    import warnings

    try:
        os.unlink(path)
    except OSError:
        pass
    warnings.warn(f"musclesim: numba's cache file {path} was damaged ({type(exc).__name__}: {exc}); it was removed "
                  f"and the kernel is compiled again (about a minute, once)", RuntimeWarning, stacklevel=2)


def heal_damaged_entries() -> None:
    """A truncated or corrupt cache file (a full disk or a crash during the first compile) made every
    later command fail with numba's ``UnpicklingError`` until it was deleted by hand. Here numba's
    cache reader treats such a file as a miss instead: the file is removed with one warning, the
    kernel compiles again and the cache is rewritten. (Wraps ``IndexDataCacheFile._load_index`` /
    ``_load_data``, numba's own readers; once per process.)"""
    from numba.core import caching

    cls = caching.IndexDataCacheFile
    if getattr(cls, "_musclesim_heals", False):
        return
    load_index, load_data = cls._load_index, cls._load_data

    def _load_index(self):
        try:
            return load_index(self)
        except _DAMAGED as exc:
            if isinstance(exc, FileNotFoundError):
                return {}
            _drop_damaged(self._index_path, exc)
            return {}

    def _load_data(self, name):
        try:
            return load_data(self, name)
        except FileNotFoundError:
            raise
        except _DAMAGED as exc:
            _drop_damaged(self._data_path(name), exc)
            raise FileNotFoundError(self._data_path(name)) from None  # load() takes an OSError as a miss

    cls._load_index, cls._load_data = _load_index, _load_data
    cls._musclesim_heals = True
