"""wrist (Vardy et al.: perturbations and the Huxley fit): the figures and report prose of a finished
run (``figures``, ``notes``), from saved results only."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..wrist_common import HUXLEY_PARAMS
from .config import of


# ---- figures ----------------------------------------------------------------------------------------
def _fit_figures(folder: Path, runs: list[Mapping[str, Any]], series, results: Mapping[str, Any], prefix: str,
                 plt) -> list[str]:
    out = []
    fits = [r for r in runs if r.get("kind") == "fit"]
    if not fits:
        return out
    conds = list(dict.fromkeys(r["condition"] for r in fits))
    Ts = sorted({r["initial_torque"] for r in fits if r["initial_torque"] is not None})
    vs = sorted({r["velocity"] for r in fits if r["velocity"] is not None})
    grid = bool(Ts and vs)
    nr, nc = (len(Ts), len(vs)) if grid else (1, len(conds))
    fig, axes = plt.subplots(nr, nc, figsize=(2.6 * nc + 1, 2.2 * nr + 1), squeeze=False, sharex=True)
    for i in range(nr):
        for j in range(nc):
            ax = axes[i][j]
            sel = [r for r in fits if (r["initial_torque"] == Ts[i] and r["velocity"] == vs[j])] if grid else \
                [r for r in fits if r["condition"] == conds[j]]
            if not sel:
                ax.set_visible(False)
                continue
            n = min(series[r["id"]]["t_from_onset_s"].shape[0] for r in sel)
            t = 1e3 * series[sel[0]["id"]]["t_from_onset_s"][:n]
            meas = np.mean([series[r["id"]]["torque_smoothed_Nm"][:n] for r in sel], axis=0)
            fitd = np.mean([series[r["id"]]["torque_fit_Nm"][:n] for r in sel], axis=0)
            ax.plot(t, meas, "k-", lw=1.2, label="measured")
            ax.plot(t, fitd, "r--", lw=1.2, label="fitted")
            ax.set_title(f"{vs[j]:g} rad/s, {Ts[i]:g} N m" if grid else conds[j], fontsize=8)
            ax.tick_params(labelsize=7)
            if i == nr - 1:
                ax.set_xlabel("time from onset (ms)", fontsize=8)
            if j == 0:
                ax.set_ylabel("torque (N m)", fontsize=8)
    axes[0][0].legend(fontsize=7)
    vaf = results.get("vaf_mean_pct")
    fig.suptitle("Measured (solid) and fitted (dashed) wrist torque, mean over subjects and repetitions "
                 f"(cf. [V] Fig. 3); VAF {vaf:.2f} %" if vaf is not None else "", fontsize=9)
    fig.tight_layout()
    name = f"figures/{prefix}fig3_torque_fits.png"
    fig.savefig(folder / name, dpi=100)
    plt.close(fig)
    out.append(name)
    group = results.get("group_by_torque_velocity")
    if grid and group:
        fig, axes = plt.subplots(1, 4, figsize=(14, 3.4))
        for ax, prm, unit, scale in zip(axes, HUXLEY_PARAMS, ("nm", "1/s", "1/s", "1/s"), (1e9, 1, 1, 1)):
            for T in Ts:
                row = group.get(f"{T:g}", {})
                xs = [v for v in vs if f"{v:g}" in row]
                m = [row[f"{v:g}"][prm]["mean"] * scale for v in xs]
                sd = [(row[f"{v:g}"][prm]["sd"] or 0.0) * scale / max(1, row[f"{v:g}"][prm]["n"]) ** 0.5 for v in xs]
                ax.errorbar(xs, m, yerr=sd, marker="o", ms=4, capsize=2, label=f"{T:g} N m")
            ax.set(title=prm, xlabel="velocity (rad/s)", ylabel=f"{prm} ({unit})")
            ax.grid(alpha=0.3)
        axes[0].legend(fontsize=7, title="initial torque")
        fig.suptitle("Estimated Huxley parameters per velocity and initial torque, mean +- s.e.m. over subjects "
                     "(cf. [V] Fig. 4)", fontsize=9)
        fig.tight_layout()
        name = f"figures/{prefix}fig4_parameters.png"
        fig.savefig(folder / name, dpi=100)
        plt.close(fig)
        out.append(name)
    return out


def figures(folder: Path, summary: Mapping[str, Any], series: Mapping[str, Mapping[str, np.ndarray]]) -> list[str]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder = Path(folder)
    (folder / "figures").mkdir(exist_ok=True)
    runs = summary["runs"]
    results = dict(summary["results"])
    out = []
    nom = [r for r in runs if r.get("kind") == "nominal"]
    if nom:
        Ts = sorted({r["initial_torque"] for r in nom})
        fig, axes = plt.subplots(1, len(Ts), figsize=(4.2 * len(Ts), 3.6), squeeze=False, sharey=True)
        cmap = plt.get_cmap("viridis")
        vs = sorted({r["velocity"] for r in nom})
        onset = of(summary["parameters"]["config"]).protocol.onset
        for ax, T in zip(axes[0], Ts):
            for r in sorted((r for r in nom if r["initial_torque"] == T), key=lambda r: r["velocity"]):
                s = series[r["id"]]
                c = cmap(vs.index(r["velocity"]) / max(1, len(vs) - 1))
                ax.plot(1e3 * (s["t_s"] - onset), s["torque_Nm"], color=c, lw=1, label=f"{r['velocity']:g} rad/s")
            ax.axvspan(0, 60, color="0.9", zorder=0)
            ax.set(title=f"initial torque {T:g} N m", xlabel="time from onset (ms)")
            ax.grid(alpha=0.3)
        axes[0][0].set_ylabel("interaction torque (N m)")
        axes[0][0].legend(fontsize=7)
        fig.suptitle("Nominal subject, MuJoCo wrist model: torque response to 0.15 rad ramp-and-hold extension "
                     "(shaded: the 60 ms fit window)", fontsize=9)
        fig.tight_layout()
        fig.savefig(folder / "figures/wrist_nominal_responses.png", dpi=100)
        plt.close(fig)
        out.append("figures/wrist_nominal_responses.png")
    out += _fit_figures(folder, runs, series, results, "" if summary.get("kind") == "fit" else "demo_", plt)
    return out


def notes(summary: Mapping[str, Any]) -> str:
    r = summary["results"]
    lines = []
    if "vaf_mean_pct" in r:
        lines.append(f"Fit: {r['n_subjects']} subject(s), {r['n_trials']} trial(s), {r.get('n_skipped', 0)} skipped; "
                     f"VAF {r['vaf_mean_pct']:.2f} +- {r['vaf_sd_pct'] or 0:.2f} % (min condition "
                     f"{r['vaf_min_condition_pct']:.2f} %), [V]: 96.8 +- 1.2 %. Fit wall time "
                     f"{r['fit_wall_seconds']:.1f} s.")
        if r.get("trade_offs"):
            pairs = ", ".join(f"{p['pair'][0]}-{p['pair'][1]} ({p['mean_correlation']:+.2f})" for p in r["trade_offs"])
            lines.append(f"Parameters that trade off (mean |correlation| > 0.9 over fits): {pairs}.")
        if "median_rel_stderr" in r:
            se = r["median_rel_stderr"]
            loose = [p for p, v in se.items() if v > 0.5]
            lines.append("Median relative standard error per trial fit (Newey-West): "
                         + ", ".join(f"{p} {100 * v:.3g} %" for p, v in se.items())
                         + (f"; {', '.join(loose)} not determined by these data (> 50 %)." if loose else "."))
        if "recovery" in r:
            rec = r["recovery"]
            errs = ", ".join(f"{p} {100 * v:.2g} %" for p, v in rec["max_abs_rel_error"].items())
            lines.append(f"Recovery against the synthetic truth (max |relative error| of condition means): {errs}; "
                         f"coverage of +-2 stderr: {100 * rec['coverage_2se_all']:.0f} %. These recordings come from "
                         "the fitted model itself; `musclesim run wrist_validation` fits data from another model "
                         "(recovery per noise level and condition, profile-likelihood intervals).")
    return " ".join(lines)
