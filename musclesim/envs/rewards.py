"""Reward pieces of the musclesim tasks: dm_control's ``tolerance`` and ``np.linalg.norm`` of small
vectors at a fraction of their cost, bit for bit (``tests/test_envs_fast.py``), and the effort term."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from dm_control.utils import rewards

__all__ = ["Tolerance", "tolerance", "norm", "effort_term"]


class Tolerance:
    """``dm_control.utils.rewards.tolerance`` of a scalar with fixed ``bounds``, ``margin``,
    ``sigmoid`` and ``value_at_margin``: ``Tolerance(...)(x)`` is ``tolerance(x, ...)``, the same
    value bit for bit (``tests/test_envs_fast.py``) at a tenth of its cost. The ``gaussian`` and
    ``quadratic`` sigmoids are the same floating-point operations, without its ``np.where`` s
    (which evaluate both branches), their scale computed once (as dm_control computes it); any
    other sigmoid (or a zero margin) goes to dm_control's function. The operations are on floats:
    ``+ - * /`` are IEEE's in both; ``** 2`` of a float and of a numpy float64 are both libm's
    ``pow`` (which is not always ``s * s`` in the last bit); ``exp`` stays numpy's."""

    __slots__ = ("lower", "upper", "margin", "sigmoid", "value_at_margin", "scale", "delegate")

    def __init__(self, bounds: tuple[float, float], margin: float, sigmoid: str, value_at_margin: float = 0.1):
        self.lower, self.upper = bounds
        self.margin, self.sigmoid, self.value_at_margin = margin, sigmoid, value_at_margin
        self.delegate = margin <= 0 or sigmoid not in ("gaussian", "quadratic") or not self.lower <= self.upper
        self.scale = None if self.delegate else float(_scale(sigmoid, value_at_margin))

    def __call__(self, x: float) -> float:
        lower, upper = self.lower, self.upper
        if self.delegate:
            return float(rewards.tolerance(x, bounds=(lower, upper), margin=self.margin, sigmoid=self.sigmoid,
                                           value_at_margin=self.value_at_margin))
        if lower <= x <= upper:
            return 1.0
        s = ((lower - x) if x < lower else (x - upper)) / self.margin * self.scale
        if self.sigmoid == "gaussian":
            return float(np.exp(-0.5 * s ** 2))
        return float(1 - s ** 2) if abs(s) < 1 else 0.0  # quadratic


def tolerance(x: float, bounds: tuple[float, float], margin: float, sigmoid: str,
              value_at_margin: float = 0.1) -> float:
    """``dm_control.utils.rewards.tolerance`` of a scalar, bit for bit: :class:`Tolerance` (kept
    for each set of arguments)."""
    key = (bounds[0], bounds[1], margin, sigmoid, value_at_margin)
    tol = _TOLERANCES.get(key)
    if tol is None:
        tol = _TOLERANCES[key] = Tolerance((bounds[0], bounds[1]), margin, sigmoid, value_at_margin)
    return tol(x)


_TOLERANCES: dict[tuple, Tolerance] = {}


def _scale(sigmoid: str, v: float) -> Any:
    """dm_control's scale of ``sigmoid``, computed as it computes it (a numpy scalar)."""
    if not (0 < v < 1 if sigmoid == "gaussian" else 0 <= v < 1):
        raise ValueError(f"value_at_margin = {v!r} out of range for the {sigmoid} sigmoid")
    return np.sqrt(-2 * np.log(v)) if sigmoid == "gaussian" else np.sqrt(1 - v)


def norm(v: np.ndarray) -> float:
    """``float(np.linalg.norm(v))`` of a vector, bit for bit (it is ``sqrt(v.dot(v))``), without
    its argument handling."""
    return math.sqrt(v.dot(v))


def effort_term(physics) -> float:
    """1 at zero mean excitation (``physics.mean_excitation()``, a ``MusclePhysics``), falling
    quadratically to 0 at mean excitation 1."""
    return _EFFORT(physics.mean_excitation())


_EFFORT = Tolerance((0.0, 0.0), margin=1.0, sigmoid="quadratic", value_at_margin=0.0)
