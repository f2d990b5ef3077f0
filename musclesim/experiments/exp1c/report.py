"""Experiment 1c (eccentric force): the figures and report prose of a finished run (``figures``,
``notes``), from saved results only."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..base import save_figure
from ..variants import VARIANTS
from .analysis import _span
from .config import of


def figures(folder: Path, summary: Mapping[str, Any], series: Mapping[str, Mapping[str, np.ndarray]]) -> list[str]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cf = of(summary["parameters"]["config"])
    dt = cf.simulation.dt
    l_opt = cf.initial.l_ce_opt
    f_max = cf.muscle.f_max
    runs = summary["runs"]
    order = [m for m in ("hill_expanded", "hill_simple", "huxley", "hill_expanded_nofv")
             if any(r["model"] == m for r in runs)]
    speeds = sorted({r["speed_m_per_s"] for r in runs})
    cmap = plt.get_cmap("viridis")
    fig, axes = plt.subplots(1, len(order), figsize=(5 * len(order), 4.5), sharey=True, squeeze=False)
    for ax, m, letter in zip(axes[0], order, "ABCD"):
        for i, v in enumerate(speeds):
            r = next(r for r in runs if r["model"] == m and r["speed_m_per_s"] == v)
            s = series[r["id"]]
            col = cmap(i / max(1, len(speeds) - 1))
            for ph, alpha in zip(r["phases"], (1.0, 1.0, 0.3)):
                sp = _span(s["t_s"], ph, dt)
                ax.plot(1e3 * s["l_ce_m"][sp], s["force_N"][sp], color=col, alpha=alpha, lw=1,
                        label=f"{v:g} m/s" if ph["label"] == "stretch" else None)
        ax.plot([1e3 * l_opt], [f_max], "o", color="0.5", ms=7)
        ax.set(title=f"({letter}) {VARIANTS[m].label}", xlabel="l_CE (mm)")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("F_MTC (N)")
    axes[0][0].legend(fontsize=7, title="speed")
    fig.suptitle("Exp 1c: force-length-velocity (stretch, shortening, faded stretch back; cf. thesis Fig. 3.3)")
    return [save_figure(fig, folder, "exp1c_fig3_3.png")]


def notes(summary: Mapping[str, Any]) -> str:
    cf = of(summary["parameters"]["config"])
    c = cf.cycle
    return (f"Each run: from l_MTC = {cf.initial.l_mtc:g} m stretch by "
            f"{c.stretch_up:g} m, shorten by {c.stretch_up + c.shorten_below:g} m, stretch back by "
            f"{c.shorten_below:g} m, all at one speed (our reading of 2.3.3; the thesis gives no lengths). "
            "Forces are compared where the CE passes l_CE,opt.")
