"""herzog_leonard2002 (cat soleus force enhancement): the figures and report prose of a finished run
(``figures``, ``notes``), from saved results only."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..base import save_figure
from ..variants import VARIANTS


# ---- figures and notes -----------------------------------------------------------------------------------
def figures(folder: Path, summary: Mapping[str, Any], series: Mapping[str, Any]) -> list[str]:
    """Every model beside the measurements, from the saved results."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    models = summary["models"]
    out = []
    speeds = sorted({r["speed_mm_per_s"] for r in summary["runs"]})
    for v in speeds:
        rs = [r for r in summary["runs"] if r["speed_mm_per_s"] == v]
        fig, ax = plt.subplots(len(rs), 1, figsize=(10, 2.3 * len(rs)), sharex=True, squeeze=False)
        for a, r in zip(ax[:, 0], rs):
            s = series[r["id"]]
            a.plot(s["t_s"], s["force_measured_N"], "k-", lw=1.2, label="Herzog & Leonard 2002")
            for m in models:
                a.plot(s["t_s"], s[f"force_{m}_N"], "-", color=VARIANTS[m].color, lw=0.9, label=VARIANTS[m].label)
            a2 = a.twinx()
            a2.plot(s["t_s"], s["length_filtered_mm"], ":", color="0.5", lw=0.8)
            a2.set_ylabel("length (mm, filtered)", color="0.5", fontsize=8)
            a.set_ylabel("force (N)")
            a.set_title(f"trial {r['trial']}: {r['kind'].replace('_', ' ')}, {r['start_mm']:.0f} -> {r['end_mm']:.0f} mm",
                        fontsize=9)
            a.grid(alpha=0.3)
        ax[0, 0].legend(fontsize=7, ncol=2)
        ax[-1, 0].set_xlabel("time (s)")
        fig.suptitle(f"Herzog & Leonard 2002, {v:g} mm/s: measured (black) vs simulated force")
        out.append(save_figure(fig, folder, f"herzog_leonard2002_{v:g}mm_per_s.png"))
    res = summary["results"]
    names = sorted(res["rfe_N"]["measured"], key=lambda n: float(n.split("to")[1][:-2]) - float(n.split("to")[0]))
    if names:
        fig, ax = plt.subplots(1, 2, figsize=(11, 4))
        who = ["measured"] + models
        for j, q in enumerate(("rfe_N", "pfe_N")):
            for k, w in enumerate(who):
                y = [np.mean(list(res[q][w][n].values())) for n in names]
                ax[j].bar(np.arange(len(names)) + (k - len(who) / 2) * 0.8 / len(who), y, width=0.8 / len(who),
                          color="k" if w == "measured" else VARIANTS[w].color,
                          label="Herzog & Leonard 2002" if w == "measured" else VARIANTS[w].label)
            ax[j].set_xticks(np.arange(len(names)), [n.replace("to", " -> ") for n in names])
            ax[j].axhline(0, color="k", lw=0.5)
            ax[j].set(ylabel="force (N)", title=("residual" if q == "rfe_N" else "passive") +
                      " force enhancement (mean over speeds)")
            ax[j].grid(alpha=0.3, axis="y")
        ax[0].legend(fontsize=7)
        out.append(save_figure(fig, folder, "herzog_leonard2002_enhancement.png"))
    return out


def notes(summary: Mapping[str, Any]) -> str:
    """The table model x (the compared numbers), measured values first."""
    res = summary["results"]
    models = summary["models"]
    names = sorted(res["rfe_N"]["measured"], key=lambda n: float(n.split("to")[1][:-2]) - float(n.split("to")[0]))
    lines = ["Force enhancement (N, mean over the stretch speeds) and RMS force error, measured vs each model:", "",
             "| | median RMS error (N) | " + " | ".join(f"RFE {n}" for n in names) + " | "
             + " | ".join(f"PFE {n}" for n in names) + " |", "|---|---" + "|---" * (2 * len(names)) + "|"]
    for w in ["measured"] + models:
        rms = "" if w == "measured" else f"{np.median(list(res['rms_error_N'][w].values())):.2f}"
        lines.append(f"| {'**Herzog & Leonard 2002**' if w == 'measured' else w} | {rms} | "
                     + " | ".join(f"{np.mean(list(res['rfe_N'][w][n].values())):.2f}" for n in names) + " | "
                     + " | ".join(f"{np.mean(list(res['pfe_N'][w][n].values())):.2f}" for n in names) + " |")
    if res.get("excluded"):
        lines += ["", f"Trials left out: {', '.join(res['excluded'])} (the scenario file says why)."]
    return "\n".join(lines)
