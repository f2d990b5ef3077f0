"""Is *augmented* stiffness as good as *intrinsic* stiffness? ([T] §5.2)

The thesis recommends comparing its Huxley model (short-range stiffness from the cross-bridges,
intrinsic) with a Hill model augmented with an explicit SRS element (De Groote et al. 2017; the
``hill_srs`` kind). Where a scenario ran ``huxley``, ``hill_expanded`` and ``hill_srs`` side by side,
this module reads the three from the scenario's saved results and states, with the numbers, where
hill_srs behaves like Huxley and where like Hill_expanded. These are evidence lines, not claims:
nothing here is a published check. One function per experiment, :func:`results` dispatches and
:func:`notes` writes the report lines (from ``summary.json`` only, so Exp 3 needs nothing of its own).
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

__all__ = ["results", "notes", "exp1b", "exp2", "exp3"]

H, E, S = "huxley", "hill_expanded", "hill_srs"
#: the turnover variant (our choice of tau), shown beside De Groote's formulation where it ran
T = "hill_srs_turnover"


def exp1b(cfg: Mapping[str, Any], res: Mapping[str, Any]) -> dict[str, Any] | None:
    """Exp 1b: peak stiffness and SRS duration of hill_srs and Huxley against Hill_expanded (None if one is missing)."""
    k = res.get("stiffness_N_per_m", {})
    if not all(m in k for m in (H, E, S)):
        return None
    nseg = int(cfg["analysis"]["n_segments"])
    seg_mm = 1e3 * float(cfg["small_stretch"]["length"]) / nseg
    vel = res["velocities_mm_per_s"]
    ke = np.asarray(k[E], float)
    lo, hi = cfg["analysis"]["srs_experimental_ms"][:2]
    out: dict[str, Any] = {"experimental_srs_ms": [lo, hi]}
    for m in (H, S) + ((T,) if T in k else ()):
        km = np.asarray(k[m], float)
        higher = km > ke
        n = int(np.argmin(higher)) if not higher.all() else nseg
        dur = [1e3 * n * seg_mm / max(vel), 1e3 * n * seg_mm / min(vel)]  # mm / (mm/s) = s, in ms
        out[m] = {"peak_stiffness_N_per_m": float(km.max()), "peak_segment": int(km.argmax()),
                  "peak_over_hill_expanded": float(km.max() / ke.max()) if ke.max() > 0 else None,
                  "segments_above_hill_expanded": n, "duration_ms": dur,
                  "duration_overlaps_experiment": bool(n > 0 and dur[0] <= hi and lo <= dur[1]),
                  "peak_damping_Ns_per_m": float(np.max(res["damping_Ns_per_m"][m]))}
    out["peak_stiffness_hill_srs_over_huxley"] = out[S]["peak_stiffness_N_per_m"] / out[H]["peak_stiffness_N_per_m"]
    if T in out:
        out["peak_stiffness_hill_srs_turnover_over_huxley"] = (out[T]["peak_stiffness_N_per_m"]
                                                              / out[H]["peak_stiffness_N_per_m"])
    # the Huxley signature of [T] 3.1.2: stiffness above Hill_expanded's in the first segments, for an
    # experimental SRS duration; "same" = hill_srs shows it exactly where Huxley does
    out["same_signature"] = bool((out[S]["segments_above_hill_expanded"] > 0) == (out[H]["segments_above_hill_expanded"] > 0)
                                 and out[S]["duration_overlaps_experiment"] == out[H]["duration_overlaps_experiment"])
    return out


def exp2(res: Mapping[str, Any]) -> dict[str, Any] | None:
    """Exp 2: regions stabilised and least excitations of hill_srs (and its turnover variant, where it
    ran), Huxley and Hill_expanded (None if one is missing). The thresholds are the published ones,
    ``stable_threshold`` (the linear verdict re-judges the simulation's, exp2.stable_thresholds) where
    the results have it, else ``min_excitation``; the simulation's are kept beside them."""
    sim = res.get("min_excitation", {})
    mx = res.get("stable_threshold") or sim
    if not all(m in mx for m in (H, E, S)):
        return None
    ms = (H, E, S) + ((T,) if T in mx else ())
    regions = list(mx[H])
    stab = {m: [r for r in regions if mx[m][r] is not None] for m in ms}
    rel = {r: (mx[S][r] / mx[H][r] if mx[S][r] is not None and mx[H][r] else None) for r in regions}
    less = {m: {r: (100.0 * (1.0 - mx[m][r] / mx[E][r]) if mx[m][r] is not None and mx[E][r] else None)
                for r in regions} for m in ms if m != E}
    both = [v for v in rel.values() if v is not None]
    out = {"threshold": "stable_threshold" if mx is not sim else "min_excitation",
           "thresholds": {m: dict(mx[m]) for m in ms},
           "simulation_thresholds": {m: dict(sim[m]) for m in ms if m in sim},
           "stable_regions": stab, "hill_srs_over_huxley": rel, "pct_less_than_hill_expanded": less,
           "same_regions_as_huxley": stab[S] == stab[H],
           "max_rel_difference_to_huxley": float(max(abs(v - 1.0) for v in both)) if both else None}
    if T in mx:
        out["hill_srs_turnover_over_huxley"] = {
            r: (mx[T][r] / mx[H][r] if mx[T][r] is not None and mx[H][r] else None) for r in regions}
    return out


def exp3(res: Mapping[str, Any]) -> dict[str, Any] | None:
    """Cost and robustness per model from Exp 3's ``optimum`` / ``robustness_summary`` (None where a
    model is missing or the results have another shape: Exp 3 is being reworked in parallel)."""
    opt = res.get("optimum", {})
    if not all(isinstance(opt.get(m), Mapping) for m in (H, E, S)):
        return None
    rob = res.get("robustness_summary", {})
    if not all(isinstance(rob.get(m, {}), Mapping) for m in (H, E, S)):
        rob = {}
    cost = {m: (opt[m].get("cost") if isinstance(opt[m].get("cost"), (int, float)) else None) for m in (H, E, S)}
    out: dict[str, Any] = {"cost": cost}
    if cost[H] and cost[S] is not None:
        out["cost_hill_srs_over_huxley"] = cost[S] / cost[H]
    if cost[E] and cost[S] is not None:
        out["cost_hill_srs_over_hill_expanded"] = cost[S] / cost[E]
    if all(m in rob for m in (H, S)) and all(isinstance(v, (int, float)) for m in (H, S) for v in rob[m].values()):
        out["robustness_mean_normalised_change"] = {m: rob[m] for m in (H, E, S) if m in rob}
        out["hill_srs_more_robust_than_huxley"] = {p: bool(rob[S][p] < rob[H][p]) for p in rob[H] if p in rob[S]}
    return out


def results(scenario: str, cfg: Mapping[str, Any], res: Mapping[str, Any]) -> dict[str, Any] | None:
    """The comparison for ``scenario``'s results, or None where hill_srs, huxley and
    hill_expanded did not all run."""
    if scenario == "exp1b":
        return exp1b(cfg, res)
    if scenario in ("exp2a", "exp2b"):
        return exp2(res)
    if scenario == "exp3":
        return exp3(res)
    return None


def _f(x: Any, fmt: str = ".3g") -> str:
    return "n/a" if x is None else format(x, fmt)


def _which(c: Mapping[str, Any]) -> str:
    if c.get("threshold") == "stable_threshold":
        return "the published stable_threshold (linearised system stable and the simulation passes)"
    return "the simulation's min_excitation"


def _turnover_1b(c: Mapping[str, Any]) -> str:
    t = c.get(T)
    if not t:
        return ""
    return (f" The turnover variant (tau = 35 ms, our choice): peak {t['peak_stiffness_N_per_m']:.3g} N/m "
            f"(segment {t['peak_segment']}), {_f(t['peak_over_hill_expanded'])}x Hill_expanded's, above it in the "
            f"first {t['segments_above_hill_expanded']} segments ({t['duration_ms'][0]:.0f}-{t['duration_ms'][1]:.0f} ms).")


def _turnover_2(c: Mapping[str, Any]) -> str:
    if T not in c.get("stable_regions", {}):
        return ""
    f = lambda v: "none" if v is None else f"{v:.4f}"  # noqa: E731
    rows = "; ".join(f"{r.replace('_', ' ')} {f(c['thresholds'][S][r])} vs {f(c['thresholds'][T][r])}"
                     for r in c["thresholds"][S])
    return (f" De Groote's formulation vs the turnover variant (tau = 35 ms, our choice), threshold per region: "
            f"{rows}; turnover stabilises {', '.join(c['stable_regions'][T]) or 'none'}.")


def notes(summary: Mapping[str, Any]) -> str:
    """Report lines for one scenario's summary ("" where there is nothing to compare)."""
    sc = summary.get("scenario", "")
    c = summary.get("results", {}).get("augmented_vs_intrinsic") or results(
        sc, summary.get("parameters", {}).get("config", {}), summary.get("results", {}))
    if not c:
        return ""
    head = ("**Augmented vs intrinsic stiffness** (`hill_srs` = Hill_expanded + De Groote et al. 2017's SRS "
            "element in their formulation, the reference fixed at the stretch onset; `hill_srs_turnover`: our variant "
            "with a 35 ms turnover; controls beside the thesis's models; docs/models.md, 'hill_srs'): ")
    if sc == "exp1b":
        h, s = c[H], c[S]
        lo, hi = c["experimental_srs_ms"]
        return head + (
            f"peak segment stiffness hill_srs {s['peak_stiffness_N_per_m']:.3g} N/m (segment {s['peak_segment']}), "
            f"Huxley {h['peak_stiffness_N_per_m']:.3g} N/m (segment {h['peak_segment']}), "
            f"{_f(s['peak_over_hill_expanded'])}x and {_f(h['peak_over_hill_expanded'])}x Hill_expanded's peak; "
            f"hill_srs / Huxley = {c['peak_stiffness_hill_srs_over_huxley']:.3g}. Stiffness above Hill_expanded's "
            f"in the first {s['segments_above_hill_expanded']} (hill_srs) and {h['segments_above_hill_expanded']} "
            f"(Huxley) segments, i.e. {s['duration_ms'][0]:.0f}-{s['duration_ms'][1]:.0f} ms and "
            f"{h['duration_ms'][0]:.0f}-{h['duration_ms'][1]:.0f} ms over the velocities (experimental SRS "
            f"{lo:g}-{hi:g} ms: overlap {'yes' if s['duration_overlaps_experiment'] else 'no'} / "
            f"{'yes' if h['duration_overlaps_experiment'] else 'no'}). Same early-stiffness signature as Huxley: "
            f"{'yes' if c['same_signature'] else 'no'}." + _turnover_1b(c))
    if sc in ("exp2a", "exp2b"):
        st = c["stable_regions"]
        # only the regions where hill_srs or Huxley stabilises (the rest: "n/a" on both sides)
        rel = "; ".join(f"{r.replace('_', ' ')} {_f(v)}" for r, v in c["hill_srs_over_huxley"].items()
                        if r in st[S] or r in st[H]) or "n/a"
        less = c["pct_less_than_hill_expanded"]
        pct = "; ".join(f"{r.replace('_', ' ')} {_f(less[S][r], '.1f')} % (Huxley {_f(less[H][r], '.1f')} %)"
                        for r in less[S] if r in st[S] or r in st[H]) or "n/a"
        return head + (
            f"stabilised regions hill_srs {', '.join(st[S]) or 'none'}; Huxley {', '.join(st[H]) or 'none'}; "
            f"Hill_expanded {', '.join(st[E]) or 'none'} (same as Huxley: "
            f"{'yes' if c['same_regions_as_huxley'] else 'no'}). Min excitation hill_srs / Huxley: {rel} "
            f"(largest relative difference {_f(c['max_rel_difference_to_huxley'], '.1%')}). Less excitation "
            f"than Hill_expanded: {pct}. Thresholds: {_which(c)}." + _turnover_2(c))
    if sc == "exp3":
        cost = c["cost"]
        txt = (f"minimal cost hill_srs {_f(cost[S])}, Huxley {_f(cost[H])}, Hill_expanded {_f(cost[E])} m^2 s "
               f"(hill_srs / Huxley {_f(c.get('cost_hill_srs_over_huxley'))}, hill_srs / Hill_expanded "
               f"{_f(c.get('cost_hill_srs_over_hill_expanded'))}).")
        more = c.get("hill_srs_more_robust_than_huxley")
        if more:
            rob = c["robustness_mean_normalised_change"]
            txt += " Mean normalised cost change over the sweep (lower = more robust): " + "; ".join(
                f"{p} hill_srs {_f(rob[S][p])} vs Huxley {_f(rob[H][p])}" for p in more) + "."
        return head + txt
    return ""
