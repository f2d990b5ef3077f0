"""Plausibility bounds: the largest magnitude that a number a user can set may have, by its unit.

Every number a user sets -- a scenario key (``--set`` or the TOML file), a muscle parameter (``--set
spec.*``, a ``.muscles.toml``, ``create(...)``), a model spec value -- is declared with its unit, and
its magnitude must stay within :data:`PLAUSIBLE` ``[unit]`` (:data:`DEFAULT` for other units),
besides the range its schema declares. The bounds are not physiology (no muscle carries 10^6 N, no
MTC is 10 m long, no ramp runs at 100 m/s): they exist so that a value such as ``1e308`` that
overflows the numerics is refused with one line instead of giving a run of infinities or no end.
One table, read by :func:`musclesim.muscles.params` (muscle parameters),
:mod:`musclesim.experiments.config` (scenario keys) and :mod:`musclesim.sim.spec` (model specs).
"""

from __future__ import annotations

import math

__all__ = ["PLAUSIBLE", "DEFAULT", "plausible_bound", "implausible"]

#: unit -> the largest magnitude of a number in that unit
PLAUSIBLE: dict[str, float] = {
    "m": 10.0,        # lengths: MTC, tendon, CE, moment arms, positions (all well below 1 m)
    "m/s": 100.0,     # prescribed MTC and CE velocities (fibres shorten at < 10 m/s)
    "s": 1e4,         # times and time constants
    "ms": 1e7,
    "N": 1e6,         # forces (the largest human muscles: a few kN)
    "N m": 1e5,       # torques
    "1/s": 1e6,       # cross-bridge rate constants (hundreds to a few thousand per second)
    "Hz": 1e5,
    "rad": 100.0,
    "rad/s": 1e4,
    "deg": 1e4,
    "%": 1e4,
    "-": 1e6,         # dimensionless shapes, ratios, counts (bin counts <= 60 000)
}
#: the bound of a unit not in :data:`PLAUSIBLE`
DEFAULT = 1e9


def plausible_bound(unit: str | None) -> float:
    """The largest magnitude of a number in ``unit`` (:data:`PLAUSIBLE`, else :data:`DEFAULT`)."""
    return PLAUSIBLE.get((unit or "-").strip() or "-", DEFAULT)


def implausible(value: float, unit: str | None) -> str | None:
    """Why ``value`` (finite) in ``unit`` is implausible, or None when it is within the bound."""
    bound = plausible_bound(unit)
    if math.isfinite(value) and abs(value) <= bound:
        return None
    u = (unit or "-").strip() or "-"
    return (f"implausibly large: the magnitude of a number in {u} may be at most {bound:g}"
            f"{'' if u == '-' else ' ' + u} (the plausibility bound; a larger value overflows the numerics)")
