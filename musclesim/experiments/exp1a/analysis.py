"""Experiment 1a (isometric force-length, ramps): numbers and checks from the outcome (``analyse``) and
why a check does not hold (``causes``)."""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from ..base import check
from ..causes import explain
from ..protocol import Outcome
from .config import Exp1aConfig, of, ramp


def _phase(c: Exp1aConfig, t: np.ndarray, label: str) -> tuple[int, int]:
    """Indices of the first and last saved sample inside ramp ``label`` (its end points included)."""
    r = ramp(c, label)
    dt = c.simulation.dt
    t0 = round(r.t_start / dt) * dt
    t1 = t0 + round(r.duration / dt) * dt
    i0 = int(np.searchsorted(t, t0 - 0.5 * dt))
    i1 = int(np.searchsorted(t, t1 + 0.5 * dt)) - 1
    if i1 <= i0:
        raise ValueError(f"ramp {label!r} has fewer than two saved samples; lower output.stride")
    return i0, i1


def analyse(cfg: Mapping[str, Any], outcome: Outcome) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    runs, series = outcome.runs, outcome.series
    c = of(cfg)
    an = c.analysis
    l_opt = c.initial.l_ce_opt
    models = [r["model"] for r in runs]
    res: dict[str, Any] = {"l_ce0_mm": {}, "small_stretch": {}, "shortening": {}, "stretch": {}, "l_ce_range_mm": {}}
    for m in models:
        s = series[m]
        t, F, lce, lm = s["t_s"], s["force_N"], s["l_ce_m"], s["l_mtc_m"]
        i0, i1 = _phase(c, t, "small_stretch")
        seg = F[i0:i1 + 1] - F[i0]
        ipk = int(np.argmax(seg))
        res["l_ce0_mm"][m] = 1e3 * lce[0]
        res["small_stretch"][m] = {
            "l_ce_at_onset_m": lce[i0], "l_ce_minus_l_ce_opt_mm": 1e3 * (lce[i0] - l_opt),
            "force_at_onset_N": F[i0], "peak_rise_N": seg[ipk], "rise_at_end_N": seg[-1],
            "time_to_peak_ms": 1e3 * (t[i0 + ipk] - t[i0]),
        }
        j0, j1 = _phase(c, t, "shorten")
        res["shortening"][m] = {"l_mtc_at_peak_force_m": lm[j0 + int(np.argmax(F[j0:j1 + 1]))],
                                "peak_force_N": float(np.max(F[j0:j1 + 1]))}
        k0, k1 = _phase(c, t, "stretch")
        res["stretch"][m] = {"peak_force_N": float(np.max(F[k0:k1 + 1])), "l_ce_at_end_m": lce[k1]}
        res["l_ce_range_mm"][m] = [1e3 * float(lce.min()), 1e3 * float(lce.max())]

    checks = []
    ss = res["small_stretch"]
    thr = an.positive_response
    checks.append(check(cfg, "small_stretch_in_negative_flank",
                        all(ss[m]["l_ce_at_onset_m"] > l_opt for m in models),
                        "every model's l_CE at the onset of the small stretch exceeds l_CE,opt",
                        l_ce_opt_m=l_opt, l_ce_at_onset_m={m: ss[m]["l_ce_at_onset_m"] for m in models}))
    if "huxley" in models and "hill_expanded_nofv" in models:
        hux, nofv = ss["huxley"]["peak_rise_N"], ss["hill_expanded_nofv"]["peak_rise_N"]
        checks.append(check(cfg, "only_huxley_without_fv", hux > thr and nofv <= thr,
                            f"Huxley's peak force rise during the small stretch > {thr:g} N and "
                            f"Hill_expanded without F_V's <= {thr:g} N",
                            huxley_peak_rise_N=hux, hill_expanded_nofv_peak_rise_N=nofv, threshold_N=thr))
    fv = [m for m in ("hill_expanded", "hill_simple") if m in models]
    if fv:
        checks.append(check(cfg, "hill_fv_positive", all(ss[m]["peak_rise_N"] > thr for m in fv),
                            f"peak force rise during the small stretch > {thr:g} N for {', '.join(fv)}",
                            **{f"{m}_peak_rise_N": ss[m]["peak_rise_N"] for m in fv}, threshold_N=thr))
    others = [m for m in ("hill_expanded", "hill_simple") if m in models]
    if "huxley" in models and others:
        above = an.compare_above_l_mtc
        nums: dict[str, Any] = {"l_mtc_above_m": above}
        holds = True
        Fh, t_h = series["huxley"]["force_N"], series["huxley"]["t_s"]
        j0, j1 = _phase(c, t_h, "shorten")
        sel = np.arange(j0, j1 + 1)
        sel = sel[series["huxley"]["l_mtc_m"][sel] > above]
        for m in others:
            d = Fh[sel] - series[m]["force_N"][sel]
            nums[f"mean_excess_over_{m}_N"] = float(d.mean())
            nums[f"fraction_samples_higher_than_{m}"] = float((d > 0).mean())
            holds &= bool(d.mean() > 0)
        res["contraction_excess_huxley_N"] = {m: nums[f"mean_excess_over_{m}_N"] for m in others}
        checks.append(check(cfg, "huxley_higher_contraction_force", holds,
                            f"mean (Huxley - other) force over the 80 mm/s shortening where l_MTC > {above:g} m is "
                            f"positive for {', '.join(others)}", **nums))
        sim_thr = an.similar_force
        k0, k1 = _phase(c, t_h, "stretch")
        diffs = {m: float(np.max(np.abs(series[m]["force_N"][k0:k1 + 1] - Fh[k0:k1 + 1]))) for m in others}
        res["stretch_max_force_difference_N"] = diffs
        checks.append(check(cfg, "stretch_forces_similar", max(diffs.values()) <= sim_thr,
                            f"max |F_model - F_Huxley| during the 80 mm/s stretch <= {sim_thr:g} N",
                            max_abs_difference_N=diffs, threshold_N=sim_thr))
    if "huxley" in models and "hill_expanded" in models:
        lh, le = series["huxley"]["l_ce_m"], series["hill_expanded"]["l_ce_m"]
        lm = series["huxley"]["l_mtc_m"]
        i_long, i_short = int(np.argmax(lm)), int(np.argmin(lm[lm.size // 4:])) + lm.size // 4
        d_long, d_short = 1e3 * (le[i_long] - lh[i_long]), 1e3 * (le[i_short] - lh[i_short])
        checks.append(check(cfg, "hill_expanded_lce_higher", d_long > 0 and d_short > 0,
                            "Hill_expanded's l_CE exceeds Huxley's at the longest and at the shortest l_MTC of the run",
                            at_longest_l_mtc_m=lm[i_long], diff_at_longest_mm=d_long,
                            at_shortest_l_mtc_m=lm[i_short], diff_at_shortest_mm=d_short))
    return res, checks


# ---- causes of the checks that do not hold (the causes hook; :mod:`.causes`) ----------------------
def causes(cid: str, s: Mapping[str, Any], check: Mapping[str, Any], _all: Mapping[str, Any]) -> dict[str, Any]:
    """Why the Exp 1a check ``cid`` does not hold (the :meth:`~musclesim.experiments.protocol.Protocol.causes` hook)."""
    n = check["numbers"]
    if cid == "stretch_forces_similar":
        thr = n["threshold_N"]
        worst = max(n["max_abs_difference_N"].values())
        return explain("tolerance" if worst <= 3 * thr else "physics",
                    f"'similar' has no number in the thesis; ours is {thr:g} N (of F_max = 1 N) and the largest "
                    f"difference is {worst:.3g} N ({worst / thr:.2g} x it): "
                    + ", ".join(f"{m} {v:.3g} N" for m, v in n["max_abs_difference_N"].items())
                    + " -- Hill_simple has no PE and a rigid tendon, so its stretch force differs most",
                    also=["protocol_reading", "physics"] if worst <= 3 * thr else ["tolerance"], **n)
    if cid == "hill_expanded_lce_higher":
        return explain("physics",
                    f"at the longest length both CEs carry the same static force a F_L F_max against the same tendon, "
                    f"so their lengths coincide ({n['diff_at_longest_mm']:.3g} mm apart); Hill_expanded is higher only "
                    f"where its F-V relation or its a_min floor acts ({n['diff_at_shortest_mm']:.3g} mm at the shortest)",
                    also=["tolerance"], **n)
    return {}
