"""numba kernels of the muscle models (the fast path): the entry points over muscle kinds and over
sets of muscles, and one namespace for everything a caller needs (``from musclesim.muscles import
kernels as K``: ``K.P_*``, ``K.S_*``, ``K.OUT_*``, ``K.series_element``, ``K.step_set``, ...).

Where the code is: :mod:`.layout` (packed parameter, state and output slots), :mod:`.elements`
(force-length, tendon, parallel element), :mod:`.activation`, :mod:`.hill`, :mod:`.huxley` and
:mod:`.huxley_transport`, :mod:`.huxley_thesis`, :mod:`.huxley_dm`, :mod:`.srs` (hill_srs's element). A kernel of
one file calls kernels of others: :mod:`.jitcache` keeps
numba's on-disk cache consistent with all of them.

One kind, one compile: :func:`musclesim.muscles.entry.entry_points` gives each kind its own
``init`` / ``step`` / ``evaluate`` / ``run``, which call the dispatch below with the kind's code as a compile-time
constant. The dispatch functions are inlined into their callers (numba ``inline="always"``, a
few branches), so there the test of the kind compares two constants and numba prunes the other
kinds' branches before it types the function: a run that uses one kind compiles that kind's
kernels only (``Muscle`` and ``simulate`` call these). The kernels of the kinds themselves
(``huxley_step``, ``hill_step``, ...) are not inlined: each compiles once, whatever calls it
(inlining ``huxley_step``'s transport into it cost its cold compile ~100 s in numba's inlining
pass alone). The dispatch over a set of muscles of any kinds (``step_set``/``evaluate_set``, the
MuJoCo callback, the wrist's loop) keeps the run-time test and compiles every kind.

One compile per kernel: numba compiles a kernel once per argument types, and a constant
``True``/``False`` passed from compiled code is a literal type of its own (the kernel would be
compiled again for it, ~1 min for ``huxley_step`` on a cold cache). Compiled callers therefore
pass the flag ``u_is_act`` as a run-time bool, ``np.bool_(False)``, the type a Python caller's
``bool`` has.
"""

from __future__ import annotations

import math

from .activation import activation_step
from .elements import force_length, parallel_element, series_element
from .hill import (hill_evaluate, hill_fv, hill_fv_inverse, hill_init, hill_srs_evaluate, hill_srs_init, hill_srs_step,
                   hill_step, hill_vmax)
from .huxley import huxley_evaluate, huxley_init, huxley_step
from .huxley_dm import dm_evaluate, dm_init, dm_steady_state, dm_step
from .huxley_thesis import thesis_evaluate, thesis_init, thesis_step, thesis_sums
from .jit import kernel
from .layout import *  # noqa: F401,F403 -- the slots, re-exported as K.P_* / K.S_* / K.OUT_*
from .layout import KIND_HILL_SRS, KIND_HUXLEY, KIND_HUXLEY_DM, KIND_HUXLEY_THESIS, OUT_FORCE

__all__ = ["activation_step", "force_length", "parallel_element", "series_element", "hill_evaluate", "hill_fv",
           "hill_fv_inverse", "hill_init", "hill_step", "hill_vmax", "hill_srs_init", "hill_srs_step",
           "hill_srs_evaluate", "huxley_evaluate", "huxley_init", "huxley_step", "thesis_evaluate", "thesis_init",
           "thesis_step", "thesis_sums", "dm_init", "dm_step", "dm_evaluate", "dm_steady_state", "init_any",
           "step_any", "evaluate_any", "step_set", "evaluate_set", "run"]


# ================================================================================================
# Dispatch over kinds and over sets of muscles (for the MuJoCo callback)
# ================================================================================================
@kernel(inline="always")  # inlined: a constant kind prunes the other branches (entry.py)
def init_any(kind, p, s, l_mtc, a):
    if kind == KIND_HUXLEY:
        huxley_init(p, s, l_mtc, a)
    elif kind == KIND_HUXLEY_THESIS:
        thesis_init(p, s, l_mtc, a)
    elif kind == KIND_HUXLEY_DM:
        dm_init(p, s, l_mtc, a)
    elif kind == KIND_HILL_SRS:
        hill_srs_init(p, s, l_mtc, a)
    else:
        hill_init(p, s, l_mtc, a)


@kernel(inline="always")  # inlined: a constant kind prunes the other branches (entry.py)
def step_any(kind, p, s, l_mtc_next, v_mtc, u, u_is_act, dt, out):
    if kind == KIND_HUXLEY:
        huxley_step(p, s, l_mtc_next, v_mtc, u, u_is_act, dt, out)
    elif kind == KIND_HUXLEY_THESIS:
        thesis_step(p, s, l_mtc_next, v_mtc, u, u_is_act, dt, out)
    elif kind == KIND_HUXLEY_DM:
        dm_step(p, s, l_mtc_next, v_mtc, u, u_is_act, dt, out)
    elif kind == KIND_HILL_SRS:
        hill_srs_step(p, s, l_mtc_next, v_mtc, u, u_is_act, dt, out)
    else:
        hill_step(p, s, l_mtc_next, v_mtc, u, u_is_act, dt, out)


@kernel(inline="always")  # inlined: a constant kind prunes the other branches (entry.py)
def evaluate_any(kind, p, s, l_mtc, out):
    if kind == KIND_HUXLEY:
        huxley_evaluate(p, s, l_mtc, out)
    elif kind == KIND_HUXLEY_THESIS:
        thesis_evaluate(p, s, l_mtc, out)
    elif kind == KIND_HUXLEY_DM:
        dm_evaluate(p, s, l_mtc, out)
    elif kind == KIND_HILL_SRS:
        hill_srs_evaluate(p, s, l_mtc, out)
    else:
        hill_evaluate(p, s, l_mtc, out)


@kernel
def step_set(kind_ids, p_flat, p_off, s_flat, s_off, l_next, v_mtc, u, u_is_act, dt, out):
    """Advance muscles m = 0..M-1 by dt. p_off/s_off have M+1 entries (slices of p_flat/s_flat)."""
    for m in range(kind_ids.shape[0]):
        step_any(kind_ids[m], p_flat[p_off[m]:p_off[m + 1]], s_flat[s_off[m]:s_off[m + 1]],
                 l_next[m], v_mtc[m], u[m], u_is_act, dt, out[m])


@kernel
def evaluate_set(kind_ids, p_flat, p_off, s_flat, s_off, l_mtc, out):
    for m in range(kind_ids.shape[0]):
        evaluate_any(kind_ids[m], p_flat[p_off[m]:p_off[m + 1]], s_flat[s_off[m]:s_off[m + 1]],
                     l_mtc[m], out[m])


@kernel(inline="always")  # inlined: a constant kind prunes the other branches (entry.py)
def run(kind, p, s, t, l_mtc, u, u_is_act, out):
    """Prescribed-kinematics rollout: out[k] are the outputs at t[k]; s starts at t[0]."""
    evaluate_any(kind, p, s, l_mtc[0], out[0])
    for k in range(t.shape[0] - 1):
        dt = t[k + 1] - t[k]
        v = (l_mtc[k + 1] - l_mtc[k]) / dt
        # excitation is held over [t_k, t_k+1) (zero-order hold); a prescribed activation is the
        # value at the end of the step
        uk = u[k + 1] if u_is_act else u[k]
        step_any(kind, p, s, l_mtc[k + 1], v, uk, u_is_act, dt, out[k + 1])
        if not math.isfinite(out[k + 1, OUT_FORCE]):
            return k + 1
    return -1

