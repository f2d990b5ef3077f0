"""Causes of the cat soleus checks that do not hold (``kirsch1994``, ``herzog_leonard2002``): rules
registered in :data:`.causes.RULES`, same contract (a failing check -> ``cause``, ``also``, ``why``,
``evidence`` from the summary only)."""

from __future__ import annotations

import math
from typing import Any, Mapping

__all__ = ["kirsch1994", "herzog_leonard2002"]

_HUXLEY = ("huxley", "huxley_thesis", "huxley_dm")


def _round(x: Any) -> Any:
    if isinstance(x, float):
        return float(f"{x:.4g}") if math.isfinite(x) else None
    if isinstance(x, Mapping):
        return {k: _round(v) for k, v in x.items()}
    return x


def _out(cause: str, why: str, also: list[str] | None = None, **evidence: Any) -> dict[str, Any]:
    """One cause (a name of :data:`.causes.CAUSES`; tests/test_validation_suite.py checks them) with its evidence."""
    return {"cause": cause, "also": list(also or []), "why": why, "evidence": _round(evidence)}


def _kind(s: Mapping[str, Any], model: str) -> str:
    return s["parameters"]["muscles"].get(model, {}).get("kind", model)


def _srs_range_mm(p: Mapping[str, Any]) -> float:
    """lambda h: the MTC-equivalent stretch (mm) over which a bound bridge's force rises from 0 to its
    maximum (lambda = 2 l_ce_opt / s)."""
    return 1e3 * 2.0 * p["l_ce_opt"] / p["s"] * p["h"]


def kirsch1994(cid: str, s: Mapping[str, Any], c: Mapping[str, Any], _all: Any) -> dict[str, Any]:
    """Rules for the Kirsch et al. 1994 checks."""
    m = c.get("model")
    if m is None:
        return {}
    res = s["results"]
    p = s["parameters"]["muscles"].get(m, {})
    kind = _kind(s, m)
    ref = res["kirsch_soleus"]
    amp = res["perturbation"]["amplitude_mm"]
    sl = res["slopes"][m]
    n = {"K_slope_ours": sl["K"]["slope"], "K_slope_kirsch": ref["K"]["slope"],
         "B_slope_ours": sl["B"]["slope"], "B_slope_kirsch": ref["B"]["slope"]}
    if kind in ("huxley", "huxley_thesis", "huxley_dm"):
        rng = _srs_range_mm(p)
        k5 = 2.0 * 5.0 / rng
        if cid in ("k_slope", "gain_fig3", "phase_fig3"):
            return _out("physics",
                        f"the Huxley CE's stiffness is that of its bound bridges, 2 F / (lambda h) = {k5:.3g} N/mm at 5 N "
                        f"with lambda h = {rng:.3g} mm of MTC length; a {amp:g} mm perturbation is {amp / rng:.2g} x that "
                        "range, so bridges detach and re-attach within every excursion and the force grows less than "
                        "the bridges' stiffness (the SRS 'yields'); the thesis's rates and h are not cat soleus values",
                        also=["seed_gap"], srs_range_mm=rng, amplitude_mm=amp, bridge_stiffness_at_5N_N_per_mm=k5,
                        **n, **({k: v for k, v in c["numbers"].items()} if cid != "k_slope" else {}))
        if cid == "b_slope":
            return _out("physics", "the Huxley CE's damping comes from the attachment/detachment rates (the thesis's "
                        "defaults, not cat soleus values): bridge turnover at ~1/(f1 + g1) s converts stiffness into "
                        "damping", also=["seed_gap"], **n)
    if kind == "hill_simple" and cid in ("k_linear_in_force", "k_slope", "b_slope", "gain_fig3", "phase_fig3"):
        return _out("physics",
                    "Hill_simple has a rigid tendon and no parallel element: at the optimal length its CE's only "
                    "length dependence, a F_max F_L', is zero, so it is a pure force-velocity damper (phase near 90 deg); "
                    "its K is noise about zero and its B is the F-V slope at v = 0", **n,
                    **({"phase_numbers": c["numbers"]} if cid.startswith("phase") else {}))
    if kind == "hill_expanded" and cid in ("k_slope", "b_slope", "gain_fig3", "phase_fig3", "k_linear_in_force"):
        return _out("physics",
                    "the Hill CE has no stiffness of its own at the optimal length (a F_max F_L' = 0): its force-velocity "
                    "slope at v = 0 is a damper (the thesis's V_sh, V_er with v_max 4.5 l_opt/s), and in series with the "
                    "tendon that damper shows an apparent stiffness k_SE w^2 B^2 / (k_SE^2 + w^2 B^2); K, B and the "
                    "phase are those of that series pair, not of cross-bridges", also=["seed_gap"], **n)
    if kind == "hill_srs" and cid in ("k_slope", "b_slope", "gain_fig3", "phase_fig3", "k_linear_in_force"):
        g = p.get("srs_gamma", float("nan"))
        k5 = g * 5.0 / (1e3 * p["l_ce_opt"]) if p else float("nan")
        return _out("physics",
                    f"the SRS element adds gamma a F_L F_max / l_ce_opt = {k5:.3g} N/mm at 5 N (gamma = {g:g}, De Groote "
                    "et al.'s fibre-level value) that does not yield within the perturbation, in series with the tendon: "
                    "far stiffer and less damped than the soleus", also=["seed_gap"], srs_stiffness_at_5N_N_per_mm=k5, **n)
    if cid == "phase_positive":
        return _out("physics", "the identified phase falls below 0 in the band: force lags length", **c["numbers"])
    return {}


def herzog_leonard2002(cid: str, s: Mapping[str, Any], c: Mapping[str, Any], _all: Any) -> dict[str, Any]:
    """Rules for the Herzog & Leonard 2002 checks."""
    m = c.get("model")
    if m is None:
        return {}
    res = s["results"]
    kind = _kind(s, m)
    p = s["parameters"]["muscles"].get(m, {})
    if cid in ("rfe_9mm", "rfe_grows_with_stretch", "pfe_9mm"):
        big = max(res["rfe_N"]["measured"], key=lambda k: float(k.split("to")[1][:-2]) - float(k.split("to")[0]))
        ev = {"rfe_ours_N": res["rfe_N"][m].get(big), "rfe_measured_N": res["rfe_N"]["measured"].get(big),
              "pfe_ours_N": res["pfe_N"][m].get(big), "pfe_measured_N": res["pfe_N"]["measured"].get(big),
              "decay_s": res["enhancement_decay_s"][m].get(big)}
        if kind == "huxley_thesis":
            return _out("numerics",
                        "the thesis's numerics (forward Euler, random bins, no drift correction) leave a small force "
                        "after the stretch and after deactivation that the same model with exact transport (huxley) "
                        "does not have; it shrinks with the time step, not with the bin count (docs/models.md, Cat "
                        "soleus): a step error, not history dependence",
                        also=["physics"], huxley_rfe_N=res["rfe_N"].get("huxley", {}).get(big),
                        huxley_pfe_N=res["pfe_N"].get("huxley", {}).get(big), **ev)
        if kind in _HUXLEY:
            why = ("a cross-bridge model without titin has no memory of the stretch: the bridge distribution returns "
                   f"to its isometric form at the rates f1 + g1 = {p.get('f1', math.nan) + p.get('g1', math.nan):.4g} /s, "
                   "so the force falls back to the isometric force at 9 mm within the decay time given, and nothing "
                   "stays after deactivation (Herzog & Leonard's proposed mechanism, a titin-like element engaged by "
                   "activation, is absent)")
        elif kind == "hill_srs" and p.get("srs_reference", "onset") == "onset":
            why = ("De Groote's SRS element (reference fixed at the onset, no turnover) holds its force "
                   "gamma delta a F_L F_max (gamma delta = 1.6) once stretched past delta, for as long as the muscle "
                   "is active: a lasting force, not the measured enhancement (rfe_ours_N beside rfe_measured_N); "
                   "it is proportional to the activation, so nothing stays after deactivation, and no element is "
                   "engaged by activation")
        elif kind == "hill_srs":
            why = ("the SRS element's force relaxes with its turnover time srs_tau; like the Hill CE it has no memory "
                   "beyond it, and no element is engaged by activation")
        else:
            why = ("a Hill CE's force depends only on its present length, velocity and activation: once the stretch "
                   "stops it is the isometric force at the final length, and the PE is purely elastic")
        return _out("physics", why, **ev)
    if cid == "isometric_force" and kind == "hill_simple":
        return _out("physics", "Hill_simple has no parallel element: at 9 mm it misses the passive force of the "
                    "muscle (6-7 N measured before stimulation) and its CE sits on the descending limb",
                    **c["numbers"])
    if cid == "isometric_force":
        return _out("tolerance", "the isometric forces are predicted from F_max at 0 mm and the kinds' force-length "
                    "width (not fitted at 9 mm)", **c["numbers"])
    if cid == "rms_error":
        rise = res.get("rise_time_90_s", {})
        return _out("seed_gap",
                    "the force rises and falls with the thesis's activation time constants (40 / 70 ms), far faster than "
                    "the slow-twitch soleus (90 % rise times given), and no kind reproduces the force enhancement; the "
                    "worst trials are the long active stretches",
                    also=["physics"], rise_time_90_ours_s=rise.get(m), rise_time_90_measured_s=rise.get("measured"),
                    t_act_s=p.get("t_act"), t_deact_s=p.get("t_deact"), **c["numbers"])
    return {}
