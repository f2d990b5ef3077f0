"""Experiment 2 (stability of an upright arm): numbers and checks from the outcome (``analyse``) and
why a check does not hold (``causes``)."""

from __future__ import annotations

import math
from typing import Any, Mapping

from ..base import agrees, check
from ..causes import explain
from ..protocol import Outcome
from .. import srs_compare
from ..variants import published
from .config import HILL
from .config import of
from .protocol import linear_spec, region_overrides, stable_thresholds, task_args


# ---- analysis ---------------------------------------------------------------------------------------
def _pct_less(h: float | None, m: float | None) -> float | None:
    if h is None or m is None or m == 0:
        return None
    return 100.0 * (m - h) / m


def _pct_more(x: float | None, ref: float | None) -> float | None:
    if x is None or ref is None or ref == 0:
        return None
    return 100.0 * (x - ref) / ref


def analyse(cfg: Mapping[str, Any], outcome: Outcome) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    context = outcome.context
    conf = of(cfg)
    es = conf.analysis.expected_stable
    out = context["searches"]
    models, regions = context["variants"], context["regions"]
    mx = {m: {r: out[f"{m}/{r}"]["min_excitation"] for r in regions} for m in models}
    res: dict[str, Any] = {
        "min_excitation": mx,
        "bracket": {m: {r: out[f"{m}/{r}"]["bracket"] for r in regions} for m in models},
        "monotone": {m: {r: out[f"{m}/{r}"]["monotone"] for r in regions} for m in models},
        "monotone_violations": {f"{m}/{r}": out[f"{m}/{r}"]["violations"] for m in models for r in regions
                                if not out[f"{m}/{r}"]["monotone"]},
        "evaluated": {m: {r: out[f"{m}/{r}"]["evaluated"] for r in regions} for m in models},
        "thesis_stabilises": {m: {r: r in (getattr(es, m, None) or []) for r in regions}
                              for m in models if getattr(es, m, None) is not None},
        "tolerance": conf.search.tolerance,
        "simulations_run": context["simulations_run"],
        "simulations_reused": context["simulations_reused"],
        "simulated_seconds": context["simulated_seconds"],
        "worker_wall_seconds": context["worker_wall_seconds"],
        "search_wall_seconds": context["wall_seconds"],
        "workers": context["workers"],
    }
    # the horizon-independent verdict (linear_stability.py): the threshold the published checks use
    pub = mx
    if context.get("linear"):
        st, ver = stable_thresholds(mx, context["linear"], float(conf.stability.t_end))
        res["stable_threshold"] = st
        res["stability_verdict"] = ver
        res["linear_stability"] = context["linear"]
        res["linear_spec"] = linear_spec(cfg)
        pub = st
    res["published_threshold"] = "stable_threshold" if pub is not mx else "min_excitation"
    res["t_end_s"] = float(conf.stability.t_end)
    # the static-stiffness bound beside each threshold (stability_bound.py)
    from ..stability_bound import compare
    res.update(compare(cfg, models, regions, out, context.get("verdicts", {}), task_args=task_args))
    # the bound's "stable below the bound" explanations, with the linear verdict's number: a horizon
    # effect where it is a false positive, else (linearly stable too) what the bound leaves out
    from ..stability_bound import why as bound_why
    for m, row in res.get("stability_verdict", {}).items():
        for r, v in row.items():
            d = res["stability_bound_detail"].get(m, {}).get(r)
            if d is None or not d.get("why"):
                continue
            if v["agreement"] == "false_positive":
                d["why"] += f"; linear verdict: {v['text']}"
            elif v["agreement"] == "agree" and any(x["stable"] for x in d.get("contradicting_runs", [])):
                d["why"] = bound_why(d, cfg["stability"], linear=v)
    # how the seeds' gap choices move that bound (gap_sensitivity.py)
    from ..gap_sensitivity import sensitivity
    res["gap_sensitivity"] = sensitivity(cfg, models, regions, task_args=task_args)
    ws = context["worker_wall_seconds"]
    res["sim_seconds_per_wall_second_per_worker"] = context["simulated_seconds"] / ws if ws > 0 else None
    # percentages the thesis quotes (every pair we can compute; the TOML picks the published ones)
    for r in regions:
        for m in HILL:
            for hx in ("huxley", "huxley_thesis"):
                if hx in models and m in models:
                    res[f"{hx}_less_than_{m}_{r}_pct"] = _pct_less(pub[hx][r], pub[m][r])
    res["augmented_vs_intrinsic"] = srs_compare.exp2(res)  # hill_srs beside Huxley (None without it)
    res["huxley_thesis_sawtooth"] = _sawtooth(cfg, res, regions) if "huxley_thesis" in models else None
    if "huxley_thesis" in models:  # how long its runs survived (2b: the excitation onset is what they fail)
        stops = [v.get("t_stop_s") for k, per in context.get("verdicts", {}).items() if k.startswith("huxley_thesis/")
                 for v in per.values() if v.get("reason") == "fell"]
        n_all = sum(len(per) for k, per in context.get("verdicts", {}).items() if k.startswith("huxley_thesis/"))
        res["huxley_thesis_falls"] = {"fell": len(stops), "runs": n_all,
                                      "latest_fall_s": max(stops) if stops else None,
                                      "excitation_onset_s": float(conf.excitation.t_on)}
    models = published(models)  # the checks: the thesis's models only (a control runs beside them)
    if "high_positive" in regions:
        for m in models:
            for r in regions:
                if r != "high_positive":
                    res[f"{m}_more_{r}_vs_high_positive_pct"] = _pct_more(pub[m][r], pub[m]["high_positive"])

    checks = []
    claims = cfg["claims"]
    thr_name = ("thresholds: the linear-and-simulation stable_threshold (the simulation's min_excitation where "
                "it is not a false positive)" if pub is not mx else "thresholds: the simulation's min_excitation")
    hills = [m for m in models if m in HILL]
    if "huxley_lower_than_hill" in claims and "huxley" in models and hills:
        pairs = {f"{m}/{r}": [pub["huxley"][r], pub[m][r]] for m in hills for r in regions if pub[m][r] is not None}
        holds = bool(pairs) and all(h is not None and h < x for h, x in pairs.values())
        checks.append(check(cfg, "huxley_lower_than_hill", holds,
                            "in every region where a Hill model stabilises, Huxley's min excitation is lower "
                            "(both found to the search tolerance)", huxley_vs_hill=pairs))
    if "huxley_stabilises_all" in claims and "huxley" in models:
        checks.append(check(cfg, "huxley_stabilises_all", all(pub["huxley"][r] is not None for r in regions),
                            "Huxley has a min excitation <= 1 in every region", huxley=pub["huxley"]))
    for m in ("hill_expanded", "hill_simple"):
        key = f"{m}_stable_regions"
        if key in claims and m in models:
            want = sorted(getattr(es, m, None) or [])
            got = sorted(r for r in regions if pub[m][r] is not None)
            checks.append(check(cfg, key, got == want, f"{m} stabilises exactly in the thesis's regions",
                                ours=got, thesis=want))
    if "more_positive_needs_less" in claims:
        strict = conf.analysis.more_positive_strict
        per = {}
        ok = True
        for m in models:
            vals = [pub[m][r] for r in regions if pub[m][r] is not None]
            per[m] = vals
            if len(vals) >= 2:
                good = all((b > a) if strict else (b >= a) for a, b in zip(vals, vals[1:]))
                ok = ok and good
        checks.append(check(cfg, "more_positive_needs_less", ok,
                            f"for every model with two or more stable regions, min excitation "
                            f"{'increases' if strict else 'does not decrease'} from more to less positive "
                            f"regions (regions in table A.3 order)", **per))
    if "published_percentages" in claims:
        rows = {k: {"thesis": e["value"], "ours": res.get(k), "agrees": agrees(e, res.get(k))}
                for k, e in cfg["thesis"].items()}
        checks.append(check(cfg, "published_percentages", all(v["agrees"] for v in rows.values()),
                            "every published percentage agrees within its rel_tol", **rows))
    for c in checks:
        c["criterion"] += f" ({thr_name})"
    return res, checks


def _sawtooth(cfg: Mapping[str, Any], res: Mapping[str, Any], regions: list[str]) -> dict[str, Any] | None:
    """:func:`.sawtooth.measure` at huxley_thesis's operating point in the first region where it has a
    threshold and the static bound is none <= 1 (else where it has one at all): its first muscle at
    that threshold's activation, for ``analysis.sawtooth`` bins and seeds."""
    c = of(cfg)
    spec = c.analysis.sawtooth
    thr = res["min_excitation"].get("huxley_thesis", {})
    if not spec or not any(v is not None for v in thr.values()):
        return None
    bound = res.get("stability_bound", {}).get("huxley_thesis", {})
    cand = [r for r in regions if thr.get(r) is not None and bound.get(r) is None] or \
           [r for r in regions if thr.get(r) is not None]
    r = cand[0]
    from ..sawtooth import measure
    region = next(x for x in cfg["regions"] if x["id"] == r)  # region_overrides takes the config's entry
    out = measure(c.arm.model, region_overrides(cfg, region, "huxley_thesis"), float(thr[r]),
                  bins=tuple(int(b) for b in spec.bins), seeds=tuple(int(x) for x in spec.seeds))
    out["region"] = r
    return out


# ---- causes of the checks that do not hold (the causes hook; :mod:`.causes`) ----------------------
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


def causes(cid: str, s: Mapping[str, Any], check: Mapping[str, Any], _all: Mapping[str, Any]) -> dict[str, Any]:
    """Why the Exp 2 check ``cid`` does not hold (the :meth:`~musclesim.experiments.protocol.Protocol.causes` hook)."""
    res = s["results"]
    det = res.get("stability_bound_detail", {})
    # the thresholds the published checks use: stable_threshold where the linear verdict ran
    mx = res.get(res.get("published_threshold", "min_excitation")) or res["min_excitation"]
    models = list(mx)
    tol = res.get("tolerance")
    # (the published checks are about the thesis's models; a control such as huxley_thesis runs beside)
    from ..variants import published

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
        return explain("physics",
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
                from ..sawtooth import describe as saw_text
                mech = ": " + saw_text(saw) + " -- a spurious position stiffness that traps the ball statically"
                ctl_ev["huxley_thesis_sawtooth"] = {"region": saw.get("region"), "summary": saw["summary"],
                                                    "continuum": saw["continuum"]}
            else:
                mech = " (its static force vs length was not measured in this run: analysis.sawtooth)"
            ctl_txt = ("; the thesis's result is reproduced by its numerics: the huxley_thesis control (random bins, "
                       "forward Euler, no drift correction) passes the criterion in " + ", ".join(extra) + mech)
        return explain("physics",
                    "in the regions Huxley does not stabilise the net joint stiffness is negative even at full "
                    "activation (lambda_min at a = 1: " + ", ".join(f"{r} {v:.3g} N m/rad" for r, v in neg.items())
                    + "), so the upright arm diverges whatever the damping; "
                    "stabilising there would need a static stiffness above the F_L slope, which a Huxley CE "
                    "does not have once its bridges turn over" + turnover + ctl_txt, also,
                    lambda_min_at_full_activation_N_m_per_rad=neg, **_bound_evidence(res), **dyn_ev, **ctl_ev)
    if cid in ("hill_expanded_stable_regions", "hill_simple_stable_regions"):
        m = cid[:-len("_stable_regions")]
        b = {r: d["bound"] for r, d in det.get(m, {}).items()}
        return explain("physics",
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
        return explain("physics" if viol else "tolerance",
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
        return explain("physics",
                    f"our published Huxley and Hill thresholds differ by at most {gap:.3g} in excitation "
                    f"({on_txt}), so 'x % less' is "
                    f"{min(ours_less):.3g} to {max(ours_less):.3g} % where the thesis prints {min(th_less):.4g} to "
                    f"{max(th_less):.4g} %; besides, the printed percentages contradict each other: "
                    + "; ".join(f"{k} printed {v['printed']:g} % but the other printed values imply "
                                f"{v['implied']:.1f} %" for k, v in bad.items()),
                    also=["seed_inconsistent"] if bad else [], thesis_implied=imp,
                    ours={k: v.get("ours") for k, v in rows.items()}, huxley_hill_threshold_gap=gaps)
    return {}
