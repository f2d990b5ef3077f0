"""kirsch1994 (cat soleus impedance): the figures and report prose of a finished run (``figures``,
``notes``), from saved results only."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..base import save_figure
from ..variants import VARIANTS


# ---- figures and notes ---------------------------------------------------------------------------------
def figures(folder: Path, summary: Mapping[str, Any], series: Mapping[str, Any]) -> list[str]:
    """Every model beside the measurements, from the saved results."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..cat_soleus_data import kirsch1994 as kirsch_data

    res, models = summary["results"], summary["models"]
    data = kirsch_data()
    pert = res["perturbation"]
    out = []
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
    for j, (fig_key, q, unit) in enumerate((("fig12_k", "K_N_per_mm", "N/mm"), ("fig12_d", "B_Ns_per_mm", "N s/mm"))):
        d = data[fig_key]["soleus"]
        ax[j].plot(d["x"], d["y"], "ko", ms=4, mfc="none", label="Kirsch et al. 1994, soleus")
        for m in models:
            imp = res["impedance"][m]
            ax[j].plot(imp["force_N"], imp[q], "o-", color=VARIANTS[m].color, ms=3, label=VARIANTS[m].label)
        ax[j].set(xlabel="steady force (N)", ylabel=f"{q[0]} ({unit})",
                  title=f"{'stiffness K' if q[0] == 'K' else 'damping B'} vs force "
                        f"({pert['amplitude_mm']:g} mm, {pert['bandwidth_Hz']:g} Hz; Fig. 12)")
        ax[j].set_yscale("symlog", linthresh=0.5 if q[0] == "K" else 0.005)
        ax[j].grid(alpha=0.3)
    ax[0].legend(fontsize=7)
    out.append(save_figure(fig, folder, "kirsch1994_fig12.png"))

    labels = sorted({lab for m in models for lab in res["fig3_response"][m]}, reverse=True)
    if labels:
        fig, ax = plt.subplots(3, len(labels), figsize=(5.5 * len(labels), 9), squeeze=False)
        for j, lab in enumerate(labels):
            for i, (fig_key, col, yl) in enumerate((("fig3_gain", "gain_N_per_mm", "gain (N/mm)"),
                                                    ("fig3_phase", "phase_deg", "phase (deg)"),
                                                    ("fig3_coherence", "coherence", "coherence"))):
                if lab in data[fig_key]:
                    d = data[fig_key][lab]
                    ax[i, j].plot(d["x"], d["y"], "ko", ms=3, mfc="none", label="Kirsch et al. 1994")
                for m in models:
                    r = res["fig3_response"][m].get(lab)
                    if r:
                        ax[i, j].plot(r["frequency_Hz"], r[col], "-", color=VARIANTS[m].color, lw=1,
                                      label=VARIANTS[m].label)
                ax[i, j].set(ylabel=yl, xlabel="frequency (Hz)")
                ax[i, j].grid(alpha=0.3)
            ax[0, j].set_yscale("log")
            ax[0, j].set_title(f"{summary['parameters']['config']['figure3']['amplitude_mm']:g} mm, {lab} bandwidth, "
                               f"{summary['parameters']['config']['figure3']['force_N']:g} N (Fig. 3)")
        ax[0, 0].legend(fontsize=7)
        out.append(save_figure(fig, folder, "kirsch1994_fig3.png"))
    return out


def notes(summary: Mapping[str, Any]) -> str:
    """The table model x (the compared numbers), measured values first."""
    res = summary["results"]
    ref = res["kirsch_soleus"]
    lines = [f"Cat soleus impedance vs Kirsch et al. 1994 (spring-damper fitted over "
             f"{res['perturbation']['fit_band_Hz'][0]:g}-{res['perturbation']['fit_band_Hz'][1]:g} Hz; "
             f"{res['perturbation']['amplitude_mm']:g} mm, {res['perturbation']['bandwidth_Hz']:g} Hz):", "",
             "| model | K/F slope (1/mm) | B/F slope (s/mm) | R^2 of K(F) | VAF at the force nearest 5 N | "
             + " | ".join(f"Fig. 3 {lab}: gain RMS rel. error, phase RMS error (deg)"
                          for lab in next(iter(res["fig3_error"].values()), {})) + " |",
             "|---|---|---|---|---" + "|---" * len(next(iter(res["fig3_error"].values()), {})) + "|",
             f"| **Kirsch et al. 1994, soleus** | {ref['K']['slope']:.3g} | {ref['B']['slope']:.3g} | "
             f"{ref['K']['r2']:.3f} | | " + " | ".join("" for _ in next(iter(res["fig3_error"].values()), {})) + " |"]
    for m, s in res["slopes"].items():
        imp = res["impedance"][m]
        i5 = int(np.argmin([abs(F - 5.0) for F in imp["nominal_force_N"]]))
        errs = res["fig3_error"][m]
        lines.append(f"| {m} | {s['K']['slope']:.3g} | {s['B']['slope']:.3g} | {s['K']['r2']:.3f} | {imp['vaf'][i5]:.3f} | "
                     + " | ".join(f"{e['gain_rms_rel']:.2f}, {e['phase_rms_deg']:.1f}" for e in errs.values()) + " |")
    return "\n".join(lines)
