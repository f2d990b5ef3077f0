"""wrist_validation (the wrist fit on another model's data): the figures and report prose of a finished
run (``figures``, ``notes``), from saved results only."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

import numpy as np

from musclesim.io import markdown_table
from musclesim.wrist.model import HUXLEY_NAMES


def _pct(x: float) -> str:
    return f"{100 * x:+.1f}"


def tables(summary: Mapping[str, Any]) -> dict[str, str]:
    """The Markdown tables of a run (the ``tables`` hook): ``recovery`` (per noise level),
    ``conditions`` (per condition and level), ``profiles`` (per profiled trial and parameter)."""
    results = summary["results"]
    rows = []
    for lvl, r in results["levels"].items():
        rec = r["recovery"]
        med, mx = rec["median_abs_rel_error"], rec["max_abs_rel_error"]
        rows.append([lvl + (" ([V])" if float(lvl) == results["paper_loss"] else ""),
                     f"{r['vaf_mean_pct']:.2f} ± {r['vaf_sd_pct']:.2f} (min {r['vaf_min_pct']:.2f})",
                     *[f"{100 * med[p]:.1f} ({100 * mx[p]:.0f})" for p in HUXLEY_NAMES],
                     " / ".join(f"{100 * med[p]:.1f}" for p in ("m_hand", "k_hand", "b_hand")),
                     f"{100 * rec['coverage_2se_all']:.0f}"])
    out = {"recovery": markdown_table(
        ["noise loss", "VAF % (mean ± sd)", "h: median (max) abs error %", "f1", "g1", "g3",
         "hand m / k / b median %", "±2 se coverage %"], rows)}
    levels = list(results["levels"])
    crow = []
    for i, c in enumerate(results["levels"][levels[0]]["conditions"]):
        cells = [c["condition"] if len({x["subject"] for x in results["levels"][levels[0]]["conditions"]}) == 1
                 else f"{c['subject']} {c['condition']}"]
        for lvl in levels:
            cc = results["levels"][lvl]["conditions"][i]
            cells.append(f"{cc['vaf']:.1f}; " + " ".join(_pct(cc["rel_error"][p]) for p in HUXLEY_NAMES))
        crow.append(cells)
    out["conditions"] = markdown_table(["condition"] + [f"loss {lvl}: VAF %; error % h f1 g1 g3" for lvl in levels],
                                       crow)
    prow = []
    units = {"h": ("nm", 1e9), "f1": ("1/s", 1.0), "g1": ("1/s", 1.0), "g3": ("1/s", 1.0)}
    for pr in results["profiles"]:
        for name in HUXLEY_NAMES:
            e = pr["params"][name]
            u, sc = units[name]
            lo = ("≤ " if e["lo_open"] else "") + f"{sc * e['lo']:.4g}"
            hi = ("≥ " if e["hi_open"] else "") + f"{sc * e['hi']:.4g}"
            prow.append([pr["condition"], f"{name} ({u})", f"{sc * e['estimate']:.4g}", f"[{lo}, {hi}]",
                         f"{sc * e['truth']:.4g}" if "truth" in e else "", "yes" if e["determined"] else "**no**",
                         "yes" if e.get("covers_truth") else "no"])
    srow = [[d["difference"], f"{d['vaf_mean_pct']:.3f} (min {d['vaf_min_pct']:.3f})",
             *[f"{100 * d['median_abs_rel_error'][p]:.1f} ({100 * d['max_abs_rel_error'][p]:.0f})"
               for p in HUXLEY_NAMES],
             " / ".join(f"{100 * d['median_abs_rel_error'][p]:.1f}" for p in ("m_hand", "k_hand", "b_hand"))]
            for d in results.get("one_at_a_time", [])]
    out["one_at_a_time"] = markdown_table(["difference (alone, no noise)", "VAF %", "h: median (max) abs error %",
                                           "f1", "g1", "g3", "hand m / k / b median %"], srow)
    out["profiles"] = markdown_table(["condition", "parameter", "estimate", "95 % profile interval", "truth",
                                      "determined?", "holds truth?"], prow)
    return out


def figures(folder: Path, summary: Mapping[str, Any], series: Mapping[str, Any]) -> list[str]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..base import save_figure

    profiles = summary["results"].get("profiles", [])
    if not profiles:
        return []
    (Path(folder) / "figures").mkdir(exist_ok=True)
    fig, axes = plt.subplots(1, 4, figsize=(14, 3.4), sharey=True)
    for ax, name in zip(axes, HUXLEY_NAMES):
        for pr in profiles:
            e = pr["params"][name]
            pts = np.array(e["points"])
            z_hat = pts[np.argmin(pts[:, 1]), 0]
            ax.plot(np.exp(pts[:, 0] - z_hat), pts[:, 1] / e["threshold"], marker=".", lw=1, label=pr["condition"])
        ax.axhline(1.0, color="k", ls="--", lw=0.8)
        ax.set_xscale("log")
        ax.set(title=name, xlabel="parameter / estimate", ylim=(0, 3))
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("profile cost rise / 95 % threshold")
    axes[0].legend(fontsize=6)
    fig.suptitle("Profile likelihood of each Huxley parameter on data from another model (paper noise level); "
                 "below the dashed line: inside the 95 % interval", fontsize=9)
    return [save_figure(fig, folder, "wrist_validation_profiles.png")]


def notes(summary: Mapping[str, Any]) -> str:
    r = summary["results"]
    g, s = r["generator"], r["sensor"]
    t = tables(summary)
    lines = [
        f"Data from another model: `{g['kind']}` with {g['n_bins']} bins (seed {g['bin_seed']}), moment arm x "
        f"{g['moment_arm_factor']:g}; torque sensor {s['bandwidth_hz']:g} Hz (damping {s['damping']:g}), residual "
        f"handle inertia {s['residual_inertia']:g} kg m^2, {s['sample_rate_hz']:g} Hz sampling, quantisation "
        f"{s['torque_lsb']:.3g} N m / {s['angle_lsb']:.3g} rad, noise PSD ~ 1/f^{s['noise_beta']:g} at the "
        f"given fraction of the torque variance ([V]'s VAF 96.8 % is {r['paper_loss']:g}). Fitted with the "
        "600-bin `huxley` and the nominal moment arm"
        + (", the sensor's low-pass applied to the model torque (a calibrated sensor)." if r.get("sensor_modelled_in_fit")
           else "; the sensor is not modelled.") + "", "",
        "Recovery per noise level (condition means against the generating values):", "", t["recovery"], "",
        "Per condition (VAF, then relative error of h, f1, g1, g3):", "", t["conditions"], ""]
    if r.get("one_at_a_time"):
        lines += ["Each difference alone (noise-free, the corner conditions): which one moves the estimates.", "",
                  t["one_at_a_time"], ""]
    if r["profiles"]:
        ps = r["profile_summary"]
        lines += [f"Profile-likelihood 95 % intervals at the paper's noise level (hand fixed at the subject's "
                  f"estimate; threshold calibrated by the Newey-West variance). Closed intervals: "
                  + ", ".join(f"{p} {v['determined']}/{v['n']}" for p, v in ps.items()) + "; holding the truth: "
                  + ", ".join(f"{p} {v['covers_truth']}/{v['n']}" for p, v in ps.items()) + ".", "",
                  t["profiles"], ""]
    return "\n".join(lines)
