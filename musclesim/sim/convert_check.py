"""The mapping check of :mod:`.convert` (docs/models.md, "MuJoCo's muscle -> musclesim"): a
converted Hill muscle with a (near-)rigid tendon against MuJoCo's own muscle, as functions of the
actuator length, at full activation and zero velocity.

* ``force_error``: |F(l*) / F0 - 1| at l*, the actuator length where MuJoCo's active force peaks
  (L = 1), F the converted muscle's isometric MTC force;
* ``peak_shift``: |argmax F_CE - l*| / L0, the distance of the converted CE force's peak from l*
  (on a grid of 1e-4 L0 within 0.05 L0 of l*);
* ``curve_error``: max |F(l) - F_MuJoCo(l)| / F0 over ``lengthrange`` (active + passive force).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from musclesim.muscles import create

from .convert import MuJoCoMuscle, isometric, map_muscle

__all__ = ["MappingCheck", "check_mapping", "TENDONS", "CURVE_BOUND"]

#: the stated bound on ``curve_error`` (in F0) for MyoSuite's muscles: the largest measured is 0.51 F0
#: (myofullbody's EO1_r), where MuJoCo's force-length curve is far from any symmetric Gaussian
#: (docs/models.md, "The mapping check")
CURVE_BOUND = 0.55

#: the near-rigid tendons of the check: musclesim's rigid tendon, and a compliant one at 1e-4 strain at F_max
TENDONS: dict[str, dict[str, Any]] = {"rigid": {"tendon": "rigid"},
                                      "stiff": {"tendon": "compliant", "se_strain": 1e-4}}


@dataclasses.dataclass(frozen=True)
class MappingCheck:
    """The result of :func:`check_mapping` for one muscle (errors relative to F0 and L0)."""

    name: str
    tendon: str
    force_error: float
    peak_shift: float
    curve_error: float
    lengths: np.ndarray      # m, over lengthrange
    force: np.ndarray        # N, the converted muscle
    force_mujoco: np.ndarray  # N, MuJoCo's


def check_mapping(mm: MuJoCoMuscle, tendon: str = "rigid", n: int = 101) -> MappingCheck:
    """Compare MuJoCo muscle ``mm`` with its ``hill_expanded`` conversion with tendon ``tendon``
    (a key of :data:`TENDONS`) on ``n`` lengths over its lengthrange (module doc)."""
    mp = map_muscle(mm, "hill_expanded")
    muscle = create("hill_expanded", **{**mp.values, **TENDONS[tendon]})
    f0, L0, l_star = mm.force, mm.L0, mm.optimal_actuator_length
    (f_star,), _ = isometric(muscle, [l_star], length_offset=mp.length_offset)
    grid = l_star + L0 * np.arange(-0.05, 0.05 + 1e-12, 1e-4)
    _, fce = isometric(muscle, grid, length_offset=mp.length_offset)
    lengths = np.linspace(mm.lengthrange[0], mm.lengthrange[1], n)
    force, _ = isometric(muscle, lengths, length_offset=mp.length_offset)
    ref = np.array([mm.active(x) + mm.passive(x) for x in lengths])
    return MappingCheck(mm.name, tendon, abs(f_star / f0 - 1.0), abs(grid[int(np.argmax(fce))] - l_star) / L0,
                        float(np.max(np.abs(force - ref)) / f0), lengths, force, ref)
