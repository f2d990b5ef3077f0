"""exp1b_dynamic (dynamic stiffness K(jw)): numbers and checks from the outcome (``analyse``) and why a
check does not hold (``causes``)."""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

from ..protocol import Outcome
from ..variants import VARIANTS
from .protocol import LEVELS


# ---- analysis ---------------------------------------------------------------------------------------
def srs_limit(params: Mapping[str, Any], activation: float, fl: float = 1.0) -> float:
    """Isometric short-range stiffness of the Huxley CE, ``2 a F_L F_max / (lambda h)`` (N/m),
    ``lambda = 2 l_ce_opt / s``."""
    lam = 2.0 * params["l_ce_opt"] / params["s"]
    return 2.0 * activation * fl * params["f_max"] / (lam * params["h"])


def _fl(params: Mapping[str, Any], l_ce: float) -> tuple[float, float]:
    """F_L and dF_L/dl (1/m) through the kernels' own force-length function."""
    from musclesim.muscles import create, kernels as K

    m = create(params["kind"], **{k: v for k, v in params.items() if k != "kind"})
    fl, dfl = K.force_length(m.p, l_ce)
    return float(fl), float(dfl)


def analyse(cfg: Mapping[str, Any], outcome: Outcome) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    context = outcome.context
    done = context["tasks"]
    models = context["variants"]
    params = context.get("muscles", {})
    res: dict[str, Any] = {"dynamic_stiffness": {}, "srs_limit_N_per_m": {}, "srs_limit_at_operating_point_N_per_m": {},
                           "fl_slope_stiffness_N_per_m": {}, "ramp_stiffness": {}, "operating_point": {},
                           "linearity_rel_change": {}, "ce_excursion_max_m": {},
                           "operating_point_scenario": context["operating_point_scenario"],
                           "wall_seconds": context["wall_seconds"]}
    for m in models:
        sn, rp = done[f"{m}/sine"], done[f"{m}/ramp"]
        f = np.array(sn["frequency_Hz"])
        w = 2.0 * np.pi * f
        res["dynamic_stiffness"][m] = {lev: {"frequency_Hz": f.tolist(),
                                             "stiffness_N_per_m": [k[0] for k in sn["K"][lev]],
                                             "damping_Ns_per_m": (np.array([k[1] for k in sn["K"][lev]]) / w).tolist(),
                                             "amplitude_m": sn["amplitude_m"], "dt_s": sn["dt_s"],
                                             "kb_stiffness_N_per_m": [kb[0] for kb in sn["kb"][lev]],
                                             "kb_damping_Ns_per_m": [kb[1] for kb in sn["kb"][lev]]}
                                       for lev in LEVELS}
        res["ramp_stiffness"][m] = {lev: {"duration_ms": rp["durations_ms"], "stiffness_N_per_m": rp["ramp"][lev]}
                                    for lev in LEVELS}
        opp = sn["operating_point"]
        res["operating_point"][m] = opp
        res["linearity_rel_change"][m] = sn["linearity_rel_change"]
        res["ce_excursion_max_m"][m] = float(max(sn["ce_excursion_m"]))
        p = params.get(m)
        if p is not None:
            fl, dfl = _fl(p, opp["l_ce_m"])
            res["fl_slope_stiffness_N_per_m"][m] = opp["activation"] * p["f_max"] * dfl
            if p["kind"] == "huxley":
                res["srs_limit_N_per_m"][m] = srs_limit(p, opp["activation"])
                res["srs_limit_at_operating_point_N_per_m"][m] = srs_limit(p, opp["activation"], fl)
            else:
                res["srs_limit_N_per_m"][m] = None
                res["srs_limit_at_operating_point_N_per_m"][m] = None
    if "huxley" in models and res["srs_limit_N_per_m"].get("huxley"):
        top = res["dynamic_stiffness"]["huxley"]["ce"]["stiffness_N_per_m"][-1]
        res["huxley_ce_top_frequency_vs_srs_limit"] = top / res["srs_limit_N_per_m"]["huxley"]
        srs_op = res["srs_limit_at_operating_point_N_per_m"]["huxley"]
        res["huxley_ce_top_frequency_vs_srs_at_operating_point"] = top / srs_op
        res["huxley_ce_top_frequency_vs_bound_bridges"] = top / res["operating_point"]["huxley"]["ce_stiffness_N_per_m"]
    for m in models:
        # (the plain Hill CEs only: huxley and hill_srs carry short-range stiffness beside the F_L slope)
        if m in res["fl_slope_stiffness_N_per_m"] and VARIANTS[m].kind not in ("huxley", "hill_srs"):
            ref = res["fl_slope_stiffness_N_per_m"][m]
            for key, col in (("hill_ce_vs_fl_slope_max_rel_dev", "stiffness_N_per_m"),
                             ("hill_ce_kb_vs_fl_slope_max_rel_dev", "kb_stiffness_N_per_m")):
                ks = np.array(res["dynamic_stiffness"][m]["ce"][col])
                res.setdefault(key, {})[m] = float(np.max(np.abs(ks - ref)) / abs(ref))
            # Re K of a CE whose force depends on the backward-difference velocity of its implicit
            # step: k + b (1 - cos(w h)) / h, not k -- predicted from the fitted k, b at the top frequency
            d = res["dynamic_stiffness"][m]["ce"]
            wt, ht = 2.0 * math.pi * d["frequency_Hz"][-1], d["dt_s"][-1]
            res.setdefault("hill_ce_re_k_top_frequency", {})[m] = {
                "measured_N_per_m": d["stiffness_N_per_m"][-1],
                "predicted_from_backward_difference_N_per_m":
                    d["kb_stiffness_N_per_m"][-1] + d["kb_damping_Ns_per_m"][-1] * (1.0 - math.cos(wt * ht)) / ht,
                "dt_s": ht}
    return res, []
