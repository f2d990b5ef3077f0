"""One line on stderr before musclesim's numba kernels are compiled for the first time.

numba compiles a kernel at its first call and then caches the machine code on disk, so only the
first run on a machine (or after an upgrade or a kernel edit) pays it: about a minute in one process
on an idle machine, more under load (``musclesim run`` compiles in the main process before any
worker forks: :mod:`musclesim.sim.warm`). Without a word, that first run looks hung (its progress
bar sits at 0 %). numba announces every compilation that misses its disk cache as
a ``numba:compile`` event (cache hits raise none); :func:`install` registers a listener that prints
the notice at the first such event for a musclesim function. While the compiles go on, it says
how far they have come every :data:`EVERY` seconds (``musclesim: still compiling the numba kernels
(1/5 simulate (huxley)): transport (31 s so far, 12 functions)``), whoever triggered them: the
warm-up before the workers fork names its step with :func:`doing`, other callers (a scenario's
pre-flight check, a first ``Simulation.load``) get the bare line. ``MUSCLESIM_NO_PROGRESS=1``
silences the "still compiling" lines (:func:`say`).
"""

from __future__ import annotations

import contextlib
import os
import sys
import time

from numba.core import event

__all__ = ["install", "MESSAGE", "EVERY", "doing", "muted", "say", "musclesim_function"]

MESSAGE = "musclesim: compiling the numba kernels (first run only, about a minute; cached for later runs)..."


#: seconds between two "still compiling" lines
EVERY = 15.0


def say(text: str) -> None:
    """One progress line on stderr (through ``tqdm.write``, which keeps a progress bar intact);
    nothing when ``MUSCLESIM_NO_PROGRESS`` is set (and not ``0``)."""
    if os.environ.get("MUSCLESIM_NO_PROGRESS", "") not in ("", "0"):
        return
    _write(text)


def _write(text: str) -> None:
    try:  # tqdm.write keeps an active progress bar intact; plain stderr otherwise
        from tqdm import tqdm
        tqdm.write(text, file=sys.stderr)
    except ImportError:  # pragma: no cover - tqdm is a dependency
        print(text, file=sys.stderr, flush=True)


def musclesim_function(ev: event.Event):
    """The Python function of a ``numba:compile`` event when it is musclesim's, else None."""
    fn = getattr((ev.data or {}).get("dispatcher"), "py_func", None)
    return fn if (getattr(fn, "__module__", "") or "").startswith("musclesim.") else None


class _Notice(event.Listener):
    def __init__(self) -> None:
        self.shown = False
        self.what = ""   # what the compiles are for (doing()); "" when nobody said
        self.t0 = None   # start of the current run of compiles
        self.last = 0.0  # time of the last compile event
        self.said = 0.0  # time of the last line
        self.n = 0       # musclesim functions compiled in the current run of compiles
        self.muted = 0   # > 0 inside muted()

    def on_start(self, ev: event.Event) -> None:
        if self.muted:
            return
        fn = musclesim_function(ev)
        if fn is None:
            return
        now = time.perf_counter()
        if self.t0 is None or now - self.last > EVERY:  # a new run of compiles (none for a while)
            self.t0 = self.said = now
            self.n = 0
        self.last = now
        self.n += 1
        if not self.shown:
            self.shown = True
            _write(MESSAGE)
        elif now - self.said >= EVERY:
            self.said = now
            what = f" ({self.what})" if self.what else ""
            say(f"musclesim: still compiling the numba kernels{what}: {getattr(fn, '__qualname__', '?')} "
                f"({now - self.t0:.0f} s so far, {self.n} functions)")

    def on_end(self, ev: event.Event) -> None:
        pass


_listener = _Notice()
_installed = False


@contextlib.contextmanager
def doing(what: str):
    """A block whose compiles the "still compiling" lines name as ``what`` (e.g. ``1/5 simulate
    (huxley)``); its compiles count from its start."""
    before = _listener.what
    _listener.what = what
    _listener.t0 = _listener.said = _listener.last = time.perf_counter()
    _listener.n = 0
    try:
        yield
    finally:
        _listener.what = before


@contextlib.contextmanager
def muted():
    """A block whose compile events print nothing (:mod:`musclesim.sim.warm` refuses to compile in
    it and compiles in a child process, which prints the lines)."""
    _listener.muted += 1
    try:
        yield
    finally:
        _listener.muted -= 1


def install() -> None:
    """Register the listener (idempotent). Called once by :mod:`musclesim.muscles`."""
    global _installed
    if not _installed:
        event.register("numba:compile", _listener)
        _installed = True
