"""Experiment 1b (short-range stiffness): numbers and checks from the outcome (``analyse``) and why a
check does not hold (``causes``)."""

from __future__ import annotations

from typing import Any, Mapping
import math

import numpy as np

from ..base import check
from ..causes import explain
from ..fit import fit_kb, segment_increments
from ..protocol import Outcome
from .. import srs_compare
from .config import of
from .protocol import _stretch, run


def analyse(cfg: Mapping[str, Any], outcome: Outcome) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """Results and checks, with the Hill-side controls of ``[hill_controls]`` (:mod:`.hill_controls`)."""
    res, checks = _analyse(cfg, outcome)
    from ..hill_controls import attach
    hc = attach(cfg, outcome, checks, run=run, analyse=_analyse)
    if hc is not None:
        res["hill_controls"] = hc
    return res, checks


def _analyse(cfg: Mapping[str, Any], outcome: Outcome) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    runs, series = outcome.runs, outcome.series
    c = of(cfg)
    nseg = c.analysis.n_segments
    models = list(dict.fromkeys(r["model"] for r in runs))
    vel = sorted({r["velocity_m_per_s"] for r in runs})
    res: dict[str, Any] = {"velocities_mm_per_s": [1e3 * v for v in vel], "stiffness_N_per_m": {},
                           "damping_Ns_per_m": {}, "fit_rms_residual_N": {}, "peak_stiffness_N_per_m": {},
                           "peak_stiffness_segment": {}, "peak_damping_Ns_per_m": {}, "peak_damping_segment": {},
                           "ce_stiffness_at_onset_N_per_m": {}, "force_at_onset_N": {}}
    contrib: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for m in models:
        mr = sorted((r for r in runs if r["model"] == m), key=lambda r: r["velocity_m_per_s"])
        DL, DV, DF = [], [], []
        for r in mr:
            _, l, F, dv = _stretch(c, r, series[r["id"]])
            a, b_, c_ = segment_increments(l, F, dv, nseg, c.analysis.edge_frames)
            DL.append(a), DV.append(b_), DF.append(c_)
        DL, DV, DF = np.array(DL), np.array(DV), np.array(DF)
        k, b, rms = fit_kb(DL, DV, DF)
        contrib[m] = (np.abs(k[None, :] * DL), np.abs(b[None, :] * DV))
        # the other reading of 2.3.2: increments accumulated from the start of segment 0 (edge_frames
        # after the onset) instead of over each segment -- reported beside the main reading
        DLc, DFc = np.cumsum(DL, axis=1), np.cumsum(DF, axis=1)
        kc, bc, _ = fit_kb(DLc, DV, DFc)
        res.setdefault("onset_referenced", {"stiffness_N_per_m": {}, "damping_Ns_per_m": {}})
        res["onset_referenced"]["stiffness_N_per_m"][m] = kc
        res["onset_referenced"]["damping_Ns_per_m"][m] = bc
        res.setdefault("segment_force_increments_N", {})[m] = DF
        res["stiffness_N_per_m"][m] = k
        res["damping_Ns_per_m"][m] = b
        res["fit_rms_residual_N"][m] = float(np.sqrt(np.mean(rms ** 2)))
        res["peak_stiffness_N_per_m"][m] = float(k.max())
        res["peak_stiffness_segment"][m] = int(k.argmax())
        res["peak_damping_Ns_per_m"][m] = float(b.max())
        res["peak_damping_segment"][m] = int(b.argmax())
        s0 = series[mr[0]["id"]]
        i0 = int(np.argmin(np.abs(s0["t_s"] - c.small_stretch.t_start)))
        res["ce_stiffness_at_onset_N_per_m"][m] = float(s0["stiffness_N_per_m"][i0])
        res["force_at_onset_N"][m] = float(s0["force_N"][i0])
        # F_SE - F_CE - F_PE at the onset: ~1e-15 N where the equilibrium is enforced every step;
        # the drift of a scheme that integrates the velocity equation without correction
        res.setdefault("equilibrium_residual_at_onset_N", {})[m] = float(
            s0["f_se_N"][i0] - s0["f_ce_N"][i0] - s0["f_pe_N"][i0])

    checks = []
    seg_len = c.small_stretch.length / nseg
    if "huxley" in models:
        res["peak_stiffness_huxley"] = res["peak_stiffness_N_per_m"]["huxley"]
        res["peak_damping_huxley"] = res["peak_damping_Ns_per_m"]["huxley"]
    if "hill_expanded" in models:
        res["peak_stiffness_hill_expanded"] = res["peak_stiffness_N_per_m"]["hill_expanded"]
        res["peak_damping_hill_expanded"] = res["peak_damping_Ns_per_m"]["hill_expanded"]
    if "huxley_thesis" in models and "hill_expanded" in models:  # the thesis's numerics as a control
        ke = res["stiffness_N_per_m"]["hill_expanded"]
        kt = res["stiffness_N_per_m"]["huxley_thesis"]
        res["stiffness_ratio_huxley_thesis"] = float(kt.max() / ke.max()) if ke.max() > 0 else None
    if "huxley" in models and "hill_expanded" in models:
        kh, ke = res["stiffness_N_per_m"]["huxley"], res["stiffness_N_per_m"]["hill_expanded"]
        bh, be = res["damping_Ns_per_m"]["huxley"], res["damping_Ns_per_m"]["hill_expanded"]
        res["stiffness_ratio"] = float(kh.max() / ke.max()) if ke.max() > 0 else None
        oc = res["onset_referenced"]["stiffness_N_per_m"]
        res["onset_referenced"]["stiffness_ratio"] = float(oc["huxley"].max() / oc["hill_expanded"].max())
        res["damping_ratio"] = float(bh.max() / be.max()) if be.max() > 0 else None
        higher = kh > ke
        n_srs = int(np.argmin(higher)) if not higher.all() else nseg
        res["srs_segments"] = n_srs
        res["srs_duration_ms"] = [1e3 * n_srs * seg_len / max(vel), 1e3 * n_srs * seg_len / min(vel)]
        checks.append(check(cfg, "huxley_peak_stiffness_higher", kh.max() > ke.max(),
                            "max over segments of Huxley's k > Hill_expanded's",
                            huxley_N_per_m=kh.max(), hill_expanded_N_per_m=ke.max()))
        checks.append(check(cfg, "hill_expanded_peak_delayed", int(ke.argmax()) > int(kh.argmax()),
                            "segment of Hill_expanded's peak k comes after Huxley's",
                            huxley_segment=int(kh.argmax()), hill_expanded_segment=int(ke.argmax())))
        checks.append(check(cfg, "huxley_first_segment_damping_higher", bh[0] > be[0],
                            "b in segment 0: Huxley > Hill_expanded",
                            huxley_Ns_per_m=bh[0], hill_expanded_Ns_per_m=be[0]))
        exp_lo, exp_hi = c.analysis.srs_experimental_ms[:2]
        d_lo, d_hi = res["srs_duration_ms"]
        checks.append(check(cfg, "srs_duration_consistent", n_srs > 0 and d_lo <= exp_hi and exp_lo <= d_hi,
                            "Huxley's k exceeds Hill_expanded's in the first N segments (N > 0); N segments last "
                            f"N*{1e3 * seg_len:g} mm / v over the velocities; that range overlaps the experimental "
                            f"[{exp_lo:g}, {exp_hi:g}] ms",
                            n_segments=n_srs, duration_ms=[d_lo, d_hi], experimental_ms=[exp_lo, exp_hi]))
    if "huxley" in models:
        bh = res["damping_Ns_per_m"]["huxley"]
        later = bh[1:min(5, nseg)]
        checks.append(check(cfg, "huxley_damping_drops", later.size > 0 and bool((later < 0).any()),
                            "Huxley's b is negative in at least one of segments 1-4",
                            huxley_b_segments_1_to_4_Ns_per_m=later))
        ks, bs = contrib["huxley"]
        n_peak = max(res.get("srs_segments", 0), res["peak_stiffness_segment"]["huxley"] + 1, 1)
        share = float(ks[:, :n_peak].sum() / (ks[:, :n_peak].sum() + bs[:, :n_peak].sum()))
        res["huxley_stiffness_share_srs"] = share
        checks.append(check(cfg, "srs_is_stiffness", share > 0.5,
                            f"over Huxley's first {n_peak} segment(s) (the stiffness peak) and all velocities, "
                            "sum |k dl| / (sum |k dl| + sum |b dv|) > 0.5", stiffness_share=share,
                            segments=n_peak))
    if "hill_simple" in models:
        ks_, bs_ = res["stiffness_N_per_m"]["hill_simple"], res["damping_Ns_per_m"]["hill_simple"]
        checks.append(check(cfg, "hill_simple_negative_stiffness", bool((ks_ < 0).all()),
                            "Hill_simple's k < 0 in every segment", max_k_N_per_m=ks_.max(),
                            n_negative=int((ks_ < 0).sum()), n_segments=nseg))
        checks.append(check(cfg, "hill_simple_negative_damping", bool((bs_ < 0).all()),
                            "Hill_simple's b < 0 in every segment", max_b_Ns_per_m=bs_.max(),
                            n_negative=int((bs_ < 0).sum()), n_segments=nseg))
    res["augmented_vs_intrinsic"] = srs_compare.exp1b(cfg, res)  # hill_srs beside Huxley (None without it)
    return res, checks


# ---- causes of the checks that do not hold (the causes hook; :mod:`.causes`) ----------------------
def _dyn_at(dyn: Mapping[str, Any], model: str, level: str, f_hz: float) -> float | None:
    """Re K (N/m) of ``model`` at ``level``, log-interpolated in frequency."""
    d = dyn.get("dynamic_stiffness", {}).get(model, {}).get(level)
    if not d:
        return None
    f, k = d["frequency_Hz"], d["stiffness_N_per_m"]
    x = math.log(f_hz)
    for i in range(len(f) - 1):
        a, b = math.log(f[i]), math.log(f[i + 1])
        if a <= x <= b:
            return k[i] + (k[i + 1] - k[i]) * (x - a) / (b - a)
    return None


def causes(cid: str, s: Mapping[str, Any], check: Mapping[str, Any], allsum: Mapping[str, Any]) -> dict[str, Any]:
    """Why the Exp 1b check ``cid`` does not hold (the :meth:`~musclesim.experiments.protocol.Protocol.causes` hook)."""
    res, c = s["results"], of(s["parameters"]["config"])
    ss = c.small_stretch
    nseg = c.analysis.n_segments
    seg_mm = 1e3 * ss.length / nseg
    vel = ss.velocities
    seg_ms = [1e3 * ss.length / nseg / v for v in (max(vel), min(vel))]
    dyn = allsum.get("exp1b_dynamic", {}).get("results", {})
    ev: dict[str, Any] = {"segment_duration_ms": seg_ms,
                          "peak_stiffness_N_per_m": res.get("peak_stiffness_N_per_m"),
                          "stiffness_segment0_N_per_m": {m: k[0] for m, k in res.get("stiffness_N_per_m", {}).items()}}
    if dyn:
        # a segment of duration T sees roughly the frequency 1 / (2 T) (half a period of loading)
        f_seg = [1e3 / (2.0 * t) for t in seg_ms]
        ev["dynamic_frequency_of_a_segment_Hz"] = f_seg
        ev["re_K_at_segment_frequency_N_per_m"] = {
            f"{m}_{lev}": [_dyn_at(dyn, m, lev, f) for f in f_seg]
            for m in ("huxley", "hill_expanded") for lev in ("ce", "mtc")}
        ev["huxley_srs_limit_N_per_m"] = dyn.get("srs_limit_at_operating_point_N_per_m", {}).get("huxley")
        ev["hill_expanded_mtc_at_2kHz_N_per_m"] = (dyn["dynamic_stiffness"].get("hill_expanded", {})
                                                   .get("mtc", {}).get("stiffness_N_per_m", [None])[-1])
    dyn_txt = ""
    if dyn and ev.get("huxley_srs_limit_N_per_m"):
        k = ev["re_K_at_segment_frequency_N_per_m"]
        dyn_txt = (f"; at roughly the segments' time scale ({ev['dynamic_frequency_of_a_segment_Hz'][1]:.0f}-"
                   f"{ev['dynamic_frequency_of_a_segment_Hz'][0]:.0f} Hz) Huxley's CE stiffness is "
                   f"{k['huxley_ce'][1]:.0f}-{k['huxley_ce'][0]:.0f} N/m against its SRS "
                   f"{ev['huxley_srs_limit_N_per_m']:.0f} N/m (the bridges turn over within a segment; its MTC "
                   f"{k['huxley_mtc'][1]:.0f}-{k['huxley_mtc'][0]:.0f} N/m with the tendon), while "
                   f"Hill_expanded's MTC is {k['hill_expanded_mtc'][1]:.0f}-{k['hill_expanded_mtc'][0]:.0f} N/m: "
                   f"its F-V damper is locked and the tendon ({ev['hill_expanded_mtc_at_2kHz_N_per_m']:.0f} N/m) "
                   f"carries the stretch; the per-segment fit reads that as stiffness")
    elif not dyn:
        dyn_txt = "; run exp1b_dynamic (or thesis) for the dynamic-stiffness evidence"
    pk = res.get("peak_stiffness_N_per_m", {})
    head = (f"Huxley's peak segment stiffness is {pk['huxley']:.3g} N/m (segment "
            f"{res['peak_stiffness_segment']['huxley']}), Hill_expanded's {pk['hill_expanded']:.3g} N/m (segment "
            f"{res['peak_stiffness_segment']['hill_expanded']})") if {"huxley", "hill_expanded"} <= set(pk) else ""
    if dyn and "hill_expanded" in dyn.get("fl_slope_stiffness_N_per_m", {}):
        ev["hill_expanded_ce_fl_slope_N_per_m"] = dyn["fl_slope_stiffness_N_per_m"]["hill_expanded"]
        dyn_txt += (f"; Hill_expanded's CE alone has only its F_L slope "
                    f"{ev['hill_expanded_ce_fl_slope_N_per_m']:.3g} N/m at every frequency")
    if cid in ("huxley_peak_stiffness_higher", "hill_expanded_peak_delayed", "srs_is_stiffness"):
        return explain("physics", head + dyn_txt, also=["protocol_reading"], **ev, **check["numbers"])
    if cid == "huxley_first_segment_damping_higher":
        return explain("physics", "in segment 0 Hill_expanded's F-V damper, seen through the tendon, gives the larger "
                    "b; Huxley's cross-bridge viscosity is smaller" + dyn_txt, also=["protocol_reading"],
                    **ev, **check["numbers"])
    if cid == "huxley_damping_drops":
        b_min = None
        if dyn:
            b_min = min(min(d["damping_Ns_per_m"]) for d in dyn["dynamic_stiffness"].get("huxley", {}).values())
        return explain("physics",
                    "a linear Huxley CE is passive: its damping Im K / w is positive at every frequency"
                    + (f" (smallest {b_min:.3g} N s/m over 1 Hz - 2 kHz, CE and MTC)" if b_min is not None else "")
                    + ", and the fitted b in segments 1-4 stays positive; a negative b needs a nonlinear or "
                    "non-stationary reading of the regression", also=["protocol_reading"],
                    huxley_min_dynamic_damping_Ns_per_m=b_min, **ev, **check["numbers"])
    if cid == "srs_duration_consistent":
        lo, hi = (5 * seg_mm / (1e3 * max(vel)) * 1e3, 5 * seg_mm / (1e3 * min(vel)) * 1e3)
        n = check["numbers"].get("n_segments")
        return explain("physics" if not n else "seed_inconsistent",
                    (f"Huxley's segment stiffness exceeds Hill_expanded's in {n} segments, so there is no SRS "
                     f"duration to compare ({head}; see huxley_peak_stiffness_higher); " if not n else "")
                    + f"besides, the thesis's 23-50 ms is 5 segments x {seg_mm:g} mm / v over v = {1e3 * min(vel):g}-"
                    f"{1e3 * max(vel):g} mm/s = {lo:.1f}-{hi:.1f} ms: the segment count converted by the stretch "
                    f"velocities, not a measured duration",
                    also=["seed_inconsistent"] if not n else ["physics"], five_segments_ms=[lo, hi], **ev,
                    **check["numbers"])
    if cid.startswith("hill_simple_negative"):
        return explain("protocol_reading", "Hill_simple's sign depends on which samples a segment includes (its rigid "
                    "tendon puts the F-V step into the first segment)", **ev, **check["numbers"])
    return {}
