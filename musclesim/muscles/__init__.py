"""Muscle-tendon models: Huxley (Vardy state space), Hill_expanded and Hill_simple; the controls
huxley_thesis (the thesis's numerics), huxley_dm (Zahalak's distribution-moment approximation) and
hill_srs (Hill_expanded with De Groote et al.'s short-range stiffness).

Quick start::

    import numpy as np
    from musclesim.muscles import create, simulate
    m = create("huxley")                       # or "hill_expanded", "hill_simple"
    t = np.arange(0.0, 1.0, 1e-4)              # s
    r = simulate(m, t, np.full_like(t, 0.32), excitation=(t >= 0.5).astype(float))
    r.force                                    # MTC force (N), one value per t

Everything is SI (m, s, N); velocities are positive for lengthening. The equations, their
sources and the readings of the garbled seed equations are in ``docs/models.md``.

The kinds (names, parameter classes, kernel codes, state sizes) are one table, :mod:`.kinds`.

Low-level (for couplings that step many muscles): ``Muscle.initial_state``, ``Muscle.step``,
``Muscle.evaluate`` and the numba kernels ``kernels.step_set`` / ``kernels.evaluate_set``; the
output slots are ``OUT_FORCE, OUT_F_CE, OUT_F_PE, OUT_F_SE, OUT_L_CE, OUT_V_CE, OUT_ACT,
OUT_STIFF`` (``N_OUT`` of them), named in ``OUTPUT_NAMES`` (with series columns: ``OUTPUTS``).
"""

from . import compile_notice, jitcache

compile_notice.install()  # a one-line notice before the first (uncached) kernel compile
jitcache.install()  # stale cache entries go before numba first compiles or loads a kernel, not now (jitcache.py)
jitcache.heal_damaged_entries()  # a truncated cache file is a miss, not a crash (patches numba's reader in memory)

from .kernels import (N_OUT, OUT_ACT, OUT_F_CE, OUT_F_PE, OUT_F_SE, OUT_FORCE, OUT_L_CE, OUT_STIFF,
                      OUT_V_CE, OUTPUT_NAMES, OUTPUTS)
from .model import KIND_SUMMARY, KINDS, Muscle, SimResult, create, pack, params_class, simulate, thelen_toe
from .params import (HillParams, HillSrsParams, HuxleyDMParams, HuxleyParams, HuxleyThesisParams, MuscleParams,
                     describe, unused_parameters)

__all__ = ["create", "simulate", "Muscle", "SimResult", "KINDS", "KIND_SUMMARY", "pack", "thelen_toe", "params_class", "HuxleyParams",
           "HuxleyThesisParams", "HuxleyDMParams", "HillParams", "HillSrsParams", "MuscleParams", "describe",
           "unused_parameters", "N_OUT",
           "OUT_FORCE", "OUT_F_CE", "OUT_F_PE",
           "OUT_F_SE", "OUT_L_CE", "OUT_V_CE", "OUT_ACT", "OUT_STIFF", "OUTPUTS", "OUTPUT_NAMES"]
