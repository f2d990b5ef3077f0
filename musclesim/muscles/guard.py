"""The physical-validity guard: one rule for what counts as an absurd muscle output, applied after a
standalone run (:func:`musclesim.muscles.simulate`) and after MuJoCo steps
(:meth:`musclesim.sim.Simulation.check`, :func:`musclesim.sim.rollout`).

An output is absurd when it is not finite (NaN, +-inf: the kernels already stop at a non-finite
force; stiffness, lengths and velocities are checked here) or when a force (total, contractile,
parallel, series) exceeds :data:`FORCE_LIMIT` times the muscle's ``f_max``: no muscle of these
models carries ten times its maximal isometric force (eccentric Hill force peaks near 1.8 f_max,
Huxley's near 2-4 f_max), so a larger one is a numerical blow-up (a too-large step, an unstable
explicit scheme), never physics. The check runs on whole arrays after the fact (vectorised, no
cost inside the kernels, whose results stay bit-identical).
"""

from __future__ import annotations

import numpy as np

from .layout import OUT_F_CE, OUT_F_PE, OUT_F_SE, OUT_FORCE, OUTPUT_NAMES

__all__ = ["FORCE_LIMIT", "first_absurd", "FORCE_COLUMNS"]

#: a force above this many f_max is a numerical blow-up
FORCE_LIMIT = 10.0

#: the output columns that are forces (N)
FORCE_COLUMNS = (OUT_FORCE, OUT_F_CE, OUT_F_PE, OUT_F_SE)


def first_absurd(out: np.ndarray, f_max: np.ndarray | float) -> tuple[int, int, int, str] | None:
    """The first absurd value of outputs ``out`` (``(n_steps, N_OUT)`` or ``(n_steps, n_muscles, N_OUT)``;
    ``f_max`` a number or one per muscle): ``(step, muscle, column, why)``, or None when every value
    is valid. Rows that are all NaN (not recorded) are skipped."""
    o = out if out.ndim == 3 else out[:, None, :]
    fm = np.broadcast_to(np.asarray(f_max, dtype=float), (o.shape[1],))
    recorded = ~np.all(np.isnan(o), axis=(1, 2))
    bad = ~np.isfinite(o)
    forces = np.abs(o[:, :, list(FORCE_COLUMNS)]) > FORCE_LIMIT * fm[None, :, None]
    bad[:, :, list(FORCE_COLUMNS)] |= forces
    bad &= recorded[:, None, None]
    if not bad.any():
        return None
    k, i, c = (int(x) for x in np.argwhere(bad)[0])
    v = float(o[k, i, c])
    why = (f"{OUTPUT_NAMES[c]} = {v!r}" if not np.isfinite(v) else
           f"{OUTPUT_NAMES[c]} = {v:.4g} N, more than {FORCE_LIMIT:g} x f_max = {FORCE_LIMIT * fm[i]:.4g} N")
    return k, i, c, why
