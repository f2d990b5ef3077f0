"""The cat soleus muscle-tendon unit of the validation scenarios (``kirsch1994``, ``herzog_leonard2002``).

One table, :data:`MTU`: each value with its unit and source (docs/models.md, "Cat soleus"). They are
the unit's architecture and gross mechanics; the muscle kinds' own parameters (Huxley rates and
geometry, Hill force-velocity constants, the normalised width of the force-length curve, activation
time constants) stay at the thesis defaults and are **not** fitted to these data.

Lengths: the measured length change ``L`` (mm) of Herzog & Leonard is MTC length
``l_mtc = l_ref + L``, ``l_ref`` the MTC length at which the CE is at its optimal length under the
maximal isometric force (:func:`l_ref`). Kirsch et al.'s baseline ("where the slack is taken up and
a small passive force just appears") is taken as the same length.
"""

from __future__ import annotations

from typing import Any

from .variants import VARIANTS

__all__ = ["MTU", "value", "overrides", "l_ref", "FL_WIDTH_REL"]

#: the thesis's Gaussian force-length width relative to its optimal length (0.1225 m / 0.26716 m,
#: params.MuscleParams): the kinds' normalised curve, carried to the soleus's optimal length
FL_WIDTH_REL = 0.1225 / 0.26716

#: name -> (value, unit, source)
MTU: dict[str, tuple[float, str, str]] = {
    "l_ce_opt": (27.0 / 0.63 * 1e-3, "m",
                 "Herzog & Leonard 2002, p. 1277: 27 mm fibres at 0.63 of optimal length -> 42.86 mm"),
    "pennation_deg": (7.0, "deg", "Sacks & Roy 1982, table 1 (soleus); not modelled: cos 7 deg = 0.9925"),
    "l_se_slack": (27.0 * (27.0 / 0.63) / 38.0 * 1e-3, "m",
                   "Scott & Loeb 1995, table 1: 27 mm tendon for 38 mm fibres, scaled to l_ce_opt -> 30.45 mm"),
    "se_strain": (1.375 / 30.0, "-",
                  "Scott & Loeb 1995, p. 80: normalised tendon stiffness 30 F_max / l_slack; strain at F_max "
                  "1.375 / 30 = 0.0458 (the reading of Millard et al. 2023)"),
    "f_max": (21.43, "N",
              "Herzog & Leonard 2002, trial 43 (isometric at 0 mm): peak 21.95 N minus the passive 0.52 N "
              "before stimulation (cat_soleus_data; tests/test_cat_soleus.py recomputes it)"),
    "v_max_rel": (4.5, "l_ce_opt/s",
                  "Scott, Brown & Loeb 1996, p. 211: maximum shortening velocity 4.5 l_opt/s (Hill kinds' "
                  "v_vm; the Huxley kinds' follows from their rates)"),
    "pe_strain": (0.2935, "-",
                  "this project, from Herzog & Leonard 2002 trial 49 (passive stretch to 9 mm): the Thelen PE "
                  "strain at F_max (shape 5, slack at l_ce_opt) that gives its final passive force 6.51 N"),
}


def value(name: str) -> float:
    """The value of :data:`MTU` entry ``name`` (SI, or the unit it states)."""
    return float(MTU[name][0])


def l_ref() -> float:
    """MTC length (m) at which the CE is at ``l_ce_opt`` under the maximal isometric force:
    ``l_ce_opt + l_se_slack (1 + se_strain)`` (pennation not modelled)."""
    return value("l_ce_opt") + value("l_se_slack") * (1.0 + value("se_strain"))


def overrides(variant: str) -> dict[str, Any]:
    """``create()`` arguments of scenario model ``variant`` for the cat soleus: the MTU table, the
    kinds' normalised force-length width, a rigid tendon (Hill_simple) at its loaded length, and the
    variant's own options."""
    var = VARIANTS[variant]
    l_opt = value("l_ce_opt")
    over: dict[str, Any] = {"f_max": value("f_max"), "l_ce_opt": l_opt, "fl_width": FL_WIDTH_REL * l_opt,
                            "l_se_slack": value("l_se_slack"), "se_strain": value("se_strain"),
                            "l_pe_slack": l_opt, "pe_strain": value("pe_strain")}
    if var.kind.startswith("hill"):
        over["v_vm"] = value("v_max_rel") * l_opt
    if var.kind == "hill_simple" or var.options.get("tendon") == "rigid":
        over["l_t"] = value("l_se_slack") * (1.0 + value("se_strain"))
    return {**over, **var.options}
