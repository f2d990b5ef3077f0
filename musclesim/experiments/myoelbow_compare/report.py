"""Figures and report prose of ``myoelbow_compare``, from the saved summary and series only."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..base import save_figure
from ..variants import VARIANTS
from .config import MUJOCO

__all__ = ["figures", "notes"]


def _style(model: str) -> tuple[str, str]:
    if model == MUJOCO:
        return "MuJoCo's muscle (original)", "k"
    return VARIANTS[model].label, VARIANTS[model].color


def figures(folder: Path, summary: Mapping[str, Any], series: Mapping[str, Any]) -> list[str]:
    """The pattern (elbow angle, biceps force), and the stretch (each flexor's force change) per tendon."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = []
    pat = [r for r in summary["runs"] if r["part"] == "pattern"]
    cfg = summary["parameters"]["config"]
    flexors = cfg["muscles"]["flexors"]
    fig, ax = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    s0 = series[pat[0]["id"]]
    ax[0].plot(s0["t_s"], s0["u_flexor"], color="tab:red", label="flexors")
    ax[0].plot(s0["t_s"], s0["u_extensor"], color="tab:blue", label="extensors")
    ax[0].set(ylabel="excitation", title="myoElbow: the same excitation for every model")
    ax[0].legend(fontsize=8)
    for r in pat:
        s = series[r["id"]]
        label, c = _style(r["model"])
        ax[1].plot(s["t_s"], s["angle_rad"], color=c, lw=1.2 if r["model"] == MUJOCO else 0.9, label=label)
        ax[2].plot(s["t_s"], s[f"force_{flexors[0]}_N"], color=c, lw=1.2 if r["model"] == MUJOCO else 0.9)
    ax[1].set(ylabel="elbow flexion (rad)")
    ax[1].legend(fontsize=7, ncol=2)
    ax[2].set(ylabel=f"{flexors[0]} force (N)", xlabel="time (s)")
    for a in ax:
        a.grid(alpha=0.3)
    out.append(save_figure(fig, folder, "myoelbow_compare_pattern.png"))

    st = [r for r in summary["runs"] if r["part"] == "stretch"]
    tendons = [t for t in cfg["stretch"]["tendons"]]
    s_cfg = cfg["stretch"]
    fig, ax = plt.subplots(len(tendons), len(flexors), figsize=(4 * len(flexors), 3.2 * len(tendons)),
                           squeeze=False, sharex=True)
    for i, tn in enumerate(tendons):
        for j, n in enumerate(flexors):
            a = ax[i, j]
            tops = {}
            for r in st:
                if r["model"] != MUJOCO and r["tendon"] != tn:
                    continue
                s = series[r["id"]]
                t = (np.asarray(s["t_s"]) - s_cfg["settle_s"]) * 1e3
                f = np.asarray(s[f"force_{n}_N"])
                i0 = int(np.flatnonzero(t <= 1e-9)[-1])
                keep = (t >= -10) & (t <= (s_cfg["ramp_s"] + 2 * s_cfg["probe_s"] + 0.05) * 1e3)
                label, c = _style(r["model"])
                a.plot(t[keep], f[keep] - f[i0], color=c, lw=1.2 if r["model"] == MUJOCO else 0.9, label=label)
                tops[r["model"]] = float(np.max(f[keep] - f[i0]))
            others = [v for k, v in tops.items() if k != "hill_srs"]
            if "hill_srs" in tops and others and tops["hill_srs"] > 1.5 * max(others):  # keep the others readable
                a.set_ylim(top=1.3 * max(others))
                a.text(0.98, 0.95, f"hill_srs off scale (peak {tops['hill_srs']:.0f} N)", transform=a.transAxes,
                       ha="right", va="top", fontsize=7, color=VARIANTS["hill_srs"].color)
            a.axvspan(0, s_cfg["ramp_s"] * 1e3, color="0.9")
            a.axvline((s_cfg["ramp_s"] + s_cfg["probe_s"]) * 1e3, color="0.5", ls=":", lw=0.8)
            a.set_title(f"{n}, {tn} tendon", fontsize=9)
            a.grid(alpha=0.3)
            if j == 0:
                a.set_ylabel("force - force before (N)")
            if i == len(tendons) - 1:
                a.set_xlabel("time from the stretch onset (ms)")
    ax[0, 0].legend(fontsize=6)
    fig.suptitle(f"Fast stretch: {s_cfg['amplitude_rad']:g} rad extension in {s_cfg['ramp_s'] * 1e3:g} ms (grey), "
                 f"flexors at excitation {s_cfg['excitation']:g}; dotted: the held-stiffness probe", fontsize=10)
    out.append(save_figure(fig, folder, "myoelbow_compare_stretch.png"))
    return out


def notes(summary: Mapping[str, Any]) -> str:
    """The two tables: the pattern (angle difference, peak forces) and the stretch stiffnesses."""
    res = summary["results"]
    cfg = summary["parameters"]["config"]
    flexors = cfg["muscles"]["flexors"]
    names = list(next(iter(res["pattern"].values()))["peak_force_N"])
    lines = ["Excitation pattern, elbow free (MyoSuite's 2 ms step): elbow-angle difference to MuJoCo's muscles "
             "and peak force per muscle (N):", "",
             "| model | RMS angle diff (rad) | max angle diff (rad) | " + " | ".join(names) + " |",
             "|---|---|---|" + "---|" * len(names)]
    for m, p in res["pattern"].items():
        lines.append(f"| {m} | {p['angle_rms_diff_rad']:.3f} | {p['angle_max_diff_rad']:.3f} | "
                     + " | ".join(f"{p['peak_force_N'][n]:.0f}" for n in names) + " |")
    s = cfg["stretch"]
    lines += ["", f"Fast stretch ({s['amplitude_rad']:g} rad in {s['ramp_s'] * 1e3:g} ms, flexors at {s['excitation']:g}): "
              f"stiffness of each flexor in N/mm of MTC stretch, peak (during the stretch) / held "
              f"({s['probe_s'] * 1e3:g} ms after) / relaxed ({s['static_s'] * 1e3:g} ms after):", "",
              "| model | tendon | " + " | ".join(flexors) + " |", "|---|---|" + "---|" * len(flexors)]
    for m, per_t in res["stretch"].items():
        for tn, per in per_t.items():
            lines.append(f"| {m} | {tn} | " + " | ".join(
                f"{per[n]['k_peak_N_per_mm']:.1f} / {per[n]['k_held_N_per_mm']:.1f} / {per[n]['k_static_N_per_mm']:.1f}"
                for n in flexors) + " |")
    lines += ["", "Reading: a Hill muscle's force rises during the stretch through its force-velocity relation and "
              "falls back to its force-length slope when the motion stops (with a rigid tendon at once, with a "
              "compliant one as the tendon recoils); the cross-bridge (Huxley) muscle's attached bridges are "
              "stretched elastically and hold the force after the motion until they detach (tens of ms): the "
              "short-range stiffness. Through the converted, compliant tendon (MyoSuite's tendons are long) the "
              "tendon's recoil dominates the held force of every kind, so the difference is seen best with the "
              "rigid tendon; hill_srs adds an explicit short-range element that does not decay."]
    return "\n".join(lines)
