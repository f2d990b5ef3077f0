"""The allowed values of the numbers a user passes to a command (``--seed``, ``--workers``,
``--starts``, ``--noise``, ...): one check per kind of value, used both by the command line (as
argparse types, so a bad value stops the command before anything runs) and by the Python functions
behind it (:func:`musclesim.app.runner.run`, :func:`musclesim.app.fitcmd.fit_recordings`, ...).

Every check raises :class:`~musclesim.io.UserError` naming the option, the value and the allowed
range; the command line prints it as one line and exits with status 2.
"""

from __future__ import annotations

import math
from typing import Any, Callable

from ..io import UserError
from ..ranges import OutOfRange, check_number, interval

__all__ = ["seed", "count", "amount", "argtype", "MAX_SEED", "MAX_SUBJECTS"]

#: the most synthetic subjects of one ``run wrist --subjects`` (each is minutes of simulation)
MAX_SUBJECTS = 1000

#: numpy's generators accept any non-negative integer; 2**63 - 1 keeps a seed one JSON/int64 number
MAX_SEED = 2**63 - 1


def _as_int(value: Any, flag: str) -> int:
    if isinstance(value, bool):
        raise UserError(f"{flag} {value!r}: expected an integer")
    if isinstance(value, str):
        try:
            return int(value.strip())
        except ValueError:
            raise UserError(f"{flag} {value}: expected an integer") from None
    if isinstance(value, float) and value.is_integer():
        return int(value)
    if not isinstance(value, int):
        raise UserError(f"{flag} {value!r}: expected an integer")
    return int(value)


def seed(value: Any, flag: str = "--seed") -> int:
    """A seed: an integer in [0, 2**63 - 1] (numpy's generators refuse negative seeds)."""
    v = _as_int(value, flag)
    try:
        check_number(v, lo=0, hi=MAX_SEED, integer=True)
    except OutOfRange:
        raise UserError(f"{flag} {v}: allowed range is [0, {MAX_SEED}] (an integer >= 0)") from None
    return v


def count(value: Any, flag: str, *, lo: int = 1, hi: int | None = None) -> int:
    """An integer count in [lo, hi] (workers, starts, subjects, repetitions, simulations)."""
    v = _as_int(value, flag)
    try:
        check_number(v, lo=lo, hi=hi, integer=True)
    except OutOfRange:
        raise UserError(f"{flag} {v}: allowed range is [{lo}, {'inf' if hi is None else hi}]") from None
    return v


def amount(value: Any, flag: str, *, unit: str = "", lo: float = 0.0, hi: float = math.inf) -> float:
    """A finite number in [lo, hi] (``--noise`` in N m, ...); NaN and infinities are refused."""
    try:
        v = float(value) if not isinstance(value, bool) else math.nan
    except (TypeError, ValueError):
        raise UserError(f"{flag} {value}: expected a number{' in ' + unit if unit else ''}") from None
    try:
        return check_number(v, lo=lo, hi=hi)
    except OutOfRange:
        raise UserError(f"{flag} {value}: allowed range is {interval(lo, hi)}{' ' + unit if unit else ''} "
                        f"(a finite number)") from None


def argtype(check: Callable[..., Any], flag: str, **kw: Any) -> Callable[[str], Any]:
    """``check`` as an argparse ``type=``: the option is checked while the command line is parsed."""
    def convert(text: str) -> Any:
        return check(text, flag, **kw)
    convert.__name__ = check.__name__  # argparse names the type in its own messages
    return convert
