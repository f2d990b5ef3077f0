"""Experiment 3's figures, report notes and Markdown tables (:mod:`musclesim.experiments.exp3`), made from a saved
summary only. :func:`tables` is the one place the Exp 3 tables are written: the report's notes use
it, and ``scripts/exp3_tables.py`` writes the same tables into ``docs/data/exp3.json`` for the model
card (generated blocks, ``scripts/doc_tables.py``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..base import save_figure
from .config import of
from .reach_sim import PARAM_NAMES
from ..variants import VARIANTS


__all__ = ["figures", "notes", "tables"]

_CLAIM_LABEL = {"huxley_lower_cost": "Huxley reaches a lower cost than Hill_expanded",
                "huxley_more_robust_a": "Huxley more robust to a",
                "huxley_more_robust_b": "Huxley more robust to b",
                "hill_expanded_more_robust_c": "Hill_expanded more robust to c",
                "hill_expanded_more_robust_d": "Hill_expanded more robust to d",
                "hill_simple_no_optimum": "no optimum for Hill_simple"}


def _label(m: str) -> str:
    return VARIANTS[m].label if m in VARIANTS else m


def _pm(s: Mapping[str, Any]) -> str:
    return f"{s['mean']:.3g} ± {s['sd']:.2g}"


def tables(summary: Mapping[str, Any]) -> dict[str, str]:
    """The Exp 3 tables of one run (Markdown): ``setup``, ``optimum`` (cost mean ± sd over restarts,
    per reach and model), ``models`` (per model over reaches x restarts), ``verdicts`` (fraction of
    reaches x restarts in which each conclusion holds), ``profile`` (cost along a) and ``budget``."""
    r = summary["results"]
    conf = of(summary["parameters"]["config"])
    models = list(r["optimum"])
    rids = [x["id"] for x in r["reaches"]]
    opt = conf.optimiser
    out: dict[str, str] = {}
    rows = ["| reach | direction (deg) | distance (m) | peak speed (m/s) | end point (m) | C of an arm that does not move (m² s) |",
            "|---|---|---|---|---|---|"]
    for x in r["reaches"]:
        still = next(iter(r["optimum"].values()))[x["id"]]["still_arm_cost_m2s"] if models else float("nan")
        rows.append(f"| {x['id']} | {x['direction_deg']:g} | {x['distance_m']:g} | {x['peak_speed_m_per_s']:.3f} | "
                    f"({round(x['end_m'][0], 3) + 0.0:.3f}, {round(x['end_m'][1], 3) + 0.0:.3f}) | {still:.3g} |")
    b = r["bounds"]
    rows.append("")
    rows.append(f"Minimum jerk in {r['duration_s']:g} s from ({r['reaches'][0]['start_m'][0]:g}, "
                f"{r['reaches'][0]['start_m'][1]:.4g}) m; feedback at {r['control_rate_Hz']:g} Hz with a delay of "
                f"{1e3 * r['delay_s']:g} ms; objective {r['objective']}; {r['restarts']} restarts per model and reach "
                f"(seeds paired across models); differential evolution {opt.strategy}, {4 * opt.popsize} members, "
                f"at most {opt.maxiter} generations, tol {opt.tol:g}, polish {'on' if opt.polish else 'off'}; "
                f"bounds a {b['a']}, b {b['b']}, c {b['c']}, d {b['d']}; sweep "
                + ", ".join(f"{s:g}" for s in conf.robustness.scales_percent) + " %.")
    out["setup"] = "\n".join(rows)
    rows = ["| reach | " + " | ".join(f"{_label(m)} C (m² s), mean ± sd" for m in models) + " |",
            "|---|" + "---|" * len(models)]
    for rid in rids:
        rows.append(f"| {rid} | " + " | ".join(_pm(r["optimum"][m][rid]["cost"]) for m in models) + " |")
    out["optimum"] = "\n".join(rows)
    rows = ["| model | C mean ± sd (m² s) | C median | log10 C mean ± sd | a, b, c, d (medians) | optimum found | "
            "converged | a at its upper bound | profile minimum interior |", "|---|---|---|---|---|---|---|---|---|"]
    for m in models:
        s = r["model_summary"][m]
        v = s["vector_median"]
        pi = s.get("profile_interior_fraction")
        rows.append(f"| {_label(m)} | {_pm(s['cost'])} | {s['cost']['median']:.3g} | {_pm(s['log10_cost'])} | "
                    f"{v[0]:.4g}, {v[1]:.4g}, {v[2]:.3g}, {v[3]:.3g} | {100 * s['found_fraction']:.0f} % | "
                    f"{100 * s['converged_fraction']:.0f} % | {100 * s['a_upper_fraction']:.0f} % | "
                    f"{'n/a' if pi is None else f'{100 * pi:.0f} % of reaches'} |")
    rows.append("")
    rows.append(f"Over {len(rids)} reaches x {r['restarts']} restarts per model; 'optimum found': C_opt below "
                f"{conf.analysis.optimum_fraction:g} x the cost of an arm that does not move; 'at its upper bound': "
                f"within {100 * conf.analysis.bound_fraction:g} % of the range.")
    out["models"] = "\n".join(rows)
    checks = [c for c in summary.get("checks", []) if "replicates" in c]
    rows = ["| conclusion ([T] 3.3) | holds in (reaches x restarts) | fraction | per reach | verdict |",
            "|---|---|---|---|---|"]
    for c in checks:
        f = c["replicates"]
        per = ", ".join(f"{100 * v:.0f}" for v in f["per_reach"].values())
        rows.append(f"| {_CLAIM_LABEL.get(c['id'], c['id'])} | {f['held']} of {f['n']} | {100 * f['fraction']:.0f} % | "
                    f"{per} % | {'holds' if c['holds'] else 'does not hold'} |")
    rows.append("")
    rows.append("Per reach: the fraction of restarts, in the reach order of the setup table. A conclusion "
                "'holds' when it holds in more than half of the reaches x restarts.")
    out["verdicts"] = "\n".join(rows)
    if r.get("profile"):
        a_hi = b["a"][1]
        rows = ["| model | " + " | ".join(rids) + " |", "|---|" + "---|" * len(rids)]
        for m, per in r["profile"].items():
            cells = []
            for rid in rids:
                p = per[rid]
                c = np.asarray(p["cost_m2s"])
                cells.append(f"{p['argmin_a']:g} ({'interior' if p['argmin_inside'] else 'edge'}; "
                             f"C {c.min():.2g} … {c.max():.2g})")
            rows.append(f"| {_label(m)} | " + " | ".join(cells) + " |")
        rows.append("")
        rows.append(f"a at the minimum of the cost along a (b, c, d of each reach's best optimum; a = "
                    + ", ".join(f"{v:g}" for v in next(iter(r["profile"].values()))[rids[0]]["a"])
                    + f" 1/m, the upper bound is {a_hi:g}); 'interior': not at the first or last profile point.")
        out["profile"] = "\n".join(rows)
    bud = r["budget"]
    out["budget"] = (f"{bud['evaluations']} reach simulations ({bud['simulations_run']} run, {bud['simulations_reused']} "
                     f"taken from the task record); optimisations {bud['de_wall_seconds']:.1f} s, sweeps and profiles "
                     f"{bud['sweep_wall_seconds']:.1f} s, protocol {bud['protocol_wall_seconds']:.1f} s wall with "
                     f"{bud['workers']} worker(s).")
    return out


def notes(summary: Mapping[str, Any]) -> str:
    """The report's Exp 3 text: reaches, optimum costs, per-model aggregates, verdicts, the cost profile."""
    t = tables(summary)
    r = summary["results"]
    parts = ["Reaches (the Flash & Hogan 'trajectory 3' points are not in the seed: a centre-out set from the "
             "model's start pose instead, docs/models.md):\n\n" + t["setup"],
             "Optimised cost per reach (mean ± sd over the restarts):\n\n" + t["optimum"],
             "Per model, over all reaches and restarts:\n\n" + t["models"],
             "The thesis's conclusions, judged per reach and restart:\n\n" + t["verdicts"]]
    if "profile" in t:
        parts.append("Cost along a (is the optimum interior?):\n\n" + t["profile"])
    tv = r.get("thesis_vector_costs", {})
    if tv:
        bits = []
        for m, per in tv.items():
            for owner in next(iter(per.values()), {}):
                c = [per[rid][owner]["cost_radial"] for rid in per]
                bits.append(f"{_label(m)} with the thesis's {owner} vector: median C = {np.median(c):.3g} m² s")
        parts.append("The thesis's optimum vectors on our arm and reaches: " + "; ".join(bits) + ".")
    parts.append("Budget: " + t["budget"])
    return "\n\n".join(parts)


def figures(folder: Path, summary: Mapping[str, Any], series: Mapping[str, Mapping[str, np.ndarray]]) -> list[str]:
    """Write the Exp 3 figures (trajectories, cost profile) into ``folder``; return their file names."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    res = summary["results"]
    runs = summary["runs"]
    rids = [x["id"] for x in res["reaches"]]
    out = []
    # Fig. 3.7: hand paths of each model's best optimum per reach, and the cost per reach
    fig, (a, b) = plt.subplots(1, 2, figsize=(13, 5))
    drawn = set()
    labelled = set()
    for r in runs:
        if r["what"] != "optimal reach":
            continue
        s = series[r["id"]]
        var = VARIANTS[r["model"]]
        if r["reach"] not in drawn:
            a.plot(s["ref_x_m"], s["ref_y_m"], "k--", lw=1.5, label=None if drawn else "minimum jerk (reference)")
            drawn.add(r["reach"])
        a.plot(s["hand_x_m"], s["hand_y_m"], color=var.color, lw=1,
               label=None if r["model"] in labelled else var.label)
        labelled.add(r["model"])
    a.plot([0.0], [0.0], "ko", ms=5)
    a.set(xlabel="x (m)", ylabel="y (m)", title="(A) hand paths (best restart per reach), shoulder at the dot")
    a.set_aspect("equal", adjustable="datalim")
    x = np.arange(len(rids))
    models = list(res["optimum"])
    for i, m in enumerate(models):
        mean = [res["optimum"][m][rid]["cost"]["mean"] for rid in rids]
        sd = [res["optimum"][m][rid]["cost"]["sd"] for rid in rids]
        lo = [max(mu - s_, 0.5 * min(c["cost"] for c in res["optimum"][m][rid]["restarts"])) for mu, s_, rid in
              zip(mean, sd, rids)]
        off = (i - (len(models) - 1) / 2) * 0.15
        b.errorbar(x + off, mean, yerr=[np.subtract(mean, lo), sd], fmt="o", color=VARIANTS[m].color,
                   label=_label(m), capsize=3)
    b.set_yscale("log")
    b.set_xticks(x, rids, rotation=30, fontsize=8)
    b.set(ylabel="optimised C (m² s), mean ± sd over restarts", title="(B) optimum cost per reach")
    for ax in (a, b):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(f"Exp 3: optimised feedback reaches, {len(rids)} reaches x {res['restarts']} restarts, delay "
                 f"{1e3 * res['delay_s']:g} ms (cf. thesis Fig. 3.7)")
    out.append(save_figure(fig, folder, "exp3_fig3_7.png"))
    # Fig. 3.8: parameter sweeps, median and quartiles over reaches x restarts
    if res.get("robustness"):
        fig, axes = plt.subplots(1, 4, figsize=(16, 4.2))
        labels = {"a": "(A) a, length error", "b": "(B) b, velocity error", "c": "(C) c, current excitation",
                  "d": "(D) d, offset"}
        for ax, name in zip(axes, PARAM_NAMES):
            for m, per in res["robustness"].items():
                curves = [sw[name] for rid in rids for sw in per[rid]]
                sc = np.asarray(curves[0]["scale_percent"])
                y = np.array([[np.nan if v is None else v for v in c["normalised_change"]] for c in curves], float)
                med = np.nanmedian(y, axis=0)
                q1, q3 = np.nanpercentile(y, 25, axis=0), np.nanpercentile(y, 75, axis=0)
                col = VARIANTS[m].color
                ax.plot(sc, med, "o-", ms=3, color=col, label=_label(m))
                ax.fill_between(sc, q1, q3, color=col, alpha=0.15)
            ax.axhline(0, color="0.5", lw=0.8)
            ax.set(xlabel=f"change of {name} (%)", title=labels[name])
            ax.set_yscale("symlog", linthresh=0.1)
            ax.grid(alpha=0.3)
        axes[0].set_ylabel("(C - C_opt) / C_opt: median, quartiles")
        axes[0].legend(fontsize=8)
        fig.suptitle("Exp 3: normalised cost change when one feedback parameter is scaled around each optimum, "
                     "over reaches x restarts (cf. thesis Fig. 3.8)")
        out.append(save_figure(fig, folder, "exp3_fig3_8.png"))
    if res.get("profile"):
        prof = res["profile"]
        fig, axes = plt.subplots(1, len(prof), figsize=(5 * len(prof), 4.2), squeeze=False)
        for ax, (m, per) in zip(axes[0], prof.items()):
            for rid in rids:
                ax.plot(per[rid]["a"], per[rid]["cost_m2s"], "o-", ms=3, lw=1, label=rid)
            ax.axvline(res["bounds"]["a"][1], color="k", ls=":", lw=1, label="upper bound of a")
            ax.set_xscale("symlog", linthresh=100.0)
            ax.set_xlim(left=0.0)
            ax.set(yscale="log", xlabel="a (1/m), linear below 100", ylabel="C (m² s)", title=_label(m))
            ax.grid(alpha=0.3)
        axes[0][0].legend(fontsize=7)
        fig.suptitle("Exp 3: cost along a at each reach's best optimum (b, c, d fixed)")
        out.append(save_figure(fig, folder, "exp3_profile.png"))
    return out
