"""The passive joint torque of the thesis's arm ([T] eq. 2.45, its spring part): the one owner of
the formula, its derivative and the row a model's ``[[joint_passive]]`` entry becomes.

For one entry, ``angle = sum(qpos[a] for a in the row's qpos addresses)`` and ``dev = angle - rest``::

    T(dev)      = -sign(dev) * scale * (exp(shape / range * |dev|) - 1),   scale = t_max / (exp(shape) - 1)
    -dT/d angle =              scale * shape / range * exp(shape / range * |dev|)

(``T`` is written into the entry's motor actuator; ``T(±range) = ∓t_max``.) The binding
(:mod:`.binding`) writes the rows, the native dispatcher (:mod:`.native`) evaluates :func:`torque`
in its compiled form at every callback call (the same expression, kept inline there: a call per
joint per call would cost more than the formula), and the stability bound
(:mod:`musclesim.experiments.stability_bound`) uses :func:`stiffness`. ``tests/test_passive.py``
checks that the native torque equals :func:`torque` and that :func:`stiffness` is its derivative.
"""

from __future__ import annotations

import math
from typing import Sequence

__all__ = ["ACT", "REST", "T_MAX", "SHAPE", "RANGE", "N_JOINTS", "ADR", "MAX_JOINTS", "WIDTH", "SCALE", "ROW",
           "scale", "torque", "stiffness", "angle"]

#: slots of a row: actuator id, rest angle (rad), t_max (N m), shape (-), range (rad), number of
#: joints whose angles add up, then their qpos addresses (at most MAX_JOINTS)
ACT, REST, T_MAX, SHAPE, RANGE, N_JOINTS, ADR = range(7)
MAX_JOINTS = 4
WIDTH = ADR + MAX_JOINTS
#: the bound copy (native.Slot.bind) adds scale(t_max, shape): the same at every call
SCALE = WIDTH
ROW = WIDTH + 1


def scale(t_max: float, shape: float) -> float:
    """``t_max / (exp(shape) - 1)`` (N m; ``math.exp``: the libm exp the compiled dispatcher calls)."""
    return t_max / (math.exp(shape) - 1.0)


def torque(dev: float, scale: float, shape: float, range: float) -> float:
    """The passive torque (N m) at ``dev`` = angle - rest (rad): :math:`-\\mathrm{sign}(dev)\\,scale
    (e^{shape |dev| / range} - 1)`."""
    mag = scale * (math.exp(shape / range * abs(dev)) - 1.0)
    return -mag if dev > 0 else mag


def stiffness(dev: float, scale: float, shape: float, range: float) -> float:
    """``-dT/d angle`` (N m/rad) at ``dev``: :math:`scale\\,shape/range\\,e^{shape |dev| / range}` (the
    same on both sides of the rest angle)."""
    return scale * shape / range * math.exp(shape / range * abs(dev))


def angle(row: Sequence[float], qpos: Sequence[float]) -> float:
    """The angle (rad) of a row: the sum of ``qpos`` at its qpos addresses."""
    return sum(float(qpos[int(row[ADR + k])]) for k in range(int(row[N_JOINTS])))
