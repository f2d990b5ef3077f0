"""Experiment 3 (optimised reaches): numbers and checks from the outcome (``analyse``) and why a check
does not hold (``causes``)."""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from ..base import check
from ..causes import explain
from ..protocol import Outcome
from .reach_sim import PARAM_NAMES, reach_targets
from .config import of
from .protocol import _bounds, _thesis_vectors


def _at_bound(x: list[float], bounds: list[tuple[float, float]], frac: float) -> list[str]:
    """The parameters of ``x`` within ``frac`` of their range of a bound ("a<", "a>": lower, upper)."""
    out = []
    for name, v, (lo, hi) in zip(PARAM_NAMES, x, bounds):
        w = frac * (hi - lo)
        if v <= lo + w:
            out.append(f"{name}<")
        if v >= hi - w:
            out.append(f"{name}>")
    return out


def _sweep_summary(rows: np.ndarray, c_opt: float) -> dict[str, Any]:
    """Per parameter of one optimum's sweep: ``(C − C_opt)/C_opt`` per scale, its mean, max and min
    over the scales other than 0."""
    out = {}
    for j, name in enumerate(PARAM_NAMES):
        sel = rows[rows[:, 2] == j]
        sel = sel[np.argsort(sel[:, 3])]
        norm = (sel[:, 5] - c_opt) / c_opt
        off = np.abs(sel[:, 3]) > 1e-12
        out[name] = {"scale_percent": sel[:, 3].tolist(), "value": sel[:, 4].tolist(), "cost_m2s": sel[:, 5].tolist(),
                     "normalised_change": norm.tolist(), "failed": (sel[:, 7] > 0.5).tolist(),
                     "mean_normalised_change": float(np.mean(norm[off])),
                     "max_normalised_change": float(np.max(norm[off])),
                     "min_normalised_change": float(np.min(norm[off]))}
    return out


def _mean_sd(v: list[float]) -> dict[str, float]:
    a = np.asarray(v, dtype=float)
    return {"mean": float(np.mean(a)), "sd": float(np.std(a, ddof=1)) if a.size > 1 else 0.0,
            "min": float(np.min(a)), "max": float(np.max(a)), "median": float(np.median(a)), "n": int(a.size)}


def _fraction(flags: Mapping[str, list[bool]]) -> dict[str, Any]:
    """``flags``: {reach id: [holds per restart]} -> the fraction over reaches x restarts, and per reach."""
    allf = [bool(f) for fs in flags.values() for f in fs]
    held = sum(allf)
    return {"fraction": held / len(allf) if allf else None, "held": held, "n": len(allf),
            "per_reach": {r: sum(fs) / len(fs) for r, fs in flags.items()}}


def analyse(cfg: Mapping[str, Any], outcome: Outcome) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    runs, series, ctx = outcome.runs, outcome.series, dict(outcome.context)
    conf = of(cfg)
    okey = "cost_radial" if conf.optimiser.objective == "radial" else "cost_euclidean"
    frac = conf.analysis.optimum_fraction
    bounds = _bounds(cfg)
    reaches = ctx.get("reaches") or reach_targets(cfg)
    rids = [r["id"] for r in reaches]
    duration = conf.reach.duration
    res: dict[str, Any] = {
        "reaches": [{**r, "peak_speed_m_per_s": 1.875 * r["distance_m"] / duration} for r in reaches],
        "duration_s": duration, "delay_s": conf.controller.delay,
        "control_rate_Hz": 1.0 / conf.controller.control_dt, "restarts": int(conf.optimiser.restarts),
        "objective": "eq. 2.49 (radial)" if okey == "cost_radial" else "Euclidean",
        "bounds": {n: list(b) for n, b in zip(PARAM_NAMES, bounds)},
        "optimum": {}, "robustness": {}, "profile": {}, "thesis_vector_costs": {}, "model_summary": {},
    }
    evaluations = 0
    for r in runs:
        if r["what"] != "optimal reach":
            continue
        m, rid = r["model"], r["reach"]
        still = r["still"][okey]
        rows = []
        for k, o in enumerate(r["restarts"]):
            c = float(o[okey])
            rows.append({"restart": k, "seed": o["seed"], "vector": o["x"], "cost": c,
                         "cost_radial_m2s": o["cost_radial"], "cost_euclidean_m2s": o["cost_euclidean"],
                         "endpoint_error_m": o["endpoint_error"], "failed": o["failed"],
                         "found": (not o["failed"]) and c < frac * still, "cost_over_still": c / still if still > 0 else None,
                         "converged": bool(o["success"]), "message": o["message"], "evaluations": o["nfev"],
                         "generations": o["nit"], "wall_seconds": o["wall_seconds"],
                         "at_bound": _at_bound(o["x"], bounds, conf.analysis.bound_fraction)})
            evaluations += int(o["nfev"])
        costs = [x["cost"] for x in rows]
        res["optimum"].setdefault(m, {})[rid] = {
            "restarts": rows, "best_restart": r["best_restart"], "still_arm_cost_m2s": still,
            "cost": _mean_sd(costs), "log10_cost": _mean_sd(np.log10(np.maximum(costs, 1e-300)).tolist())}
        res["thesis_vector_costs"].setdefault(m, {})[rid] = r["thesis_vectors"]
    for r in runs:
        if r["what"] == "robustness sweep":
            m = r["model"]
            s = series[r["id"]]
            rows = np.column_stack([np.asarray(s[c], dtype=float) for c in (
                "reach_index", "restart", "param_index", "scale_percent", "value", "cost_radial_m2s",
                "cost_euclidean_m2s", "failed")]) if r["evaluations"] else np.zeros((0, 8))
            if okey == "cost_euclidean":
                rows[:, 5] = rows[:, 6]
            out = {}
            for ri, rid in enumerate(rids):
                out[rid] = []
                for k, o in enumerate(res["optimum"][m][rid]["restarts"]):
                    sel = rows[(rows[:, 0] == ri) & (rows[:, 1] == k)]
                    out[rid].append(_sweep_summary(sel, o["cost"]))
            res["robustness"][m] = out
            evaluations += r["evaluations"]
        elif r["what"] == "profile along a":
            m = r["model"]
            s = series[r["id"]]
            col = "cost_radial_m2s" if okey == "cost_radial" else "cost_euclidean_m2s"
            out = {}
            for ri, rid in enumerate(rids):
                sel = np.asarray(s["reach_index"]) == ri
                a = np.asarray(s["a_value"])[sel]
                c = np.asarray(s[col])[sel]
                order = np.argsort(a)
                a, c = a[order], c[order]
                i = int(np.argmin(c))
                out[rid] = {"a": a.tolist(), "cost_m2s": c.tolist(), "argmin_a": float(a[i]),
                            "argmin_inside": bool(0 < i < a.size - 1),
                            "argmin_beyond_upper_bound": bool(a[i] > bounds[0][1])}
            res["profile"][m] = out
            evaluations += r["evaluations"]
    for m, per in res["optimum"].items():
        allrows = [x for rid in rids for x in per[rid]["restarts"]]
        prof = res["profile"].get(m, {})
        res["model_summary"][m] = {
            "cost": _mean_sd([x["cost"] for x in allrows]),
            "log10_cost": _mean_sd(np.log10(np.maximum([x["cost"] for x in allrows], 1e-300)).tolist()),
            "vector_median": [float(np.median([x["vector"][j] for x in allrows])) for j in range(4)],
            "found_fraction": sum(x["found"] for x in allrows) / len(allrows),
            "converged_fraction": sum(x["converged"] for x in allrows) / len(allrows),
            "at_bound_fraction": {n: sum(any(b.startswith(n) for b in x["at_bound"]) for x in allrows) / len(allrows)
                                  for n in PARAM_NAMES},
            "a_upper_fraction": sum("a>" in x["at_bound"] for x in allrows) / len(allrows),
            "profile_interior_fraction": (sum(v["argmin_inside"] for v in prof.values()) / len(prof)) if prof else None,
            "n": len(allrows)}
    res["budget"] = {"evaluations": evaluations, "simulations_run": ctx.get("simulations_run"),
                     "simulations_reused": ctx.get("simulations_reused"),
                     "de_wall_seconds": ctx.get("de_wall_seconds"), "sweep_wall_seconds": ctx.get("sweep_wall_seconds"),
                     "protocol_wall_seconds": ctx.get("wall_seconds"), "workers": ctx.get("workers")}
    checks: list[dict[str, Any]] = []
    H, E = "huxley", "hill_expanded"
    tv = _thesis_vectors(cfg)
    opt = res["optimum"]
    for m in (H, E):
        if m in opt:
            ms = res["model_summary"][m]
            res[f"cost_{m}"] = ms["cost"]["median"]
            for j, n in enumerate(PARAM_NAMES):
                res[f"{m}_{n}"] = ms["vector_median"][j]
            if m in tv:
                ms["thesis_vector"] = tv[m]
            if f"cost_{m}" in cfg["thesis"]:
                ms["thesis_cost"] = cfg["thesis"][f"cost_{m}"]["value"]
    n_rep = f"{len(rids)} reaches x {res['restarts']} restarts"

    # a verdict that compares optima is inconclusive where most optimisations did not converge
    conv = {m: res["model_summary"][m]["converged_fraction"] for m in (H, E) if m in res["model_summary"]}
    unconverged = None
    if conv and min(conv.values()) < 0.5:
        unconverged = ("most optimisations stopped at their generation budget before converging (converged: "
                       + ", ".join(f"{m} {100 * v:.0f} %" for m, v in conv.items())
                       + f" of {n_rep}; popsize {conf.optimiser.popsize}, maxiter {conf.optimiser.maxiter}"
                       "): the compared points are not optima (musclesim run exp3 --full raises the budget)")

    def _check(key: str, flags: Mapping[str, list[bool]], criterion: str, *, optima: bool = False,
               extra: str = "", **nums: Any) -> None:
        f = _fraction(flags)
        why = None if not (optima and unconverged) else unconverged + extra
        c = check(cfg, key, f["fraction"] is not None and f["fraction"] > 0.5,
                  f"{criterion}; holds in {f['held']} of {f['n']} ({n_rep}, {100 * f['fraction']:.0f} %); the claim "
                  f"counts as holding when it holds in more than half", inconclusive=why, fraction=f["fraction"],
                  n=f["n"], per_reach=f["per_reach"], converged_fraction=conv if optima else None, **nums)
        c["replicates"] = f
        checks.append(c)

    ds = None
    dctx = ctx.get("delay_sensitivity")
    if dctx and H in dctx["rows"] and E in dctx["rows"]:
        ch = {(x["reach"], x["restart"]): x[okey] for x in dctx["rows"][H]}
        ce = {(x["reach"], x["restart"]): x[okey] for x in dctx["rows"][E]}
        both = [k for k in ch if k in ce]
        ds = {"delay_s": dctx["delay_s"], "n": len(both), "huxley_lower": sum(ch[k] < ce[k] for k in both),
              "median_cost_huxley_m2s": float(np.median([ch[k] for k in both])) if both else None,
              "median_cost_hill_expanded_m2s": float(np.median([ce[k] for k in both])) if both else None,
              "note": "the optima of the default (undelayed) law re-simulated with the delay, not re-optimised"}
        res["delay_sensitivity"] = ds
    if H in opt and E in opt:
        ratios = [e["cost"] / h["cost"] for rid in rids
                  for h, e in zip(opt[H][rid]["restarts"], opt[E][rid]["restarts"]) if h["cost"] > 0]
        res["cost_ratio"] = float(np.median(ratios)) if ratios else None
        res["cost_ratio_summary"] = _mean_sd(ratios) if ratios else None
        _check("huxley_lower_cost", {rid: [h["cost"] < e["cost"] for h, e in zip(opt[H][rid]["restarts"],
                                                                                 opt[E][rid]["restarts"])]
                                     for rid in rids},
               f"optimised cost ({res['objective']}) per reach and restart (paired seeds): Huxley < Hill_expanded"
               + (f" (feedback delay {res['delay_s'] * 1e3:g} ms; with {ds['delay_s'] * 1e3:g} ms, the same optima "
                  f"re-simulated: Huxley lower in {ds['huxley_lower']} of {ds['n']})" if ds else ""),
               optima=True, median_huxley_m2s=res["cost_huxley"], median_hill_expanded_m2s=res["cost_hill_expanded"],
               median_ratio=res["cost_ratio"], delay_sensitivity=ds)
        if H in res["robustness"] and E in res["robustness"]:
            rh_all, re_all = res["robustness"][H], res["robustness"][E]
            for name, winner in (("a", H), ("b", H), ("c", E), ("d", E)):
                loser = E if winner == H else H
                flags = {}
                below = 0
                for rid in rids:
                    flags[rid] = []
                    for sh, se in zip(rh_all[rid], re_all[rid]):
                        mh, me = sh[name]["mean_normalised_change"], se[name]["mean_normalised_change"]
                        flags[rid].append((mh < me) if winner == H else (me < mh))
                        below += sum(s[name]["min_normalised_change"] < -1e-9 for s in (sh, se))
                n_scales = sum(abs(float(x)) > 1e-12 for x in conf.robustness.scales_percent)
                _check(f"{winner}_more_robust_{name}", flags,
                       f"per reach and restart, mean over the sweep ({n_scales} scales != 0) of (C - C_opt)/C_opt "
                       f"for {name}: {winner} < {loser}", optima=True,
                       extra=f"; {below} sweep points cost less than their 'optimum'", sweeps_below_optimum=below)
    if "hill_simple" in opt:
        flags = {rid: [not x["found"] for x in opt["hill_simple"][rid]["restarts"]] for rid in rids}
        ms = res["model_summary"]["hill_simple"]
        _check("hill_simple_no_optimum", flags,
               f"'an optimum is found' = the optimised reach runs and C_opt < {frac:g} x the cost of an arm that "
               f"does not move; the claim holds where not", found_fraction=ms["found_fraction"],
               median_cost_m2s=ms["cost"]["median"],
               median_still_arm_cost_m2s=float(np.median([opt["hill_simple"][rid]["still_arm_cost_m2s"]
                                                          for rid in rids])))
    return res, checks


# ---- causes of the checks that do not hold (the causes hook; :mod:`.causes`) ----------------------
def causes(cid: str, s: Mapping[str, Any], check: Mapping[str, Any], _all: Mapping[str, Any]) -> dict[str, Any]:
    """Why the Exp 3 check ``cid`` does not hold (the :meth:`~musclesim.experiments.protocol.Protocol.causes` hook)."""
    n = check["numbers"]
    res, conf = s["results"], of(s["parameters"]["config"])
    delay = float(conf.controller.delay)
    ms = {m: v for m, v in res.get("model_summary", {}).items() if m in ("huxley", "hill_expanded")}
    converged = {m: v["converged_fraction"] for m, v in ms.items()}
    if cid == "hill_simple_no_optimum":
        cost, still = n.get("median_cost_m2s", float("nan")), n.get("median_still_arm_cost_m2s", float("nan"))
        return explain("physics",
                    f"Hill_simple's optimised reaches cost {cost:.3g} m^2 s (median over reaches x restarts), "
                    f"{still / max(cost, 1e-300):.3g} x less than an arm that does not move: its rigid tendon passes "
                    "the length/velocity feedback straight to the joint; the thesis gives no criterion for 'no "
                    "optimum' (ours: in the docs)", also=["protocol_reading", "seed_gap"], **n)
    if cid == "huxley_lower_cost":
        ev = {"delay_s": delay, "converged_fraction": converged, **n}
        if delay > 0:
            return explain("protocol_reading",
                        f"with a {1e3 * delay:g} ms feedback delay (a short-latency reflex; [T]'s law has none) the "
                        f"optimised Huxley reaches cost {n.get('median_ratio', float('nan')) ** -1:.3g} x Hill_expanded's "
                        "(median over paired reaches x restarts); --set controller.delay=0 is the thesis's law "
                        "(docs/models.md, Experiment 3)", also=["numerics"], **ev)
        ds = n.get("delay_sensitivity") or {}
        dtxt = (f"; with the {1e3 * ds['delay_s']:g} ms reflex delay (our sensitivity: the same optima re-simulated) "
                f"Huxley is lower in {ds['huxley_lower']} of {ds['n']} pairs (median costs {ds['median_cost_huxley_m2s']:.3g} "
                f"vs {ds['median_cost_hill_expanded_m2s']:.3g} m^2 s)") if ds.get("n") else ""
        return explain("numerics", "the optimisers stopped at their budget (converged: "
                    + ", ".join(f"{m} {100 * v:.0f} %" for m, v in converged.items()) + ")" + dtxt,
                    also=["physics", "protocol_reading"] if dtxt else ["physics"], **ev)
    if "_more_robust_" in cid:
        ev = {"converged_fraction": converged,
              "a_upper_fraction": {m: v["a_upper_fraction"] for m, v in ms.items()},
              "profile_interior_fraction": {m: v["profile_interior_fraction"] for m, v in ms.items()},
              "a_upper_bound": conf.optimiser.bounds.a[1], "delay_s": delay, **n}
        if any(v["a_upper_fraction"] > 0.5 for v in ms.values()):
            return explain("protocol_reading",
                        "the optimum is not interior: a sits at its upper bound in "
                        + ", ".join(f"{m} {100 * v['a_upper_fraction']:.0f} %" for m, v in ms.items())
                        + " of reaches x restarts, so the robustness verdicts depend on the optimisation box "
                        "(docs/models.md, Experiment 3)", also=["seed_gap"], **ev)
        if any(v < 0.5 for v in converged.values()):
            return explain("numerics",
                        "most optimisations stopped at their generation budget before converging (converged: "
                        + ", ".join(f"{m} {100 * v:.0f} %" for m, v in converged.items())
                        + " of reaches x restarts; sweeps below the optimum: "
                        f"{n.get('sweeps_below_optimum', 'n/a')}), so the sweeps are taken around points that are not "
                        "optima; --full converges further", also=["protocol_reading"], **ev)
        return explain("protocol_reading",
                    f"the verdict holds in {100 * (n.get('fraction') or 0):.0f} % of reaches x restarts and varies "
                    "between reaches (per_reach): which model is more robust depends on the reach, and [T] judged one",
                    also=["physics"], **ev)
    return {}
