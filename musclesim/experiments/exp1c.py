"""Experiment 1c (thesis 2.3.3, Fig. 3.3): force-length-velocity curves.

For every speed each model, fully excited, starts in the negative flank (l_CE0 > l_CE,opt), is stretched
by ``cycle.stretch_up``, shortened through l_CE,opt to ``cycle.shorten_below`` under the start, and
stretched back to the start, all at that speed (durations scale with 1/speed, lengths stay equal).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

import numpy as np

from .hill_controls import SCHEMA as HILL_CONTROLS
from .base import (EXCITATION_SCHEMA, INITIAL_SCHEMA, MUSCLE_SCHEMA, OUTPUT_SCHEMA, SIM_SCHEMA, RunSpec, check,
                   detail_windows, grid, keep_mask, muscle_overrides, ramp_profile, save_figure, steps,
                   step_excitation)
from .config import Key, Table
from .protocol import Outcome, RunOptions, run_planned
from .variants import VARIANTS

__all__ = ["SCHEMA", "THESIS_KEYS", "CLAIM_KEYS", "plan", "run", "analyse", "figures", "notes"]

SCHEMA: dict[str, Any] = {
    "simulation": SIM_SCHEMA,
    "muscle": MUSCLE_SCHEMA,
    "initial": INITIAL_SCHEMA,
    "excitation": EXCITATION_SCHEMA,
    "cycle": Table({
        "t_start": Key("float", "s", lo=0.0, doc="start of the first stretch"),
        "stretch_up": Key("float", "m", lo=0.0, lo_open=True, doc="first stretch above the start length"),
        "shorten_below": Key("float", "m", lo=0.0, lo_open=True, doc="shortening below the start length"),
        "speeds": Key("floats", "m/s", lo=0.0, lo_open=True, min_len=1),
        "tail": Key("float", "s", lo=0.0),
    }),
    "analysis": Table({
        "early_fraction": Key("float", "-", lo=0.0, lo_open=True, hi=1.0,
                              doc="part of the first stretch in which the onset force peak is measured"),
        "top_fraction": Key("float", "-", lo=0.0, lo_open=True, hi=1.0,
                            doc="last part of the first stretch (the longest lengths) where the top force is taken"),
    }),
    "output": OUTPUT_SCHEMA,
    "hill_controls": HILL_CONTROLS,
}
THESIS_KEYS: tuple[str, ...] = ()
CLAIM_KEYS = ("huxley_higher_concentric_force", "huxley_excess_grows_with_speed", "hill_force_drops_with_speed",
              "huxley_eccentric_onset_peak_grows", "huxley_top_peak_higher")


def _run_id(model: str, v: float) -> str:
    return f"{model}_v{1e3 * v:.0f}mm_s"


def _phases(cfg: Mapping[str, Any], v: float) -> list[dict[str, Any]]:
    c = cfg["cycle"]
    dt = cfg["simulation"]["dt"]
    t = c["t_start"]
    out = []
    for label, sign, length in (("stretch", 1.0, c["stretch_up"]), ("shorten", -1.0, c["stretch_up"] + c["shorten_below"]),
                                ("stretch_back", 1.0, c["shorten_below"])):
        d = steps(length / v, dt) * dt
        out.append({"label": label, "t_start": t, "velocity": sign * v, "duration": d})
        t += d
    return out


def plan(cfg: Mapping[str, Any], variants: list[str]) -> list[RunSpec]:
    """The :class:`~musclesim.experiments.base.RunSpec` of every run of this scenario for ``variants`` (used by :func:`~musclesim.experiments.protocol.run_planned`)."""
    sim, ini, c = cfg["simulation"], cfg["initial"], cfg["cycle"]
    dt = sim["dt"]
    runs = []
    for v in c["speeds"]:
        ph = _phases(cfg, v)
        t_end = ph[-1]["t_start"] + ph[-1]["duration"] + c["tail"]
        t = grid(t_end, dt)
        l, vel = ramp_profile(t.shape[0], dt, ini["l_mtc"], ph)
        u = step_excitation(t, dt, cfg["excitation"])
        keep = keep_mask(t.shape[0], dt, cfg["output"]["stride"], detail_windows(cfg))
        for name in variants:
            over = muscle_overrides(cfg, name, l_ce_opt=ini["l_ce_opt"], l_mtc0=ini["l_mtc"], l_ce0=ini["l_ce0"])
            runs.append(RunSpec(id=_run_id(name, v), variant=name, overrides=over, t=t, l_mtc=l, v_mtc=vel,
                                excitation=u, keep=keep, meta={"speed_m_per_s": v, "phases": ph}))
    return runs


def _span(t: np.ndarray, ph: Mapping[str, Any], dt: float) -> np.ndarray:
    return np.flatnonzero((t >= ph["t_start"] - 0.5 * dt) & (t <= ph["t_start"] + ph["duration"] + 0.5 * dt))


def run(cfg: Mapping[str, Any], variants: list[str], opts: RunOptions) -> Outcome:
    """Every run of :func:`plan`, executed (:func:`.protocol.run_planned`)."""
    return run_planned(plan, cfg, variants, opts)


def analyse(cfg: Mapping[str, Any], outcome: Outcome) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """Results and checks, with the Hill-side controls of ``[hill_controls]`` (:mod:`.hill_controls`)."""
    res, checks = _analyse(cfg, outcome)
    from .hill_controls import attach
    hc = attach(cfg, outcome, checks, run=run, analyse=_analyse)
    if hc is not None:
        res["hill_controls"] = hc
    return res, checks


def _analyse(cfg: Mapping[str, Any], outcome: Outcome) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    runs, series = outcome.runs, outcome.series
    dt = cfg["simulation"]["dt"]
    l_opt = cfg["initial"]["l_ce_opt"]
    frac = cfg["analysis"]["early_fraction"]
    top_frac = cfg["analysis"]["top_fraction"]
    models = list(dict.fromkeys(r["model"] for r in runs))
    speeds = sorted({r["speed_m_per_s"] for r in runs})
    res: dict[str, Any] = {"speeds_m_per_s": speeds, "concentric_force_at_l_ce_opt_N": {},
                           "eccentric_force_at_l_ce_opt_N": {}, "eccentric_onset_peak_N": {}, "top_force_N": {}}
    for m in models:
        for key in ("concentric_force_at_l_ce_opt_N", "eccentric_force_at_l_ce_opt_N", "eccentric_onset_peak_N",
                    "top_force_N"):
            res[key][m] = []
        for v in speeds:
            r = next(r for r in runs if r["model"] == m and r["speed_m_per_s"] == v)
            s = series[r["id"]]
            t, F, lce = s["t_s"], s["force_N"], s["l_ce_m"]
            st, sh, back = (_span(t, ph, dt) for ph in r["phases"])
            res["concentric_force_at_l_ce_opt_N"][m].append(float(F[sh[np.argmin(np.abs(lce[sh] - l_opt))]]))
            res["eccentric_force_at_l_ce_opt_N"][m].append(float(F[back[np.argmin(np.abs(lce[back] - l_opt))]]))
            lm = s["l_mtc_m"][st]
            early = st[lm - lm[0] <= frac * (lm[-1] - lm[0])]
            res["eccentric_onset_peak_N"][m].append(float(F[early].max() - F[st[0]]))
            top = st[lm - lm[0] >= (1.0 - top_frac) * (lm[-1] - lm[0])]
            res["top_force_N"][m].append(float(F[top].max()))

    checks = []
    conc = res["concentric_force_at_l_ce_opt_N"]
    hills = [m for m in ("hill_expanded", "hill_simple") if m in models]
    if "huxley" in models and hills:
        ok = all(h > x for m in hills for h, x in zip(conc["huxley"], conc[m]))
        checks.append(check(cfg, "huxley_higher_concentric_force", ok,
                            "during shortening, at l_CE = l_CE,opt, Huxley's force exceeds every Hill model's at every "
                            "speed", speeds_m_per_s=speeds, **{f"{m}_N": conc[m] for m in ["huxley"] + hills}))
    if "huxley" in models and "hill_expanded" in models and len(speeds) > 1:
        ex = np.array(conc["huxley"]) - np.array(conc["hill_expanded"])
        res["concentric_excess_over_hill_expanded_N"] = ex
        checks.append(check(cfg, "huxley_excess_grows_with_speed", bool(np.all(np.diff(ex) > 0)),
                            "Huxley - Hill_expanded concentric force at l_CE,opt increases with every speed step",
                            speeds_m_per_s=speeds, excess_N=ex))
    if hills and len(speeds) > 1:
        ok = all(bool(np.all(np.diff(conc[m]) < 0)) for m in hills)
        checks.append(check(cfg, "hill_force_drops_with_speed", ok,
                            "Hill models' concentric force at l_CE,opt decreases with every speed step",
                            speeds_m_per_s=speeds, **{f"{m}_N": conc[m] for m in hills}))
    if "huxley" in models and "hill_expanded" in models and len(speeds) > 1:
        pk = np.array(res["eccentric_onset_peak_N"]["huxley"])
        pe = np.array(res["eccentric_onset_peak_N"]["hill_expanded"])
        checks.append(check(cfg, "huxley_eccentric_onset_peak_grows",
                            bool(pk[-1] > pe[-1] and np.all(np.diff(pk) > 0)),
                            f"force rise above the onset force in the first {100 * frac:g} % of the first stretch: "
                            "Huxley's increases with every speed step and exceeds Hill_expanded's at the top speed",
                            speeds_m_per_s=speeds, huxley_onset_rise_N=pk, hill_expanded_onset_rise_N=pe))
    if "huxley" in models and "hill_expanded" in models:
        th, te = np.array(res["top_force_N"]["huxley"]), np.array(res["top_force_N"]["hill_expanded"])
        checks.append(check(cfg, "huxley_top_peak_higher", bool(np.all(th > te)),
                            f"the peak force in the last {100 * top_frac:g} % of the first stretch (the longest lengths) "
                            "is higher for Huxley than for Hill_expanded at every speed", speeds_m_per_s=speeds, huxley_N=th, hill_expanded_N=te))
    return res, checks


def figures(folder: Path, summary: Mapping[str, Any], series: Mapping[str, Mapping[str, np.ndarray]]) -> list[str]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cfg = summary["parameters"]["config"]
    dt = cfg["simulation"]["dt"]
    l_opt = cfg["initial"]["l_ce_opt"]
    f_max = cfg["muscle"]["f_max"]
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
    c = summary["parameters"]["config"]["cycle"]
    return (f"Each run: from l_MTC = {summary['parameters']['config']['initial']['l_mtc']:g} m stretch by "
            f"{c['stretch_up']:g} m, shorten by {c['stretch_up'] + c['shorten_below']:g} m, stretch back by "
            f"{c['shorten_below']:g} m, all at one speed (our reading of 2.3.3; the thesis gives no lengths). "
            "Forces are compared where the CE passes l_CE,opt.")
