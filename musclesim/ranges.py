"""The one "finite number in a range" check, for every layer that reads numbers from a user.

:func:`check_number` refuses booleans, non-numbers, NaN and infinities and numbers outside an
interval, and says why in words (:class:`OutOfRange`, a ``ValueError``); each caller puts its own
"where" in front (a parameter set's field, a scenario file's key, a model file's table, a command's
option) and raises its own error type. :func:`interval` writes an interval the one way every
message and the docs show it (``(0, inf)``, ``[0, 1]``).
"""

from __future__ import annotations

import math
import numbers
from typing import Any

__all__ = ["OutOfRange", "check_number", "interval"]


class OutOfRange(ValueError):
    """A number that :func:`check_number` refuses; the message says why (without the "where").
    ``reason`` is ``"type"`` (not a number), ``"finite"`` (NaN or infinite) or ``"range"`` (outside
    ``allowed``, the interval as :func:`interval` writes it), for callers that word it their way."""

    def __init__(self, message: str, reason: str, allowed: str = ""):
        super().__init__(message)
        self.reason = reason
        self.allowed = allowed


def _g(x: float | None, missing: str) -> str:
    return missing if x is None else f"{x:g}"


def interval(lo: float | None = None, hi: float | None = None, *, lo_open: bool = False,
             hi_open: bool = False) -> str:
    """``[lo, hi]`` with ``(``/``)`` for open ends; a missing bound is ``-inf``/``inf`` (always open)."""
    lb = "(" if lo_open or lo is None else "["
    rb = ")" if hi_open or hi is None else "]"
    return f"{lb}{_g(lo, '-inf')}, {_g(hi, 'inf')}{rb}"


def check_number(value: Any, *, lo: float | None = None, hi: float | None = None, lo_open: bool = False,
                 hi_open: bool = False, integer: bool = False, unit: str = "") -> float:
    """``value`` as a float when it is a real number (an integer when ``integer``), finite and in the
    interval (``lo``/``hi`` inclusive unless ``lo_open``/``hi_open``; ``None``: unbounded); otherwise
    :class:`OutOfRange` saying why: "expected a number in N", "must be finite", "allowed range is
    (0, inf) N". Booleans are not numbers here (``True`` is 1 to Python, never to a user)."""
    what = "an integer" if integer else "a number"
    if (isinstance(value, bool) or type(value).__name__ == "bool_" or not isinstance(value, numbers.Real)
            or (integer and not isinstance(value, numbers.Integral))):
        raise OutOfRange(f"expected {what}{' in ' + unit if unit else ''}", "type")
    v = float(value)
    if not math.isfinite(v):
        raise OutOfRange("must be finite", "finite")
    x = int(value) if isinstance(value, numbers.Integral) else v  # an integer compared exactly (2**63 - 1)
    lo_bad = lo is not None and (x <= lo if lo_open else x < lo)
    hi_bad = hi is not None and (x >= hi if hi_open else x > hi)
    if lo_bad or hi_bad:
        allowed = interval(lo, hi, lo_open=lo_open, hi_open=hi_open)
        raise OutOfRange(f"allowed range is {allowed}{' ' + unit if unit else ''}", "range", allowed)
    return v
