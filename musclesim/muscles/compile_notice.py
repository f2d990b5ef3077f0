"""One line on stderr before musclesim's numba kernels are compiled for the first time.

numba compiles a kernel at its first call and then caches the machine code on disk, so only the
first run on a machine (or after an upgrade or a kernel edit) pays it: about a minute in one process
on an idle machine, more under load (``musclesim run`` compiles in the main process before any
worker forks: :mod:`musclesim.sim.warm`). Without a word, that first run looks hung (its progress
bar sits at 0 %). numba announces every compilation that misses its disk cache as
a ``numba:compile`` event (cache hits raise none); :func:`install` registers a listener that prints
the notice at the first such event for a musclesim function and then removes itself.
"""

from __future__ import annotations

import sys

from numba.core import event

__all__ = ["install", "MESSAGE"]

MESSAGE = "musclesim: compiling the numba kernels (first run only, 1-2 minutes; cached for later runs)..."


class _Notice(event.Listener):
    def __init__(self) -> None:
        self.shown = False

    def on_start(self, ev: event.Event) -> None:
        if self.shown:
            return
        dispatcher = (ev.data or {}).get("dispatcher")
        module = getattr(getattr(dispatcher, "py_func", None), "__module__", "") or ""
        if not module.startswith("musclesim."):
            return
        self.shown = True
        try:  # tqdm.write keeps an active progress bar intact; plain stderr otherwise
            from tqdm import tqdm
            tqdm.write(MESSAGE, file=sys.stderr)
        except ImportError:  # pragma: no cover - tqdm is a dependency
            print(MESSAGE, file=sys.stderr, flush=True)

    def on_end(self, ev: event.Event) -> None:
        pass


_listener = _Notice()
_installed = False


def install() -> None:
    """Register the listener (idempotent). Called once by :mod:`musclesim.muscles`."""
    global _installed
    if not _installed:
        event.register("numba:compile", _listener)
        _installed = True
