"""Experiment 2 (stability of an upright arm): the figures and report prose of a finished run
(``figures``, ``notes``), from saved results only."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

import numpy as np

from musclesim.muscles import HuxleyThesisParams

from ..base import save_figure
from ..variants import VARIANTS
from .config import of


# ---- figures ----------------------------------------------------------------------------------------
def figures(folder: Path, summary: Mapping[str, Any], series: Mapping[str, Mapping[str, np.ndarray]]) -> list[str]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    res, conf = summary["results"], of(summary["parameters"]["config"])
    name = summary["scenario"]
    models = summary["models"]
    regions = [r.id for r in conf.regions]
    labels = {r.id: r.label for r in conf.regions}
    fig_no = "3.5" if name.endswith("a") else "3.6"
    out = []
    fig, axes = plt.subplots(1, len(models), figsize=(4.2 * len(models), 4), sharey=True, squeeze=False)
    for ax, m in zip(axes[0], models):
        x = np.arange(len(regions))
        for i, r in enumerate(regions):
            v = res["min_excitation"][m][r]
            if v is None:
                ax.plot(i, 0.05, "x", color="red", ms=12, mew=3)
            else:
                ax.bar(i, v, color=VARIANTS[m].color, alpha=0.8)
                ax.text(i, v + 0.02, f"{v:.3f}", ha="center", fontsize=8)
                if not res["monotone"][m][r]:
                    ax.text(i, v + 0.08, "non-monotone", ha="center", fontsize=7, color="red")
        ax.set_xticks(x, [labels[r].replace(" ", "\n") for r in regions], fontsize=8)
        ax.set(title=VARIANTS[m].label, ylim=(0, 1.1))
        ax.grid(alpha=0.3, axis="y")
    axes[0][0].set_ylabel("least stabilising excitation")
    fig.suptitle(f"{name}: least symmetric co-contraction that stabilises the arm (red x: none <= 1; "
                 f"tolerance {res['tolerance']:g}; cf. thesis Fig. {fig_no})")
    out.append(save_figure(fig, folder, f"{name}_fig{fig_no.replace('.', '_')}.png"))

    from ..stability_bound import figure as bound_figure
    bf = bound_figure(folder, summary)
    if bf is not None:
        out.append(bf)

    # example time series at the threshold
    ex = conf.analysis.example_region
    runs = [r for r in summary["runs"] if r["region"] == ex]
    if runs:
        fig, ax = plt.subplots(2, 2, figsize=(12, 7.5))
        for r in runs:
            s = series[r["id"]]
            c, lab = VARIANTS[r["model"]].color, f"{VARIANTS[r['model']].label} (u = {r['excitation']:.3f})"
            ax[0, 0].plot(s["t_s"], 1e3 * s["limb_angle_dev_rad"], color=c, lw=0.8, label=lab)
            ax[0, 1].plot(s["t_s"], 1e3 * s["ball_dev_m"], color=c, lw=0.8, label=lab)
            fcols = [k for k in s if k.startswith("force_")]
            for k, ls in zip(fcols[:2], ("-", "--")):
                ax[1, 0].plot(s["t_s"], s[k], color=c, lw=0.8, ls=ls,
                              label=f"{VARIANTS[r['model']].label} {k[6:-2]}")
            late = s["t_s"] >= s["t_s"][-1] - 1.0
            ax[1, 1].plot(s["t_s"][late], 1e3 * s["limb_angle_dev_rad"][late], color=c, lw=0.8, label=lab)
        band = conf.stability.band
        ax[0, 1].axhline(1e3 * band, color="0.3", ls=":", lw=1)
        ax[0, 0].set(ylabel="limb angle - neutral (mrad)", title="(A) ball-carrying limb angle")
        ax[0, 1].set(ylabel="ball distance from neutral (mm)", title=f"(B) ball deviation (dotted: {1e3 * band:g} mm)")
        ax[1, 0].set(ylabel="MTC force (N)", xlabel="t (s)", title="(C) forces of the first antagonist pair")
        ax[1, 1].set(ylabel="limb angle - neutral (mrad)", xlabel="t (s)", title="(D) last second: the criterion window")
        for a in ax.flat:
            a.grid(alpha=0.3)
            a.legend(fontsize=7)
        ax[0, 1].set_ylim(0, 3e3 * band)
        fig.suptitle(f"{name}: runs at the threshold excitation, region '{labels[ex]}'")
        out.append(save_figure(fig, folder, f"{name}_examples_{ex}.png"))
    return out


def linear_table(res: Mapping[str, Any], regions: list[str]) -> str:
    """The report's table of the horizon-independent verdict: per (model, region) the simulation's
    threshold, the published ``stable_threshold``, the linear verdict and where they disagree, why."""
    ver = res.get("stability_verdict")
    if not ver:
        return ""
    sp = res.get("linear_spec") or {}
    n_fp = sum(v["agreement"] == "false_positive" for row in ver.values() for v in row.values())
    lines = [f"**Linear stability of the upright equilibrium** (horizon-independent; impulse response of the full "
             f"model, muscle states included, to a +-{sp.get('kick', 0):g} rad/s kick over {sp.get('horizon', 0):g} s, "
             f"eigenvalues by ERA: docs/models.md, 'Experiment 2: linear stability'). The published comparisons use "
             f"`stable_threshold`, the least excitation at which the linearised system is stable and the simulation "
             f"passes; {n_fp} simulation threshold(s) are false positives of the {res.get('t_end_s', 10):g} s criterion "
             f"and are replaced by the linear one.", "",
             "| model | region | simulation threshold | stable_threshold | slowest mode at the simulation's threshold "
             "(or at u = 1) | verdict |", "|---|---|---|---|---|---|"]
    f = lambda v: "none <= 1" if v is None else f"{v:.4f}"  # noqa: E731
    for m, row in ver.items():
        for r in regions:
            v = row[r]
            at = v.get("linear_at") or {}
            g = at.get("growth_rate_per_s")
            mode = "n/a" if g is None else (f"growth {g:+.3g} 1/s" + (f", period {at['period_s']:.3g} s"
                                                                        if at.get("period_s") else ""))
            lines.append(f"| {m} | {r} | {f(v['simulation'])} | {f(res['stable_threshold'][m][r])} | {mode} | "
                         + ("**" + v["text"] + "**" if v["agreement"] == "false_positive" else v["text"]) + " |")
    return "\n".join(lines)


def _saw_text(st: Mapping[str, Any]) -> str:
    from ..sawtooth import describe
    return describe(st)


def notes(summary: Mapping[str, Any]) -> str:
    res, conf = summary["results"], of(summary["parameters"]["config"])
    regions = [r.id for r in conf.regions]
    head = "| model | " + " | ".join(r.replace("_", " ") for r in regions) + " |"
    lines = ["Least stabilising excitation (ours, the simulation's threshold; where the linearised system "
             "diverges there, the published `stable_threshold` after the arrow, as 'sim -> linear'; thesis: x = no "
             "stabilisation reported, s = stabilised, exact values only as the percentages above):", "", head,
             "|---" * (len(regions) + 1) + "|"]
    th = res.get("thesis_stabilises", {})
    st = res.get("stable_threshold", {})
    for m, row in res["min_excitation"].items():
        cells = []
        for r in regions:
            v = row[r]
            t = th.get(m, {}).get(r)
            mark = "" if t is None else (" (thesis s)" if t else " (thesis x)")
            mono = "" if res["monotone"][m][r] else " non-monotone"
            txt = "none" if v is None else f"{v:.4f}"
            if m in st and st[m][r] != v:
                txt += " -> " + ("none" if st[m][r] is None else f"{st[m][r]:.4f}")
            cells.append(txt + mark + mono)
        lines.append(f"| {m} | " + " | ".join(cells) + " |")
    lines += ["", f"{res['simulations_run']} simulations run ({res['simulations_reused']} reused from the record), "
              f"{res['simulated_seconds']:.0f} simulated s, {res['sim_seconds_per_wall_second_per_worker'] or 0:.1f} "
              f"simulated s per wall s per worker, {res['workers']} worker(s). Criterion and perturbation: "
              "docs/models.md, 'Experiment 2: stability criterion and perturbation'."]
    if "huxley_thesis" in res["min_excitation"]:
        lines.append("`huxley_thesis` is a control, not one of the thesis's models: the same Huxley model with the "
                     "thesis's numerics (random bins, forward Euler, no drift correction, [T] 2.1.2). The published "
                     "checks count only huxley and the Hill models.")
        mt, mh = res["min_excitation"]["huxley_thesis"], res["min_excitation"].get("huxley", {})
        extra = [r for r in regions if mt.get(r) is not None and mh.get(r) is None]
        bins = conf.simulation.n_bins_thesis or HuxleyThesisParams.n_bins  # the kind's default
        if extra and "huxley" in res["min_excitation"]:
            lines.append(f"**With the thesis's numerics ({bins} random bins) Huxley passes the criterion in "
                         f"{', '.join(r.replace('_', ' ') for r in extra)}, where the same model with converged "
                         f"numerics (`huxley`) does not and the static bound says no model can**: the thesis's "
                         f"stabilisation claims are reproduced by its discretisation, not by the model"
                         + (": " + _saw_text(res["huxley_thesis_sawtooth"]) + "." if res.get("huxley_thesis_sawtooth")
                            else "."))
        elif "huxley" in res["min_excitation"]:
            hf = res.get("huxley_thesis_falls") or {}
            if hf.get("runs") and hf["fell"] == hf["runs"]:
                soon = hf["latest_fall_s"] <= hf["excitation_onset_s"] + 0.5
                lines.append(f"With the thesis's numerics ({bins} random bins) every one of its {hf['runs']} runs fell, "
                             f"the last at t = {hf['latest_fall_s']:.3g} s"
                             + (f", within {hf['latest_fall_s'] - hf['excitation_onset_s']:.3g} s of the excitation step "
                                f"at {hf['excitation_onset_s']:g} s: the explicit scheme does not survive the onset on "
                                f"this arm" if soon else "")
                             + "; it stabilises nothing here (its linear verdict, from the equilibrium at the "
                               "activation, is in the linear-stability table).")
            else:
                lines.append(f"With the thesis's numerics ({bins} random bins) Huxley stabilises no region that `huxley` "
                             f"does not: here the thesis's numbers do not come from its numerics.")
    lt = linear_table(res, regions)
    if lt:
        lines += ["", lt]
    from ..stability_bound import notes as bound_notes
    bn = bound_notes(summary)
    if bn:
        lines += ["", bn]
    from ..gap_sensitivity import table as gap_table
    gt = gap_table(res, regions, {r.id: r.label for r in conf.regions})
    if gt:
        lines += ["", gt]
    if res["monotone_violations"]:
        lines.append("Non-monotone searches (an unstable excitation above a stable one): "
                     + "; ".join(f"{k}: {v}" for k, v in res["monotone_violations"].items()) + ".")
    return "\n".join(lines)
