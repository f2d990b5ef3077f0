"""kirsch1994 (cat soleus impedance): numbers and checks from the outcome (``analyse``) and why a check
does not hold (``causes``)."""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from ..protocol import Outcome
from ..validation_common import explain, kind_of, srs_range_mm, model_check
from .config import of
from .protocol import FIG3_LABELS, data_reference, linear_fit


def _fig3_error(resp: Mapping[str, Any], data: Mapping[str, Any], band: tuple[float, float]) -> dict[str, Any]:
    """RMS relative gain error and RMS phase error (deg) of ``resp`` at the digitised points in ``band``."""
    f = np.array(resp["frequency_Hz"])
    out: dict[str, Any] = {"band_Hz": list(band)}
    for key, ours, fig in (("gain", resp["gain_N_per_mm"], "fig3_gain"), ("phase", resp["phase_deg"], "fig3_phase")):
        x, y = data[fig]["x"], data[fig]["y"]
        m = (x >= band[0]) & (x <= band[1])
        o = np.interp(x[m], f, np.array(ours))
        if key == "gain":
            out["gain_rms_rel"] = float(np.sqrt(np.mean((o / y[m] - 1.0) ** 2)))
            out["gain_mean_ratio"] = float(np.mean(o / y[m]))
        else:
            out["phase_rms_deg"] = float(np.sqrt(np.mean((o - y[m]) ** 2)))
            out["phase_mean_diff_deg"] = float(np.mean(o - y[m]))
        out["n_points"] = int(m.sum())
    return out


def analyse(cfg: Mapping[str, Any], outcome: Outcome) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """``(results, checks)``: every model's numbers beside Kirsch's, and one check per claim and model."""
    from ..cat_soleus_data import kirsch1994 as kirsch_data

    done, models = outcome.context["tasks"], outcome.context["variants"]
    c = of(cfg)
    p, f3, crit = c.perturbation, c.figure3, c.criteria
    lo = c.identification.fit_low_Hz
    data = kirsch_data()
    ref = data_reference()
    forces = c.operating.forces_N
    near5 = min(forces, key=lambda F: abs(F - 5.0))
    res: dict[str, Any] = {"impedance": {}, "frequency_response": {}, "fig3_response": {}, "fig3_error": {},
                           "slopes": {}, "kirsch_soleus": ref, "wall_seconds": outcome.context["wall_seconds"],
                           "perturbation": {"amplitude_mm": p.amplitude_mm, "bandwidth_Hz": p.bandwidth_Hz,
                                            "fit_band_Hz": [lo, p.bandwidth_Hz]}}
    checks = []
    cols = ("frequency_Hz", "gain_N_per_mm", "phase_deg", "coherence")
    for m in models:
        rows = [done[f"{m}/fig12/{F:g}N"] for F in forces]
        imp = {"force_N": [r["force_N"] for r in rows], "nominal_force_N": list(forces),
               "activation": [r["activation"] for r in rows], "K_N_per_mm": [r["K_N_per_mm"] for r in rows],
               "B_Ns_per_mm": [r["B_Ns_per_mm"] for r in rows], "vaf": [r["vaf"] for r in rows],
               "vaf_full": [r["vaf_full"] for r in rows]}
        res["impedance"][m] = imp
        r5 = done[f"{m}/fig12/{near5:g}N"]
        res["frequency_response"][m] = {**{c: r5[c] for c in cols}, "force_N": r5["force_N"],
                                        "nominal_force_N": near5, "amplitude_mm": r5["amplitude_mm"],
                                        "bandwidth_Hz": r5["bandwidth_Hz"]}
        kf, bf = linear_fit(imp["force_N"], imp["K_N_per_mm"]), linear_fit(imp["force_N"], imp["B_Ns_per_mm"])
        res["slopes"][m] = {"K": kf, "B": bf}
        res["fig3_response"][m], res["fig3_error"][m] = {}, {}
        for bw in f3.bandwidths_Hz:
            r = done[f"{m}/fig3_{bw:g}Hz/{f3.force_N:g}N"]
            label = FIG3_LABELS.get(bw, f"{bw:g}Hz")
            res["fig3_response"][m][label] = {**{c: r[c] for c in cols}, "force_N": r["force_N"], "K_N_per_mm": r["K_N_per_mm"],
                                              "B_Ns_per_mm": r["B_Ns_per_mm"], "vaf": r["vaf"]}
            if label in data["fig3_gain"]:
                fig = {k: data[k][label] for k in ("fig3_gain", "fig3_phase")}
                res["fig3_error"][m][label] = _fig3_error(res["fig3_response"][m][label], fig, (lo, bw))
        # ---- checks, per model ----
        tol = crit.slope_rel_tol
        checks.append(model_check(cfg, "k_linear_in_force", m, kf["r2"] >= crit.r2_min,
                                  f"R^2 of the line K(F) >= {crit.r2_min:g}", r2=kf["r2"], kirsch_r2=ref["K"]["r2"]))
        for key, q in (("k_slope", "K"), ("b_slope", "B")):
            ratio = res["slopes"][m][q]["slope"] / ref[q]["slope"]
            checks.append(model_check(cfg, key, m, abs(ratio - 1.0) <= tol,
                                      f"|slope / Kirsch's - 1| <= {tol:g}", slope_per_mm=res["slopes"][m][q]["slope"],
                                      kirsch_slope_per_mm=ref[q]["slope"], ratio=ratio))
        fr = np.array(res["frequency_response"][m]["frequency_Hz"])
        band = (fr >= lo) & (fr <= p.bandwidth_Hz)
        ph = np.array(res["frequency_response"][m]["phase_deg"])[band]
        checks.append(model_check(cfg, "phase_positive", m, bool(np.all(ph > 0)),
                                  f"phase > 0 at every frequency in {lo:g}-{p.bandwidth_Hz:g} Hz, at {near5:g} N",
                                  min_phase_deg=float(ph.min()), max_phase_deg=float(ph.max())))
        errs = res["fig3_error"][m]
        if errs:
            g = {k: v["gain_rms_rel"] for k, v in errs.items()}
            ph3 = {k: v["phase_rms_deg"] for k, v in errs.items()}
            checks.append(model_check(cfg, "gain_fig3", m, max(g.values()) <= crit.gain_rel_tol,
                                      f"RMS relative gain error <= {crit.gain_rel_tol:g} on every Fig. 3 curve "
                                      f"({lo:g} Hz to its bandwidth)", gain_rms_rel=g,
                                      gain_mean_ratio={k: v["gain_mean_ratio"] for k, v in errs.items()}))
            checks.append(model_check(cfg, "phase_fig3", m, max(ph3.values()) <= crit.phase_tol_deg,
                                      f"RMS phase error <= {crit.phase_tol_deg:g} deg on every Fig. 3 curve",
                                      phase_rms_deg=ph3,
                                      phase_mean_diff_deg={k: v["phase_mean_diff_deg"] for k, v in errs.items()}))
    return res, checks


# ---- causes of the checks that do not hold (the causes hook) -------------------------------------
def causes(cid: str, s: Mapping[str, Any], c: Mapping[str, Any], _all: Any) -> dict[str, Any]:
    """Rules for the Kirsch et al. 1994 checks."""
    m = c.get("model")
    if m is None:
        return {}
    res = s["results"]
    p = s["parameters"]["muscles"].get(m, {})
    kind = kind_of(s, m)
    ref = res["kirsch_soleus"]
    amp = res["perturbation"]["amplitude_mm"]
    sl = res["slopes"][m]
    n = {"K_slope_ours": sl["K"]["slope"], "K_slope_kirsch": ref["K"]["slope"],
         "B_slope_ours": sl["B"]["slope"], "B_slope_kirsch": ref["B"]["slope"]}
    if kind in ("huxley", "huxley_thesis", "huxley_dm"):
        rng = srs_range_mm(p)
        k5 = 2.0 * 5.0 / rng
        if cid in ("k_slope", "gain_fig3", "phase_fig3"):
            return explain("physics",
                        f"the Huxley CE's stiffness is that of its bound bridges, 2 F / (lambda h) = {k5:.3g} N/mm at 5 N "
                        f"with lambda h = {rng:.3g} mm of MTC length; a {amp:g} mm perturbation is {amp / rng:.2g} x that "
                        "range, so bridges detach and re-attach within every excursion and the force grows less than "
                        "the bridges' stiffness (the SRS 'yields'); the thesis's rates and h are not cat soleus values",
                        also=["seed_gap"], srs_range_mm=rng, amplitude_mm=amp, bridge_stiffness_at_5N_N_per_mm=k5,
                        **n, **({k: v for k, v in c["numbers"].items()} if cid != "k_slope" else {}))
        if cid == "b_slope":
            return explain("physics", "the Huxley CE's damping comes from the attachment/detachment rates (the thesis's "
                        "defaults, not cat soleus values): bridge turnover at ~1/(f1 + g1) s converts stiffness into "
                        "damping", also=["seed_gap"], **n)
    if kind == "hill_simple" and cid in ("k_linear_in_force", "k_slope", "b_slope", "gain_fig3", "phase_fig3"):
        return explain("physics",
                    "Hill_simple has a rigid tendon and no parallel element: at the optimal length its CE's only "
                    "length dependence, a F_max F_L', is zero, so it is a pure force-velocity damper (phase near 90 deg); "
                    "its K is noise about zero and its B is the F-V slope at v = 0", **n,
                    **({"phase_numbers": c["numbers"]} if cid.startswith("phase") else {}))
    if kind == "hill_expanded" and cid in ("k_slope", "b_slope", "gain_fig3", "phase_fig3", "k_linear_in_force"):
        return explain("physics",
                    "the Hill CE has no stiffness of its own at the optimal length (a F_max F_L' = 0): its force-velocity "
                    "slope at v = 0 is a damper (the thesis's V_sh, V_er with v_max 4.5 l_opt/s), and in series with the "
                    "tendon that damper shows an apparent stiffness k_SE w^2 B^2 / (k_SE^2 + w^2 B^2); K, B and the "
                    "phase are those of that series pair, not of cross-bridges", also=["seed_gap"], **n)
    if kind == "hill_srs" and cid in ("k_slope", "b_slope", "gain_fig3", "phase_fig3", "k_linear_in_force"):
        g = p.get("srs_gamma", float("nan"))
        k5 = g * 5.0 / (1e3 * p["l_ce_opt"]) if p else float("nan")
        return explain("physics",
                    f"the SRS element adds gamma a F_L F_max / l_ce_opt = {k5:.3g} N/mm at 5 N (gamma = {g:g}, De Groote "
                    "et al.'s fibre-level value) that does not yield within the perturbation, in series with the tendon: "
                    "far stiffer and less damped than the soleus", also=["seed_gap"], srs_stiffness_at_5N_N_per_mm=k5, **n)
    if cid == "phase_positive":
        return explain("physics", "the identified phase falls below 0 in the band: force lags length", **c["numbers"])
    return {}
