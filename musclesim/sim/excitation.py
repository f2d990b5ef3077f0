"""The one excitation rule of musclesim, for every way an excitation reaches a muscle
(:meth:`musclesim.sim.Simulation.set_excitation`, a rollout's schedule, an environment's action):

* one value per muscle (a scalar is every muscle's; a shape that does not broadcast to one per
  muscle is a ``ValueError`` naming the muscles);
* NaN or an infinity is a ``ValueError``: no muscle can be driven by it, and clipping would hide it;
* a finite value outside [0, 1] is clipped to [0, 1], as MuJoCo clips a ``ctrllimited`` actuator's
  ``ctrl`` to its ``ctrlrange`` (an agent's action, a controller's overshoot: excitation saturates).

:func:`hold` applies it into the held-excitation buffer in place; :func:`schedule` to a rollout's
``(n_steps, n_muscles)`` table. ``tests/test_excitation.py`` checks both and every caller.
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

__all__ = ["hold", "schedule"]


def hold(u: Any, out: np.ndarray, names: Sequence[str]) -> None:
    """Write excitation ``u`` (a scalar, or one value per muscle ``names``) into ``out`` (the held
    excitation, ``(n_muscles,)`` float64) by the rule of this module. Values already in (0, 1] are
    copied as they are, without a ufunc call (the common case of a control loop)."""
    arr = np.asarray(u, dtype=np.float64)
    try:
        arr = np.broadcast_to(arr, out.shape)
    except ValueError:
        raise ValueError(f"excitation has shape {arr.shape}; expected ({len(names)},), one value per "
                         f"muscle {', '.join(names)}") from None
    for x in arr.tolist():
        if not 0.0 < x <= 1.0:
            break
    else:  # every value in (0, 1], which np.clip leaves as it is
        np.copyto(out, arr)
        return
    if not np.isfinite(arr).all():
        raise ValueError(f"excitation {arr.tolist()} is not finite; each value must be a number "
                         f"(values outside [0, 1] are clipped to it; muscles: {', '.join(names)})")
    np.clip(arr, 0.0, 1.0, out=out)


def schedule(u: np.ndarray) -> np.ndarray:
    """A rollout's excitation table ``(n_steps, n_muscles)`` by the rule (NaN/inf refused, finite
    values clipped to [0, 1]); a contiguous float64 copy."""
    u = np.asarray(u, dtype=np.float64)
    if not np.all(np.isfinite(u)):
        raise ValueError("excitation schedule values must be finite (values outside [0, 1] are clipped to it)")
    return np.ascontiguousarray(np.clip(u, 0.0, 1.0))
