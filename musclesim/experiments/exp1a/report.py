"""Experiment 1a (isometric force-length, ramps): the figures and report prose of a finished run
(``figures``, ``notes``), from saved results only."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..base import save_figure
from ..variants import VARIANTS
from .config import of, ramp


def figures(folder: Path, summary: Mapping[str, Any], series: Mapping[str, Mapping[str, np.ndarray]]) -> list[str]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    conf = of(summary["parameters"]["config"])
    l_opt = conf.initial.l_ce_opt
    models = [r["model"] for r in summary["runs"]]
    fig, ax = plt.subplots(2, 2, figsize=(11, 8))
    a, b, c, d = ax.ravel()
    ss = ramp(conf, "small_stretch")
    t_ss0, t_ss1 = ss.t_start, ss.t_start + ss.duration
    for m in models:
        s = series[m]
        var = VARIANTS[m]
        ls = "--" if m == "hill_expanded_nofv" else "-"
        a.plot(s["t_s"], 1e3 * s["l_ce_m"], ls, color=var.color, label=var.label, lw=1)
        b.plot(s["t_s"], s["force_N"], ls, color=var.color, label=var.label, lw=1)
        t = s["t_s"]
        i0 = int(np.argmin(np.abs(t - t_ss0)))
        w = (t >= t_ss0 - 0.005) & (t <= t_ss1 + 0.02)
        c.plot(1e3 * (t[w] - t_ss0), s["force_N"][w] - s["force_N"][i0], ls, color=var.color, label=var.label, lw=1.2)
        d.plot(1e3 * s["l_ce_m"], s["force_N"], ls, color=var.color, label=var.label, lw=1)
    a.axhline(1e3 * l_opt, color="0.5", lw=0.8, ls=":")
    a.set(xlabel="t (s)", ylabel="l_CE (mm)", title="(A) CE length")
    for tt in (t_ss0, t_ss1):
        b.axvline(tt, color="0.6", lw=0.8)
    b.set(xlabel="t (s)", ylabel="F_MTC (N)", title="(B) force")
    c.axvspan(0, 1e3 * (t_ss1 - t_ss0), color="0.9")
    c.axhline(0, color="0.5", lw=0.8)
    c.set(xlabel="time from onset of the small stretch (ms)", ylabel="F - F(onset) (N)",
          title=f"(C) small stretch, {1e3 * ss.velocity:g} mm/s")
    lo, hi = d.get_xlim()
    d.axvspan(lo, 1e3 * l_opt, color="tab:green", alpha=0.08, label="positive stiffness region")
    d.axvspan(1e3 * l_opt, hi, color="tab:orange", alpha=0.08, label="negative stiffness region")
    d.set_xlim(lo, hi)
    d.set(xlabel="l_CE (mm)", ylabel="F_MTC (N)", title="(D) force against CE length")
    for x in (a, b, c, d):
        x.grid(alpha=0.3)
    c.legend(fontsize=8)
    d.legend(fontsize=7, loc="lower center")
    fig.suptitle("Exp 1a: forced stretch and shortening (cf. thesis Fig. 3.1)")
    return [save_figure(fig, folder, "exp1a_fig3_1.png")]


def notes(summary: Mapping[str, Any]) -> str:
    r = summary["results"]
    lines = ["The l_MTC timeline is our reading of Fig. 2.2 (the text's '80 mm/s for 24 ms' cannot reach the "
             "lengths of Fig. 3.1; the stretch from 1.1 s to 1.5 s follows Exp 1b's text). Panel D is drawn against "
             "l_CE; the shaded regions split at l_CE,opt, where the Gaussian F_L peaks."]
    l0 = r.get("l_ce0_mm", {})
    if "hill_expanded" in l0:
        lines.append(f"Hill_expanded starts at l_CE = {l0['hill_expanded']:.2f} mm rather than l_CE0: at zero "
                     "excitation its CE still carries a_min * F_L * f_max (the activation floor that keeps the "
                     "force-velocity inverse defined), which stretches the tendon.")
    return "\n\n".join(lines)
