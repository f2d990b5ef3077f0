"""The one decorator of the muscle kernels: numba's ``njit``, cached on disk, without reference counting.

The kernels only read and write arrays their caller owns (the packed parameters, the state, the
outputs): they never allocate one, return one or keep one. numba's reference counting (NRT) would
still wrap every view and every array argument of a call in ``NRT_incref``/``NRT_decref`` calls;
on the raw-address views the native dispatcher hands the kernels those calls do nothing, but each
one is a call that spills the live floating-point registers (measured: 9-10 % of the Huxley kernel's
samples under ``perf``, 45 ns of a 285 ns muscle-step). :func:`kernel` compiles without NRT
(``_nrt=False``), so a kernel that tried to allocate an array would fail to compile rather than
leak; the one kernel that needs scratch arrays (``huxley_dm.dm_steady_state``, called once per
muscle set-up) keeps plain ``njit``.
"""

from __future__ import annotations

from numba import njit

__all__ = ["kernel"]


def kernel(fn=None, **options):
    """``@kernel`` or ``@kernel(inline="always", fastmath=...)``: ``njit(cache=True, _nrt=False, ...)``."""
    jit = njit(cache=True, _nrt=False, **options)
    return jit(fn) if fn is not None else jit
