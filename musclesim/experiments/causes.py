"""Why a published conclusion does not hold: a ``cause`` and the ``evidence`` behind it, per check.

:func:`annotate` gives every check that does not hold in a set of scenario summaries

* ``cause`` -- one of :data:`CAUSES`:
  ``physics`` (the models, implemented as the thesis states them, cannot do what is claimed),
  ``seed_gap`` (the claim hinges on a value the sources do not give; our choice decides it),
  ``seed_inconsistent`` (the thesis's own numbers contradict each other or the claim),
  ``protocol_reading`` (the verdict depends on how an ambiguous protocol or criterion is read),
  ``numerics`` (discretisation or solver behaviour), ``tolerance`` (within reach of the agreement
  band we chose);
* ``also`` -- further causes that contribute (may be empty);
* ``evidence`` -- the numbers behind it, taken from the analyses (the Exp 2 stability bound, the
  dynamic stiffness of ``exp1b_dynamic``, the published values themselves);
* ``why`` -- one sentence built from those numbers.

Rules are per (protocol, check id); each reads only summaries (``results``, ``thesis``,
``parameters``), so a report can be re-annotated without simulating. A failing check without a rule
gets ``cause`` None and is listed by :func:`unexplained`. Evidence from another scenario
(``exp1b_dynamic`` for Exp 1b) is used when that scenario is among the summaries (``run thesis``).
"""

from __future__ import annotations

import math
from typing import Any, Callable, Mapping

from . import validation_causes

__all__ = ["CAUSES", "annotate", "unexplained", "implied_percentages", "RULES", "on_bound", "below_bound"]

CAUSES = ("physics", "seed_gap", "seed_inconsistent", "protocol_reading", "numerics", "tolerance")

Rule = Callable[[str, Mapping[str, Any], Mapping[str, Any], Mapping[str, Mapping[str, Any]]], dict[str, Any]]


def _r(x: Any, n: int = 4) -> Any:
    if isinstance(x, float):
        return float(f"{x:.{n}g}") if math.isfinite(x) else None
    if isinstance(x, Mapping):
        return {k: _r(v, n) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_r(v, n) for v in x]
    return x


def _out(cause: str, why: str, also: list[str] | None = None, **evidence: Any) -> dict[str, Any]:
    assert cause in CAUSES and all(a in CAUSES for a in (also or []))
    return {"cause": cause, "also": list(also or []), "why": why, "evidence": _r(evidence)}


# ---- the thesis's own arithmetic (Exp 2) --------------------------------------------------------------
def implied_percentages(thesis: Mapping[str, Mapping[str, Any]], base: str = "high_positive") -> dict[str, Any]:
    """Published "Huxley x % less than M in region r" implied by the other published values:
    ``1 - (1 - L_base)(1 + H_r)/(1 + M_r)`` from Huxley's ``L_base`` % less in ``base`` and the
    published increases ``H_r`` (Huxley) and ``M_r`` (model M) from ``base`` to ``r``. Returns
    ``{key: {"printed": v, "implied": w}}`` for every printed key the others determine."""
    out = {}
    for key, e in thesis.items():
        if not key.startswith("huxley_less_than_") or key.endswith(f"_{base}_pct"):
            continue
        rest = key[len("huxley_less_than_"):-len("_pct")]
        for m in ("hill_expanded", "hill_simple"):
            if not rest.startswith(m + "_"):
                continue
            r = rest[len(m) + 1:]
            lb = thesis.get(f"huxley_less_than_{m}_{base}_pct")
            hr = thesis.get(f"huxley_more_{r}_vs_{base}_pct")
            mr = thesis.get(f"{m}_more_{r}_vs_{base}_pct")
            if lb and hr and mr:
                implied = 100.0 * (1.0 - (1.0 - lb["value"] / 100.0) * (1.0 + hr["value"] / 100.0)
                                   / (1.0 + mr["value"] / 100.0))
                out[key] = {"printed": e["value"], "implied": implied}
    return out


# ---- Exp 2 ----------------------------------------------------------------------------------------------
def _bound_evidence(res: Mapping[str, Any]) -> dict[str, Any]:
    return {"threshold": res["min_excitation"], "static_bound": res.get("stability_bound"),
            "on_bound_within_tolerance": res.get("stability_bound_agrees")}


def on_bound(res: Mapping[str, Any], models: list[str]) -> dict[str, Any]:
    """How many thresholds sit on their static bound (within the search tolerance), counting only
    (model, region) pairs that have a threshold: ``simulation`` (``min_excitation``) and ``stable``
    (``stable_threshold``), each ``{"on", "n"}``; ``none_both``: pairs where neither the
    simulation's threshold nor the bound exists (not counted as agreeing)."""
    tol = float(res.get("tolerance") or 0.0)
    bound = res.get("stability_bound", {})
    out: dict[str, Any] = {}
    for name, key in (("simulation", "min_excitation"), ("stable", "stable_threshold")):
        thr = res.get(key, {})
        n = on = 0
        for m in models:
            for r, t in thr.get(m, {}).items():
                if t is None:
                    continue
                n += 1
                b = bound.get(m, {}).get(r)
                on += b is not None and abs(t - b) <= tol + 1e-12
        out[name] = {"on": on, "n": n}
    out["none_both"] = sum(res["min_excitation"][m][r] is None and bound.get(m, {}).get(r) is None
                           for m in models for r in res["min_excitation"].get(m, {}))
    return out


def below_bound(res: Mapping[str, Any], models: list[str]) -> dict[str, dict[str, list[float]]]:
    """``{model: {region: [threshold, bound]}}`` of the published thresholds (``stable_threshold``
    where the linear verdict ran) more than the search tolerance below their static bound, or
    reached where the bound is none <= 1."""
    tol = float(res.get("tolerance") or 0.0)
    thr = res.get(res.get("published_threshold", "min_excitation")) or res["min_excitation"]
    bound = res.get("stability_bound", {})
    out: dict[str, dict[str, list[float]]] = {}
    for m in models:
        for r, t in thr.get(m, {}).items():
            b = bound.get(m, {}).get(r, math.nan)
            if t is not None and (b is None or t < b - tol - 1e-12):
                out.setdefault(m, {})[r] = [t, b]
    return out


def _below_text(below: Mapping[str, Mapping[str, list[Any]]], tol: Any,
                controls: Mapping[str, Mapping[str, list[Any]]] | None = None, linear: bool = False) -> str:
    """The sentence on thresholds below their static bound: ``below`` of the thesis's models, and
    ``controls`` (the control variants' own, :func:`below_bound`) named apart, so that "no model"
    is never said beside a control below its bound."""
    pairs = lambda d: "; ".join(f"{m} {r} {t:.4g} vs bound {'none' if b is None else f'{b:.4g}'}"  # noqa: E731
                                for m, row in d.items() for r, (t, b) in row.items())
    if not below:
        txt = (f"no published threshold of the thesis's models lies more than the tolerance {tol} below its static "
               f"bound: none of them needs less co-contraction than the bound")
    else:
        txt = ("these published thresholds lie below their static bound (the static stiffness is negative there"
               + ("; the linear verdict with the muscle states is stable" if linear else
                  "; no linear verdict ran: the simulation's threshold may be a horizon effect") + "): " + pairs(below))
    if controls:
        txt += ("; of the controls, " + pairs(controls) + " lie below it (their bound rows say why: a stiffness the "
                "bound leaves out, a horizon effect, or a marginal linear verdict)")
    return txt


def _exp2(cid: str, s: Mapping[str, Any], check: Mapping[str, Any], _all: Mapping[str, Any]) -> dict[str, Any]:
    res = s["results"]
    det = res.get("stability_bound_detail", {})
    # the thresholds the published checks use: stable_threshold where the linear verdict ran
    mx = res.get(res.get("published_threshold", "min_excitation")) or res["min_excitation"]
    models = list(mx)
    tol = res.get("tolerance")
    # (the published checks are about the thesis's models; a control such as huxley_thesis runs beside)
    from .variants import published

    below = below_bound(res, published(models))
    below_ctl = below_bound(res, [m for m in models if m not in published(models)])

    on = on_bound(res, published(list(mx)))
    on_txt = (f"{on['simulation']['on']} of the {on['simulation']['n']} simulation thresholds (regions with a "
              f"threshold <= 1) sit on their static bound within the search tolerance {tol}")
    if "stable_threshold" in res:
        on_txt += (f", {on['stable']['on']} of the {on['stable']['n']} linear-and-simulation stable_thresholds do, "
                   f"and in {on['none_both']} regions neither the bound nor a threshold is reached")
    if cid == "huxley_lower_than_hill":
        pairs = {m: {r: [res["stability_bound"]["huxley"][r], res["stability_bound"][m][r]]
                     for r in mx[m] if res["stability_bound"][m][r] is not None}
                 for m in models if m != "huxley"} if "stability_bound" in res else {}
        diff = {m: max((abs(h - x) for h, x in per.values()), default=None) for m, per in pairs.items()}
        return _out("physics",
                    "the static force of every model is a F_L F_max, so Huxley and the Hill models share one static "
                    "stiffness bound per region (largest bound difference from Huxley's: "
                    + ", ".join(f"{m} {v:.4f}" for m, v in diff.items() if v is not None)
                    + f"; Hill_simple's rigid tendon makes its own), and {on_txt}: " + _below_text(below, tol, below_ctl, "stable_threshold" in res),
                    **_bound_evidence(res), huxley_vs_hill_bound=pairs, tolerance=tol, below_bound=below,
                    controls_below_bound=below_ctl)
    dyn = _all.get("exp1b_dynamic", {}).get("results", {})
    turnover, dyn_ev = "", {}
    if dyn.get("dynamic_stiffness", {}).get("huxley"):
        d = dyn["dynamic_stiffness"]["huxley"]["ce"]
        dyn_ev = {"exp1b_dynamic_huxley_ce_re_K_lowest_frequency_N_per_m": d["stiffness_N_per_m"][0],
                  "exp1b_dynamic_huxley_ce_fl_slope_N_per_m": dyn["fl_slope_stiffness_N_per_m"]["huxley"],
                  "exp1b_dynamic_huxley_ce_re_K_top_frequency_N_per_m": d["stiffness_N_per_m"][-1]}
        turnover = (f" (exp1b_dynamic: Huxley's CE Re K is {d['stiffness_N_per_m'][0]:.3g} N/m at "
                    f"{d['frequency_Hz'][0]:g} Hz, near its F_L slope {dyn['fl_slope_stiffness_N_per_m']['huxley']:.3g} "
                    f"N/m, and reaches {d['stiffness_N_per_m'][-1]:.3g} N/m only at {d['frequency_Hz'][-1]:g} Hz)")
    if cid == "huxley_stabilises_all":
        neg = {r: d["lambda_min_at_1"] for r, d in det.get("huxley", {}).items() if d["bound"] is None}
        # the control with the thesis's numerics: where it "stabilises" what huxley cannot
        ctl = mx.get("huxley_thesis", {})
        extra = [r for r in neg if ctl.get(r) is not None]
        ctl_txt, ctl_ev, also = "", {}, []
        if extra:
            also = ["numerics"]
            ctl_ev = {"huxley_thesis_min_excitation": ctl}
            saw = res.get("huxley_thesis_sawtooth")
            if saw:
                from .sawtooth import describe as saw_text
                mech = ": " + saw_text(saw) + " -- a spurious position stiffness that traps the ball statically"
                ctl_ev["huxley_thesis_sawtooth"] = {"region": saw.get("region"), "summary": saw["summary"],
                                                    "continuum": saw["continuum"]}
            else:
                mech = " (its static force vs length was not measured in this run: analysis.sawtooth)"
            ctl_txt = ("; the thesis's result is reproduced by its numerics: the huxley_thesis control (random bins, "
                       "forward Euler, no drift correction) passes the criterion in " + ", ".join(extra) + mech)
        return _out("physics",
                    "in the regions Huxley does not stabilise the net joint stiffness is negative even at full "
                    "activation (lambda_min at a = 1: " + ", ".join(f"{r} {v:.3g} N m/rad" for r, v in neg.items())
                    + "), so the upright arm diverges whatever the damping; "
                    "stabilising there would need a static stiffness above the F_L slope, which a Huxley CE "
                    "does not have once its bridges turn over" + turnover + ctl_txt, also,
                    lambda_min_at_full_activation_N_m_per_rad=neg, **_bound_evidence(res), **dyn_ev, **ctl_ev)
    if cid in ("hill_expanded_stable_regions", "hill_simple_stable_regions"):
        m = cid[:-len("_stable_regions")]
        b = {r: d["bound"] for r, d in det.get(m, {}).items()}
        return _out("physics",
                    f"{m} stabilises where the static bound is reached with a <= 1 ("
                    + ", ".join(f"{r} {'none' if v is None else f'{v:.3f}'}" for r, v in b.items())
                    + f"; {on_txt}); the thesis's region list differs where the bound lies below 1 (table A.3's "
                    f"lengths with our F_L width rule and tendon)",
                    also=["seed_gap"], static_bound=b, ours=check["numbers"].get("ours"),
                    thesis=check["numbers"].get("thesis"))
    if cid == "more_positive_needs_less":
        b = res.get("stability_bound", {})
        viol = {}
        for m, row in b.items():
            vals = [(r, v) for r, v in row.items() if v is not None]
            bad = [f"{r0} {v0:.4f} -> {r1} {v1:.4f}" for (r0, v0), (r1, v1) in zip(vals, vals[1:]) if not v1 > v0]
            if bad:
                viol[m] = bad
        thr_bad = {}
        for m, row in mx.items():
            vals = [(r, v) for r, v in row.items() if v is not None]
            bad = [f"{r0} {v0:.4f} -> {r1} {v1:.4f}" for (r0, v0), (r1, v1) in zip(vals, vals[1:]) if not v1 > v0]
            if bad:
                thr_bad[m] = bad
        return _out("physics" if viol else "tolerance",
                    "the thresholds follow the static bound region by region (" + on_txt + "); "
                    + ("where they do not increase, the bound does not either: " + "; ".join(
                        f"{m}: {', '.join(v)}" for m, v in viol.items()) if viol else
                       "the bound increases, but the thresholds do not within the search tolerance: " + "; ".join(
                        f"{m}: {', '.join(v)}" for m, v in thr_bad.items())),
                    also=[] if viol else ["numerics"], static_bound=b, threshold=mx, tolerance=tol,
                    threshold_not_increasing=thr_bad)
    if cid == "published_percentages":
        imp = implied_percentages(s["thesis"])
        # printed to 0.01 %: a difference above 1 percentage point is not rounding
        bad = {k: v for k, v in imp.items() if abs(v["implied"] - v["printed"]) > 1.0}
        rows = check["numbers"]
        less = [k for k in rows if k.startswith("huxley_less_than_")]
        ours_less = [rows[k]["ours"] for k in less if rows[k].get("ours") is not None] or [math.nan]
        th_less = [rows[k]["thesis"] for k in less] or [math.nan]
        gaps = {f"{m}/{r}": abs(mx["huxley"][r] - mx[m][r]) for m in published(models) if m != "huxley"
                for r in mx.get("huxley", {}) if mx["huxley"][r] is not None and mx[m].get(r) is not None}
        gap = max(gaps.values(), default=math.nan)
        return _out("physics",
                    f"our published Huxley and Hill thresholds differ by at most {gap:.3g} in excitation "
                    f"({on_txt}), so 'x % less' is "
                    f"{min(ours_less):.3g} to {max(ours_less):.3g} % where the thesis prints {min(th_less):.4g} to "
                    f"{max(th_less):.4g} %; besides, the printed percentages contradict each other: "
                    + "; ".join(f"{k} printed {v['printed']:g} % but the other printed values imply "
                                f"{v['implied']:.1f} %" for k, v in bad.items()),
                    also=["seed_inconsistent"] if bad else [], thesis_implied=imp,
                    ours={k: v.get("ours") for k, v in rows.items()}, huxley_hill_threshold_gap=gaps)
    return {}


# ---- Exp 1b ---------------------------------------------------------------------------------------------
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


def _exp1b(cid: str, s: Mapping[str, Any], check: Mapping[str, Any], allsum: Mapping[str, Any]) -> dict[str, Any]:
    res, cfg = s["results"], s["parameters"]["config"]
    ss = cfg["small_stretch"]
    nseg = cfg["analysis"]["n_segments"]
    seg_mm = 1e3 * ss["length"] / nseg
    vel = ss["velocities"]
    seg_ms = [1e3 * ss["length"] / nseg / v for v in (max(vel), min(vel))]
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
        return _out("physics", head + dyn_txt, also=["protocol_reading"], **ev, **check["numbers"])
    if cid == "huxley_first_segment_damping_higher":
        return _out("physics", "in segment 0 Hill_expanded's F-V damper, seen through the tendon, gives the larger "
                    "b; Huxley's cross-bridge viscosity is smaller" + dyn_txt, also=["protocol_reading"],
                    **ev, **check["numbers"])
    if cid == "huxley_damping_drops":
        b_min = None
        if dyn:
            b_min = min(min(d["damping_Ns_per_m"]) for d in dyn["dynamic_stiffness"].get("huxley", {}).values())
        return _out("physics",
                    "a linear Huxley CE is passive: its damping Im K / w is positive at every frequency"
                    + (f" (smallest {b_min:.3g} N s/m over 1 Hz - 2 kHz, CE and MTC)" if b_min is not None else "")
                    + ", and the fitted b in segments 1-4 stays positive; a negative b needs a nonlinear or "
                    "non-stationary reading of the regression", also=["protocol_reading"],
                    huxley_min_dynamic_damping_Ns_per_m=b_min, **ev, **check["numbers"])
    if cid == "srs_duration_consistent":
        lo, hi = (5 * seg_mm / (1e3 * max(vel)) * 1e3, 5 * seg_mm / (1e3 * min(vel)) * 1e3)
        n = check["numbers"].get("n_segments")
        return _out("physics" if not n else "seed_inconsistent",
                    (f"Huxley's segment stiffness exceeds Hill_expanded's in {n} segments, so there is no SRS "
                     f"duration to compare ({head}; see huxley_peak_stiffness_higher); " if not n else "")
                    + f"besides, the thesis's 23-50 ms is 5 segments x {seg_mm:g} mm / v over v = {1e3 * min(vel):g}-"
                    f"{1e3 * max(vel):g} mm/s = {lo:.1f}-{hi:.1f} ms: the segment count converted by the stretch "
                    f"velocities, not a measured duration",
                    also=["seed_inconsistent"] if not n else ["physics"], five_segments_ms=[lo, hi], **ev,
                    **check["numbers"])
    if cid.startswith("hill_simple_negative"):
        return _out("protocol_reading", "Hill_simple's sign depends on which samples a segment includes (its rigid "
                    "tendon puts the F-V step into the first segment)", **ev, **check["numbers"])
    return {}


# ---- Exp 1a, 1c, 3 ----------------------------------------------------------------------------------
def _exp1a(cid: str, s: Mapping[str, Any], check: Mapping[str, Any], _all: Mapping[str, Any]) -> dict[str, Any]:
    n = check["numbers"]
    if cid == "stretch_forces_similar":
        thr = n["threshold_N"]
        worst = max(n["max_abs_difference_N"].values())
        return _out("tolerance" if worst <= 3 * thr else "physics",
                    f"'similar' has no number in the thesis; ours is {thr:g} N (of F_max = 1 N) and the largest "
                    f"difference is {worst:.3g} N ({worst / thr:.2g} x it): "
                    + ", ".join(f"{m} {v:.3g} N" for m, v in n["max_abs_difference_N"].items())
                    + " -- Hill_simple has no PE and a rigid tendon, so its stretch force differs most",
                    also=["protocol_reading", "physics"] if worst <= 3 * thr else ["tolerance"], **n)
    if cid == "hill_expanded_lce_higher":
        return _out("physics",
                    f"at the longest length both CEs carry the same static force a F_L F_max against the same tendon, "
                    f"so their lengths coincide ({n['diff_at_longest_mm']:.3g} mm apart); Hill_expanded is higher only "
                    f"where its F-V relation or its a_min floor acts ({n['diff_at_shortest_mm']:.3g} mm at the shortest)",
                    also=["tolerance"], **n)
    return {}


def _exp1c(cid: str, s: Mapping[str, Any], check: Mapping[str, Any], _all: Mapping[str, Any]) -> dict[str, Any]:
    if cid != "huxley_top_peak_higher":
        return {}
    from musclesim.muscles import create, kernels as K
    from musclesim.muscles.analytic import huxley_force_velocity

    n = check["numbers"]
    mus = s["parameters"]["muscles"]
    if "huxley" not in mus or "hill_expanded" not in mus:
        return {}
    hx = create("huxley", **{k: v for k, v in mus["huxley"].items() if k != "kind"})
    hl = create("hill_expanded", **{k: v for k, v in mus["hill_expanded"].items() if k != "kind"})
    vmax = K.hill_vmax(hl.p, 1.0)
    fv = {"huxley": [huxley_force_velocity(hx.params, v) for v in n["speeds_m_per_s"]],
          "hill_expanded": [K.hill_fv(hl.p, v, vmax)[0] for v in n["speeds_m_per_s"]]}
    lower = [v for v, a, b in zip(n["speeds_m_per_s"], n["huxley_N"], n["hill_expanded_N"]) if not a > b]
    return _out("physics",
                "the steady-state eccentric force-velocity curves cross: F/F_iso at v_CE = "
                + ", ".join(f"{v:g} m/s Huxley {a:.3f} / Hill {b:.3f}" for v, a, b in
                            zip(n["speeds_m_per_s"], fv["huxley"], fv["hill_expanded"]))
                + f" (Huxley's closed form, Hill's F_V; the tendon's share of the speed neglected), and Huxley's "
                f"peak is lower exactly at the speeds where its curve is below Hill's ({', '.join(f'{v:g}' for v in lower)} m/s)",
                steady_force_velocity=fv, huxley_not_higher_at_m_per_s=lower, **n)


def _exp3(cid: str, s: Mapping[str, Any], check: Mapping[str, Any], _all: Mapping[str, Any]) -> dict[str, Any]:
    n = check["numbers"]
    res, cfg = s["results"], s["parameters"]["config"]
    delay = float(cfg["controller"].get("delay", 0.0))
    ms = {m: v for m, v in res.get("model_summary", {}).items() if m in ("huxley", "hill_expanded")}
    converged = {m: v["converged_fraction"] for m, v in ms.items()}
    if cid == "hill_simple_no_optimum":
        cost, still = n.get("median_cost_m2s", float("nan")), n.get("median_still_arm_cost_m2s", float("nan"))
        return _out("physics",
                    f"Hill_simple's optimised reaches cost {cost:.3g} m^2 s (median over reaches x restarts), "
                    f"{still / max(cost, 1e-300):.3g} x less than an arm that does not move: its rigid tendon passes "
                    "the length/velocity feedback straight to the joint; the thesis gives no criterion for 'no "
                    "optimum' (ours: in the docs)", also=["protocol_reading", "seed_gap"], **n)
    if cid == "huxley_lower_cost":
        ev = {"delay_s": delay, "converged_fraction": converged, **n}
        if delay > 0:
            return _out("protocol_reading",
                        f"with a {1e3 * delay:g} ms feedback delay (a short-latency reflex; [T]'s law has none) the "
                        f"optimised Huxley reaches cost {n.get('median_ratio', float('nan')) ** -1:.3g} x Hill_expanded's "
                        "(median over paired reaches x restarts); --set controller.delay=0 is the thesis's law "
                        "(docs/models.md, Experiment 3)", also=["numerics"], **ev)
        ds = n.get("delay_sensitivity") or {}
        dtxt = (f"; with the {1e3 * ds['delay_s']:g} ms reflex delay (our sensitivity: the same optima re-simulated) "
                f"Huxley is lower in {ds['huxley_lower']} of {ds['n']} pairs (median costs {ds['median_cost_huxley_m2s']:.3g} "
                f"vs {ds['median_cost_hill_expanded_m2s']:.3g} m^2 s)") if ds.get("n") else ""
        return _out("numerics", "the optimisers stopped at their budget (converged: "
                    + ", ".join(f"{m} {100 * v:.0f} %" for m, v in converged.items()) + ")" + dtxt,
                    also=["physics", "protocol_reading"] if dtxt else ["physics"], **ev)
    if "_more_robust_" in cid:
        ev = {"converged_fraction": converged,
              "a_upper_fraction": {m: v["a_upper_fraction"] for m, v in ms.items()},
              "profile_interior_fraction": {m: v["profile_interior_fraction"] for m, v in ms.items()},
              "a_upper_bound": cfg["optimiser"]["bounds"]["a"][1], "delay_s": delay, **n}
        if any(v["a_upper_fraction"] > 0.5 for v in ms.values()):
            return _out("protocol_reading",
                        "the optimum is not interior: a sits at its upper bound in "
                        + ", ".join(f"{m} {100 * v['a_upper_fraction']:.0f} %" for m, v in ms.items())
                        + " of reaches x restarts, so the robustness verdicts depend on the optimisation box "
                        "(docs/models.md, Experiment 3)", also=["seed_gap"], **ev)
        if any(v < 0.5 for v in converged.values()):
            return _out("numerics",
                        "most optimisations stopped at their generation budget before converging (converged: "
                        + ", ".join(f"{m} {100 * v:.0f} %" for m, v in converged.items())
                        + " of reaches x restarts; sweeps below the optimum: "
                        f"{n.get('sweeps_below_optimum', 'n/a')}), so the sweeps are taken around points that are not "
                        "optima; --full converges further", also=["protocol_reading"], **ev)
        return _out("protocol_reading",
                    f"the verdict holds in {100 * (n.get('fraction') or 0):.0f} % of reaches x restarts and varies "
                    "between reaches (per_reach): which model is more robust depends on the reach, and [T] judged one",
                    also=["physics"], **ev)
    return {}


RULES: dict[str, Callable[..., dict[str, Any]]] = {"exp2a": _exp2, "exp2b": _exp2, "exp1b": _exp1b,
                                                   "exp1a": _exp1a, "exp1c": _exp1c, "exp3": _exp3}
RULES.update(kirsch1994=validation_causes.kirsch1994, herzog_leonard2002=validation_causes.herzog_leonard2002)


def _hill_gap(c: dict[str, Any]) -> None:
    """A check whose verdict flips inside the plausible range of the reconstructed Hill constants
    (:mod:`.hill_controls`) is decided by a gap of the seeds: ``seed_gap``, the rule's cause kept in
    ``also``."""
    h = c.get("hill_controls")
    if not h or not h.get("flips"):
        return
    from .hill_controls import text

    prev = c.get("cause")
    c["also"] = [x for x in [prev, *c.get("also", [])] if x and x != "seed_gap"]
    c["cause"] = "seed_gap"
    c["why"] = text(c) + ("; " + c["why"] if c.get("why") else "")
    c.setdefault("evidence", {})["hill_controls"] = {k: h[k] for k in ("verdicts", "fraction", "ci95", "n", "flips")}


def annotate(summaries: Mapping[str, Mapping[str, Any]]) -> None:
    """Add ``cause``, ``also``, ``evidence``, ``why`` to every check that does not hold, in place
    (``summaries``: scenario name -> summary)."""
    for name, s in summaries.items():
        rule = RULES.get(name)
        for c in s.get("checks", []):
            for k in ("cause", "also", "evidence", "why"):
                c.pop(k, None)
            if c["holds"]:
                continue
            got = rule(c["id"], s, c, summaries) if rule else {}
            if not got and c.get("inconclusive_because"):  # the verdict says itself why it is not decided
                got = {"cause": None, "also": [], "evidence": {}, "why": c["inconclusive_because"]}
            c.update(got or {"cause": None, "also": [], "evidence": {}, "why": "no analysis of this check yet"})
            _hill_gap(c)


def unexplained(summaries: Mapping[str, Mapping[str, Any]]) -> list[str]:
    """``scenario/check`` of every failing check without a cause."""
    return [f"{n}/{c['id']}" for n, s in summaries.items() for c in s.get("checks", [])
            if not c["holds"] and c.get("cause") is None and not c.get("inconclusive_because")]
