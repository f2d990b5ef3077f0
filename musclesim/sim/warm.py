"""Load (on a cold cache: compile) the numba code a run needs in this process, once, before it forks.

numba compiles a kernel at its first call for the argument types of that call and caches it on
disk. A worker process forked after the kernels are loaded inherits them; one forked before loads
them itself, and on a cold cache (first run on a machine, after an upgrade or a kernel edit) every
worker *compiles* the same kernels at the same time as the others: on 2 cores, two workers and the
main process each paid the ~1 min compile concurrently. :func:`warm_up` makes one process do it,
and :class:`musclesim.executor.LocalExecutor` calls it before it forks its workers.

Only what the run needs is loaded. The entry points come in :data:`PATHS`:

* ``"simulate"``: :func:`musclesim.muscles.simulate` (the prescribed-length runs of Exp 1);
* ``"muscle"``: a muscle's initial state, outputs and step (:class:`~musclesim.muscles.model.Muscle`),
  and the force-length factor the analyses call from Python;
* ``"mujoco"``: a few steps of a :class:`~musclesim.sim.binding.Simulation` with the native MuJoCo
  callback and the recorder (:func:`~musclesim.sim.rollout.rollout`): the arms, the wrist, the
  environments.

A task function says which it calls with an attribute ``warm`` (a tuple of path names, e.g.
``execute.warm = ("simulate",)`` in :mod:`musclesim.experiments.base`); a task function without one
gets every path. The muscle kinds are those :func:`plan` named for this process's run (``musclesim
run`` names the kinds of the scenario's models), else every kind. Each (path, kind) is loaded once
per process. ``"simulate"`` and ``"muscle"`` compile that kind's kernels only (its own entry points,
``KindSpec.kernels``); the MuJoCo callback dispatches over the kinds at run time, so the first
``"mujoco"`` (path, kind) compiles every kind's step (the kernels compiled before are reused).
While a path compiles, a line on stderr says what and how far (``musclesim: compiling the numba
kernels 1/2: simulate (hill_simple): 17 functions in 5 s``, and every 15 s while it compiles,
which function it has reached: :mod:`musclesim.muscles.compile_notice`); a path found in the
cache prints nothing.
A kernel a task calls with other argument types is still compiled (and then cached) where it is
first called.

**On a cold cache the compile runs in a child process**, and this process then loads what it wrote.
Code that numba compiled in the process can differ in its last bits from the same code loaded from
its cache (fastmath reductions vectorised in another order; ``docs/coupling.md``, "numba's cache"):
a first ``run thesis`` on a machine gave 4 031 of 47 665 numbers that differed from every later
run's, the wrist fit's per-condition means by up to 50 %. :func:`warm_up` therefore first loads in
this process with compiling refused (a listener stops the first compilation of a musclesim
function); at a cache miss it runs the same :func:`warm_up` in ``python -c`` (environment
``MUSCLESIM_WARM_CHILD=1``: that one compiles in place, printing the progress lines) and loads again,
now from the cache. A cached run costs nothing more; a cold one ~2 s (the child's import). If the
child fails, the kernels are compiled here, as before, with a line saying so. The layers above
``sim`` pass their own warm-up functions as ``extra`` (``"module:function"``; an experiment names
them in its ``WARM``), which go through the same steps.
"""

from __future__ import annotations

import importlib
import os
import subprocess
import sys
import time
from typing import Iterable

import numpy as np
from numba.core import event

from musclesim.muscles import KINDS, compile_notice, create, simulate
from musclesim.muscles.kernels import force_length
from musclesim.muscles.compile_notice import musclesim_function, say

from .binding import Simulation
from .rollout import rollout

__all__ = ["warm_up", "plan", "paths_of", "WARM_MODEL", "PATHS"]

#: the (smallest) bundled model whose muscles the ``"mujoco"`` path simulates
WARM_MODEL = "arm_1dof_ball"

#: the groups of entry points :func:`warm_up` loads (module docstring)
PATHS = ("simulate", "muscle", "mujoco")

_done: set[tuple[str, str]] = set()
_kinds: tuple[str, ...] | None = None


def plan(kinds: Iterable[str] | None) -> None:
    """Name the muscle kinds this process's run uses (``None``: every kind): :func:`warm_up` loads
    only theirs. Unknown names are refused."""
    global _kinds
    if kinds is None:
        _kinds = None
        return
    kinds = tuple(dict.fromkeys(kinds))
    bad = [k for k in kinds if k not in KINDS]
    if bad:
        raise ValueError(f"unknown muscle kind(s) {', '.join(bad)}; known: {', '.join(KINDS)}")
    _kinds = kinds


def paths_of(fn: object) -> tuple[str, ...]:
    """The paths the task function ``fn`` declares (its ``warm`` attribute), else all of :data:`PATHS`."""
    got = getattr(fn, "warm", None)
    if got is None:
        return PATHS
    got = tuple(got)
    bad = [p for p in got if p not in PATHS]
    if bad:
        raise ValueError(f"{getattr(fn, '__qualname__', fn)}.warm: unknown path(s) {', '.join(bad)}; known: {', '.join(PATHS)}")
    return got


def _length(m) -> float:
    """An MTC length with the CE at its optimum (the tendon slack, or the rigid tendon, plus l_CE,opt)."""
    return float(m.min_l_mtc + m.params.l_ce_opt)


def _simulate(kind: str) -> None:
    m = create(kind)
    l0 = _length(m)
    t = np.array([0.0, 1e-4, 2e-4])
    simulate(m, t, np.full(3, l0), excitation=np.full(3, 0.1))


def _muscle(kind: str) -> None:
    m = create(kind)
    l0 = _length(m)
    s = m.initial_state(l0, 0.1)
    m.evaluate(s, l0)
    m.step(s, l0, 0.0, 0.1, 1e-4)
    m.step(s, l0, 0.0, 0.1, 1e-4, u_is_activation=True)
    force_length(m.p, float(m.params.l_ce_opt))  # the analyses call it from Python (exp1b_dynamic, stability_bound)


def _mujoco(kind: str) -> None:
    sim = Simulation.load(WARM_MODEL, kind=kind)
    try:
        rollout(sim, 4 * float(sim.model.opt.timestep), excitation=0.1, record=True)
    finally:
        sim.close()


_STEPS = {"simulate": _simulate, "muscle": _muscle, "mujoco": _mujoco}

#: set in the child process that compiles for :func:`warm_up` (module docstring)
CHILD_ENV = "MUSCLESIM_WARM_CHILD"


class _WouldCompile(Exception):
    """Raised by :class:`_Refuse` at a cache miss (numba may wrap it; the listener keeps the name)."""


class _Refuse(event.Listener):
    """Stops the first compilation of a musclesim function: :func:`warm_up` compiles in a child."""

    def __init__(self) -> None:
        self.hit: str | None = None

    def on_start(self, ev: event.Event) -> None:
        fn = musclesim_function(ev)
        if fn is not None:
            self.hit = f"{fn.__module__}.{fn.__qualname__}"
            raise _WouldCompile(self.hit)

    def on_end(self, ev: event.Event) -> None:
        pass


class _Compiles(event.Listener):
    """Counts numba compilations of musclesim functions (cache misses; hits raise no event); the
    "still compiling" lines come from :mod:`musclesim.muscles.compile_notice`."""

    def __init__(self) -> None:
        self.n = 0

    def on_start(self, ev: event.Event) -> None:
        if musclesim_function(ev) is not None:
            self.n += 1

    def on_end(self, ev: event.Event) -> None:
        pass


def warm_up(paths: Iterable[str] | None = None, kinds: Iterable[str] | None = None,
            extra: Iterable[str] = ()) -> bool:
    """Load the entry points of ``paths`` (default: all of :data:`PATHS`) for ``kinds`` (default: the
    kinds :func:`plan` named, else every kind) in this process; what was loaded before is skipped.
    ``extra``: warm-up functions of the layers above, as ``"module:function"`` (called without
    arguments, here and in the child; e.g. the wrist model's, which an experiment names in its
    ``WARM``). On a cold cache all of it is compiled in a child process first (module docstring).
    Returns whether this call did any work."""
    paths = PATHS if paths is None else tuple(paths)
    kinds = tuple(kinds) if kinds is not None else (_kinds if _kinds is not None else KINDS)
    extra = tuple(dict.fromkeys(extra))
    todo = [(p, k) for p in PATHS if p in paths for k in kinds if (p, k) not in _done]
    todo += [(CALL, f) for f in extra if (CALL, f) not in _done]
    if not todo:
        return False
    if not os.environ.get(CHILD_ENV) and sys.executable:
        missed = _load_cached(todo)
        if missed is None:
            return True
        if _compile_in_child(tuple(dict.fromkeys(p for p, _ in todo if p != CALL)),
                             tuple(dict.fromkeys(k for p, k in todo if p != CALL)),
                             tuple(f for p, f in todo if p == CALL)):
            todo = [t for t in todo if t not in _done]
        else:
            say(f"musclesim: compiling the kernels in a separate process failed; compiling them here "
                f"(first miss: {missed})")
    _compile_here(todo)
    return True


#: the ``todo`` entries of :func:`warm_up`'s ``extra`` functions: ``(CALL, "module:function")``
CALL = "call"


def _do(path: str, arg: str) -> None:
    if path == CALL:
        module, _, name = arg.partition(":")
        getattr(importlib.import_module(module), name)()
    else:
        _STEPS[path](arg)


def _load_cached(todo: list[tuple[str, str]]) -> str | None:
    """Run ``todo`` with compiling refused; None when all of it came from the cache, else the name of
    the first function that was not cached (the rest is left to do)."""
    refuse = _Refuse()
    event.register("numba:compile", refuse)
    try:
        for p, k in todo:
            try:
                with compile_notice.muted():
                    _do(p, k)
            except Exception:
                if refuse.hit is None:
                    raise
                return refuse.hit
            _done.add((p, k))
    finally:
        event.unregister("numba:compile", refuse)
    return None


def _compile_in_child(paths: tuple[str, ...], kinds: tuple[str, ...], extra: tuple[str, ...] = ()) -> bool:
    """:func:`warm_up` of ``paths`` x ``kinds`` and ``extra`` in ``python -c``, which compiles and
    writes numba's cache; its progress lines go to this process's stderr. Returns whether it succeeded."""
    code = f"from musclesim.sim.warm import warm_up; warm_up({paths!r}, {kinds!r}, {extra!r})"
    env = {**os.environ, CHILD_ENV: "1"}
    try:
        done = subprocess.run([sys.executable, "-c", code], env=env, stdin=subprocess.DEVNULL)
    except OSError:
        return False
    return done.returncode == 0


def _compile_here(todo: list[tuple[str, str]]) -> None:
    counter = _Compiles()
    event.register("numba:compile", counter)
    try:
        for i, (p, k) in enumerate(todo, 1):
            before, t0 = counter.n, time.perf_counter()
            with compile_notice.doing(f"{i}/{len(todo)} {p} ({k})"):
                _do(p, k)
            _done.add((p, k))
            if counter.n > before:
                say(f"musclesim: compiling the numba kernels {i}/{len(todo)}: {p} ({k}): "
                    f"{counter.n - before} functions in {time.perf_counter() - t0:.0f} s")
    finally:
        event.unregister("numba:compile", counter)
