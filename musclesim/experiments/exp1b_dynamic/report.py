"""exp1b_dynamic (dynamic stiffness K(jw)): the figures and report prose of a finished run
(``figures``, ``notes``), from saved results only."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

from ..base import save_figure
from ..variants import VARIANTS
from .protocol import LEVELS


# ---- figures and notes ----------------------------------------------------------------------------
def figures(folder: Path, summary: Mapping[str, Any], series: Mapping[str, Any]) -> list[str]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    res = summary["results"]
    models = summary["models"]
    fig, ax = plt.subplots(2, 3, figsize=(15, 8))
    for j, lev in enumerate(LEVELS):
        for m in models:
            d = res["dynamic_stiffness"][m][lev]
            c, lab = VARIANTS[m].color, VARIANTS[m].label
            ax[0, j].semilogx(d["frequency_Hz"], d["stiffness_N_per_m"], "o-", color=c, ms=3, label=f"{lab} Re K")
            ax[0, j].semilogx(d["frequency_Hz"], d["kb_stiffness_N_per_m"], "s--", color=c, ms=4, mfc="none",
                              label=f"{lab} k of F = k l + b v")
            ax[1, j].semilogx(d["frequency_Hz"], d["damping_Ns_per_m"], "o-", color=c, ms=3, label=lab)
            if lev == "ce" and res["fl_slope_stiffness_N_per_m"].get(m) is not None:
                ax[0, j].axhline(res["fl_slope_stiffness_N_per_m"][m], color=c, ls=":", lw=1)
        for m, v in res["srs_limit_N_per_m"].items():
            if v is not None:
                ax[0, j].axhline(v, color="k", ls="--", lw=1, label="2 a F_max / (lambda h)")
        name = {"ce": "CE: dF_CE / dl_CE", "mtc": "MTC: dF / dl_MTC"}[lev]
        ax[0, j].set(ylabel="stiffness (N/m)", title=f"{name}, stiffness (dotted: a F_max F_L')")
        ax[0, j].set_yscale("symlog", linthresh=10.0)
        ax[1, j].set(ylabel="Im K / w (N s/m)", xlabel="frequency (Hz)", title=f"{name}, damping")
        ax[1, j].set_yscale("symlog", linthresh=1e-3)
    for m in models:
        d = res["ramp_stiffness"][m]
        c, lab = VARIANTS[m].color, VARIANTS[m].label
        ax[0, 2].semilogx(d["mtc"]["duration_ms"], d["mtc"]["stiffness_N_per_m"], "o-", color=c, ms=3,
                          label=f"{lab} MTC")
        ax[0, 2].semilogx(d["ce"]["duration_ms"], d["ce"]["stiffness_N_per_m"], "s--", color=c, ms=3,
                          mfc="none", label=f"{lab} CE")
    for m, v in res["srs_limit_N_per_m"].items():
        if v is not None:
            ax[0, 2].axhline(v, color="k", ls="--", lw=1)
    ax[0, 2].set_yscale("symlog", linthresh=10.0)
    ax[0, 2].set(xlabel="ramp duration (ms)", ylabel="dF / dl at the end of the ramp (N/m)",
                 title=f"fast ramp of {1e3 * summary['parameters']['config']['fast_ramp']['length']:g} mm")
    ax[1, 2].axis("off")
    op = res["operating_point"]
    ax[1, 2].text(0.0, 1.0, "operating point (exp1b, onset of the small stretch):\n" + "\n".join(
        f"{m}: a = {o['activation']:.3f}, l_CE = {1e3 * o['l_ce_m']:.2f} mm, F = {o['force_N']:.3f} N, "
        f"CE out {o['ce_stiffness_N_per_m']:.3g} N/m" for m, o in op.items())
        + "\n\nCE out: Huxley a F_L C2 N0 / lambda (bound bridges),\nHill dF_CE/dl_CE at v = 0",
        va="top", fontsize=8, family="monospace", transform=ax[1, 2].transAxes)
    for a in ax.flat[:5]:
        a.grid(alpha=0.3, which="both")
    ax[0, 0].legend(fontsize=6)
    ax[0, 2].legend(fontsize=6, ncol=2)
    fig.suptitle("Dynamic stiffness K(jw) = dF/dl at the Exp 1b operating point (small sinusoids; "
                 "dashed: Huxley's isometric SRS limit)")
    return [save_figure(fig, folder, "exp1b_dynamic_stiffness.png")]


def notes(summary: Mapping[str, Any]) -> str:
    res = summary["results"]
    f = res["dynamic_stiffness"][summary["models"][0]]["ce"]["frequency_Hz"]
    head = "| model | level | " + " | ".join(f"{x:g} Hz" for x in f) + " |"
    lines = ["Elastic stiffness Re K (N/m) per frequency (damping Im K / w in summary.json):", "", head,
             "|---|---" + "|---" * len(f) + "|"]
    for m, lv in res["dynamic_stiffness"].items():
        for lev, d in lv.items():
            lines.append(f"| {m} | {lev} | " + " | ".join(f"{k:.4g}" for k in d["stiffness_N_per_m"]) + " |")
    lines.append("")
    srs = res["srs_limit_N_per_m"].get("huxley")
    if srs:
        srs_op = res["srs_limit_at_operating_point_N_per_m"]["huxley"]
        bound = res["operating_point"]["huxley"]["ce_stiffness_N_per_m"]
        lines.append(f"Huxley: isometric SRS limit 2 a F_max / (lambda h) = {srs:.4g} N/m "
                     f"(with F_L at the operating point {srs_op:.4g} N/m; "
                     f"the bound bridges' a F_L C2 N0 / lambda {bound:.4g} N/m); "
                     f"CE Re K at {f[-1]:g} Hz is {res['huxley_ce_top_frequency_vs_srs_limit']:.4f} x the isometric limit, "
                     f"{res['huxley_ce_top_frequency_vs_bound_bridges']:.4f} x the bound bridges'.")
        lines.append(f"The isometric limit assumes F_L = 1; at the Exp 1b operating point the CE sits at "
                     f"{1e3 * res['operating_point']['huxley']['l_ce_m']:.2f} mm (F_L = "
                     f"{res['srs_limit_at_operating_point_N_per_m']['huxley'] / srs:.4f}), so the limit there is "
                     f"{res['srs_limit_at_operating_point_N_per_m']['huxley']:.4g} N/m and Re K at {f[-1]:g} Hz is "
                     f"{res['huxley_ce_top_frequency_vs_srs_at_operating_point']:.4f} x it (the rest: attachment and "
                     f"detachment at rates of ~10^3 /s still act at {f[-1]:g} Hz).")
    for m, v in res.get("hill_ce_kb_vs_fl_slope_max_rel_dev", {}).items():
        a = res["hill_ce_re_k_top_frequency"][m]
        lines.append(f"{m}: the CE's k of F_CE = k l_CE + b v_CE (v_CE the velocity of its own implicit step) stays at "
                     f"a F_max F_L' = {res['fl_slope_stiffness_N_per_m'][m]:.4g} N/m to {100 * v:.2g} % at every "
                     f"frequency; Re K rises to {a['measured_N_per_m']:.4g} N/m at {f[-1]:g} Hz only through the "
                     f"backward-difference velocity of the time step (predicted k + b (1 - cos wh)/h = "
                     f"{a['predicted_from_backward_difference_N_per_m']:.4g} N/m at h = {1e6 * a['dt_s']:.3g} us): "
                     f"numerics, not stiffness.")
    lin = "; ".join(f"{m}: " + ", ".join(f"{fr} Hz {max(x.values()):.1e}" for fr, x in d.items())
                    for m, d in res["linearity_rel_change"].items())
    lines.append(f"Linearity: relative change of K at {summary['parameters']['config']['sine']['linearity_factor']:g}x "
                 f"the amplitude -- {lin}; largest CE excursion "
                 + ", ".join(f"{m} {1e6 * v:.3g} um" for m, v in res["ce_excursion_max_m"].items()) + ".")
    return "\n".join(lines)
