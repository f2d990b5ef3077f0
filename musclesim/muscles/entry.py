"""Each muscle kind's own compiled entry points (``KindSpec.kernels``, ``Muscle.kernels``).

:func:`entry_points` calls the dispatch of :mod:`.kernels` (``init_any``, ``step_any``,
``evaluate_any``, ``run``, all inlined by numba) with the kind's code as a constant, so numba
prunes the other kinds' branches before it types the function: a run that uses one kind compiles
(or loads from the cache) that kind's kernels only. The kernels module docstring says why.
"""

from __future__ import annotations

import functools
from typing import NamedTuple

from .jit import kernel
from .kernels import evaluate_any, init_any, run, step_any

__all__ = ["EntryPoints", "entry_points"]


class EntryPoints(NamedTuple):
    """The compiled entry points of one kind (:func:`entry_points`); the same arguments as
    ``kernels.init_any``, ``step_any``, ``evaluate_any`` and ``run`` without ``kind``."""

    init: object
    step: object
    evaluate: object
    run: object


@functools.cache
def entry_points(code: int) -> EntryPoints:
    """The entry points of the kind with dispatch code ``code`` (:mod:`.layout`; a kind's
    ``KindSpec.kernels``): each compiles (or loads from the cache) that kind's kernels only, at its
    first call. Made once per code."""
    kind = int(code)  # numba reads a closure variable as a constant: the inlined `kind == KIND_...` tests fold

    @kernel
    def init(p, s, l_mtc, a):
        init_any(kind, p, s, l_mtc, a)

    @kernel
    def step(p, s, l_mtc_next, v_mtc, u, u_is_act, dt, out):
        step_any(kind, p, s, l_mtc_next, v_mtc, u, u_is_act, dt, out)

    @kernel
    def evaluate(p, s, l_mtc, out):
        evaluate_any(kind, p, s, l_mtc, out)

    @kernel
    def run_kind(p, s, t, l_mtc, u, u_is_act, out):
        return run(kind, p, s, t, l_mtc, u, u_is_act, out)

    return EntryPoints(init, step, evaluate, run_kind)
