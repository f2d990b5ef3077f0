"""Experiment 1b (short-range stiffness): the figures and report prose of a finished run (``figures``,
``notes``), from saved results only."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..base import save_figure
from ..fit import segment_bounds
from ..variants import VARIANTS
from .config import of
from .protocol import _stretch


def figures(folder: Path, summary: Mapping[str, Any], series: Mapping[str, Mapping[str, np.ndarray]]) -> list[str]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    conf = of(summary["parameters"]["config"])
    res = summary["results"]
    nseg = conf.analysis.n_segments
    v_ex = conf.analysis.example_velocity
    fig, (a, b, c) = plt.subplots(1, 3, figsize=(15, 4.5))
    runs = summary["runs"]
    models = list(dict.fromkeys(r["model"] for r in runs))
    for m in models:
        var = VARIANTS[m]
        mr = min((r for r in runs if r["model"] == m), key=lambda r: abs(r["velocity_m_per_s"] - v_ex))
        tt, _, F, _ = _stretch(conf, mr, series[mr["id"]])
        a.plot(1e3 * tt, F - F[0], color=var.color, label=var.label)
        seg = np.arange(nseg)
        b.plot(seg, res["stiffness_N_per_m"][m], "o-", color=var.color, label=var.label, ms=3)
        c.plot(seg, res["damping_Ns_per_m"][m], "o-", color=var.color, label=var.label, ms=3)
    mr0 = min(runs, key=lambda r: abs(r["velocity_m_per_s"] - v_ex))
    starts, ends = segment_bounds(int(mr0["stretch_steps"]), nseg, conf.analysis.edge_frames)
    for e in np.unique(np.concatenate((starts, ends))):
        a.axvline(1e3 * e * conf.simulation.dt, color="0.85", lw=0.6)
    a.axhline(0, color="0.5", lw=0.8)
    a.set(xlabel="time from onset (ms)", ylabel="F - F(onset) (N)",
          title=f"(A) response to {1e3 * mr0['velocity_m_per_s']:g} mm/s, {nseg} segments")
    b.axhline(0, color="0.5", lw=0.8)
    b.set(xlabel="segment", ylabel="k (N/m)", title="(B) fitted stiffness")
    c.axhline(0, color="0.5", lw=0.8)
    c.set(xlabel="segment", ylabel="b (N s/m)", title="(C) fitted damping")
    for x in (a, b, c):
        x.grid(alpha=0.3)
    b.legend(fontsize=8)
    fig.suptitle(f"Exp 1b: dF = k dl + b dv per segment across {len(res['velocities_mm_per_s'])} velocities "
                 "(cf. thesis Fig. 3.2)")
    return [save_figure(fig, folder, "exp1b_fig3_2.png")]


def notes(summary: Mapping[str, Any]) -> str:
    r = summary["results"]
    lines = ["Stiffness k and damping b are in SI units (N/m, N s/m) with f_max = 1 N. The thesis's absolute values "
             "(0.414 N/m, 115.76 N s/m) cannot be SI values for a 0.4 mm stretch of an f_max = 1 N muscle "
             "(k dl would be 0.17 mN, b dv 0.46 N); compare the ratios and the shapes over the segments.",
             "Segments are increments over each segment (our reading of 2.3.2; see musclesim/experiments/fit.py)."]
    oc = r.get("onset_referenced", {})
    if "stiffness_ratio" in oc:
        lines.append(f"With the other reading (increments accumulated from the onset), the peak-stiffness ratio "
                     f"Huxley / Hill_expanded is {oc['stiffness_ratio']:.3g}.")
    lines.append("Fit RMS residual per model (N): "
                 + ", ".join(f"{m} {v:.2g}" for m, v in r["fit_rms_residual_N"].items()) + ".")
    lines += _thesis_numerics_note(summary)
    return "\n\n".join(lines)


def _thesis_numerics_note(summary: Mapping[str, Any]) -> list[str]:
    """Do the thesis's Exp 1b numbers come from its numerics? (the huxley_thesis control)"""
    r = summary["results"]
    ours = r.get("stiffness_ratio_huxley_thesis")
    entry = summary["thesis"].get("stiffness_ratio")
    if ours is None or entry is None:
        return []
    ref, tol = float(entry["value"]), float(entry.get("rel_tol", 0.0))
    verdict = "agrees" if abs(ours - ref) <= tol * abs(ref) else "does not agree"
    res = r.get("equilibrium_residual_at_onset_N", {})
    f0 = r["force_at_onset_N"]
    return [f"**Control with the thesis's own numerics** (`huxley_thesis`: the same Huxley model with "
            f"random bins, forward Euler and no drift correction, [T] 2.1.2): peak-stiffness ratio "
            f"Huxley / Hill_expanded {ours:.3g}, beside `huxley`'s {r.get('stiffness_ratio', float('nan')):.3g} "
            f"and the thesis's {ref:g}: it {verdict} with the thesis (tolerance {100 * tol:g} %), so the "
            f"thesis's ratio {'may' if verdict == 'agrees' else 'does not'} come from its numerics. The scheme "
            f"drifts: at the onset of the small stretch F_SE - F_CE - F_PE = "
            f"{res.get('huxley_thesis', float('nan')):.3g} N (`huxley`: {res.get('huxley', float('nan')):.2g} N) "
            f"and the MTC force is {f0.get('huxley_thesis', float('nan')):.3g} N instead of "
            f"{f0.get('huxley', float('nan')):.3g} N: from the slack-tendon start, the first active Euler step "
            f"shortens the CE by lambda X/N before the tendon can take up the load (docs/models.md, "
            f"'Thesis numerics')."]
