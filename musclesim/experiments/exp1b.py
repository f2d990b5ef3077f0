"""Experiment 1b (thesis 2.3.2, Fig. 3.2): stiffness and damping of the small-stretch response.

After the 80 mm/s stretch into the negative flank and a hold, each model gets one small stretch of
fixed length at each of several velocities. Each response is split into segments of equal length
change, and per segment ``dF = k dl + b dv`` is fitted across the velocities (:mod:`.fit`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

import numpy as np

from .hill_controls import SCHEMA as HILL_CONTROLS
from .base import (EXCITATION_SCHEMA, INITIAL_SCHEMA, MUSCLE_SCHEMA, OUTPUT_SCHEMA, RAMP_ENTRY, SIM_SCHEMA,
                   RunSpec, check, detail_windows, grid, keep_mask, muscle_overrides, ramp_profile, steps,
                   save_figure, step_excitation)
from .config import ArrayOfTables, Key, Table
from .fit import fit_kb, segment_bounds, segment_increments
from .protocol import Outcome, RunOptions, run_planned
from . import srs_compare
from .variants import VARIANTS

__all__ = ["SCHEMA", "THESIS_KEYS", "CLAIM_KEYS", "plan", "run", "analyse", "figures", "notes"]

SCHEMA: dict[str, Any] = {
    "simulation": SIM_SCHEMA,
    "muscle": MUSCLE_SCHEMA,
    "initial": INITIAL_SCHEMA,
    "excitation": EXCITATION_SCHEMA,
    "ramps": ArrayOfTables(RAMP_ENTRY, min_len=1),
    "small_stretch": Table({
        "t_start": Key("float", "s", lo=0.0, doc="onset of the small stretch"),
        "length": Key("float", "m", lo=0.0, lo_open=True, doc="length change of every small stretch"),
        "velocities": Key("floats", "m/s", lo=0.0, lo_open=True, min_len=2),
        "tail": Key("float", "s", lo=0.0, doc="simulated time after the slowest stretch ends"),
    }),
    "analysis": Table({
        "n_segments": Key("int", "-", lo=1),
        "edge_frames": Key("int", "-", lo=0, doc="samples left out at the start and end of the movement"),
        "example_velocity": Key("float", "m/s", lo=0.0, lo_open=True, doc="run shown in panel A"),
        "srs_experimental_ms": Key("floats", "ms", lo=0.0, min_len=2,
                                   doc="[low, high] experimental SRS duration the thesis compares with"),
    }),
    "output": OUTPUT_SCHEMA,
    "hill_controls": HILL_CONTROLS,
}
THESIS_KEYS = ("peak_stiffness_huxley", "peak_stiffness_hill_expanded", "stiffness_ratio", "peak_damping_huxley",
               "peak_damping_hill_expanded", "damping_ratio", "srs_segments", "srs_duration_ms")
CLAIM_KEYS = ("huxley_peak_stiffness_higher", "hill_expanded_peak_delayed", "hill_simple_negative_stiffness",
              "hill_simple_negative_damping", "huxley_first_segment_damping_higher", "huxley_damping_drops",
              "srs_is_stiffness", "srs_duration_consistent")


def _run_id(model: str, v: float) -> str:
    return f"{model}_v{1e3 * v:.2f}mm_s".replace(".", "p")


def _stretch_steps(cfg: Mapping[str, Any], v: float) -> int:
    return steps(cfg["small_stretch"]["length"] / v, cfg["simulation"]["dt"])


def plan(cfg: Mapping[str, Any], variants: list[str]) -> list[RunSpec]:
    """The :class:`~musclesim.experiments.base.RunSpec` of every run of this scenario for ``variants`` (used by :func:`~musclesim.experiments.protocol.run_planned`)."""
    sim, ini, ss = cfg["simulation"], cfg["initial"], cfg["small_stretch"]
    dt = sim["dt"]
    v_min = min(ss["velocities"])
    t_end = ss["t_start"] + ss["length"] / v_min + ss["tail"]
    t = grid(t_end, dt)
    u = step_excitation(t, dt, cfg["excitation"])
    windows = detail_windows(cfg) + [[ss["t_start"] - 0.01, t_end]]
    keep = keep_mask(t.shape[0], dt, cfg["output"]["stride"], windows)
    runs = []
    for name in variants:
        over = muscle_overrides(cfg, name, l_ce_opt=ini["l_ce_opt"], l_mtc0=ini["l_mtc"], l_ce0=ini["l_ce0"])
        for v in ss["velocities"]:
            n = _stretch_steps(cfg, v)
            ramps = list(cfg["ramps"]) + [{"label": "small_stretch", "t_start": ss["t_start"], "velocity": v,
                                           "duration": n * dt}]
            l, vel = ramp_profile(t.shape[0], dt, ini["l_mtc"], ramps)
            runs.append(RunSpec(id=_run_id(name, v), variant=name, overrides=over, t=t, l_mtc=l, v_mtc=vel,
                                excitation=u, keep=keep, srs_onset=_srs_onset(cfg),
                                meta={"velocity_m_per_s": v, "stretch_steps": n,
                                      "stretch_length_m": v * n * dt}))
    return runs


def _srs_onset(cfg: Mapping[str, Any]) -> float:
    """Stretch onset (s) of a hill_srs element (De Groote's fixed reference, docs/models.md "hill_srs"):
    the protocol's first stretch out of the activated isometric state (the 80 mm/s ramp), else the small
    stretch. Marking the small stretch instead would release an element held at its plateau since that
    ramp -- a force step of ~1.6 a F_L F_max the model has no physics for."""
    first = [r["t_start"] for r in cfg["ramps"] if r["velocity"] > 0]
    return float(min(first)) if first else float(cfg["small_stretch"]["t_start"])


def _stretch(cfg: Mapping[str, Any], run: Mapping[str, Any], s: Mapping[str, np.ndarray]
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Time from onset (s), l_mtc (m) and force (N) at the samples 0..n of the small stretch, and the
    velocity step (m/s) it applied."""
    dt = cfg["simulation"]["dt"]
    t = s["t_s"]
    t0 = round(cfg["small_stretch"]["t_start"] / dt) * dt
    i0 = int(np.argmin(np.abs(t - t0)))
    n = int(run["stretch_steps"])
    if abs(t[i0] - t0) > 0.5 * dt or i0 + n >= t.shape[0] or abs((t[i0 + n] - t[i0]) - n * dt) > 0.5 * dt:
        raise ValueError("the small stretch is not saved at every sample")
    sl = slice(i0, i0 + n + 1)
    # v_mtc holds the velocity over [t_i, t_i+1): the stretch's is at i0, the hold's before it at i0 - 1
    dv = float(s["v_mtc_m_per_s"][i0] - s["v_mtc_m_per_s"][i0 - 1])
    return t[sl] - t[i0], s["l_mtc_m"][sl], s["force_N"][sl], dv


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
    nseg = cfg["analysis"]["n_segments"]
    models = list(dict.fromkeys(r["model"] for r in runs))
    vel = sorted({r["velocity_m_per_s"] for r in runs})
    res: dict[str, Any] = {"velocities_mm_per_s": [1e3 * v for v in vel], "stiffness_N_per_m": {},
                           "damping_Ns_per_m": {}, "fit_rms_residual_N": {}, "peak_stiffness_N_per_m": {},
                           "peak_stiffness_segment": {}, "peak_damping_Ns_per_m": {}, "peak_damping_segment": {},
                           "ce_stiffness_at_onset_N_per_m": {}, "force_at_onset_N": {}}
    contrib: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for m in models:
        mr = sorted((r for r in runs if r["model"] == m), key=lambda r: r["velocity_m_per_s"])
        DL, DV, DF = [], [], []
        for r in mr:
            _, l, F, dv = _stretch(cfg, r, series[r["id"]])
            a, b_, c = segment_increments(l, F, dv, nseg, cfg["analysis"]["edge_frames"])
            DL.append(a), DV.append(b_), DF.append(c)
        DL, DV, DF = np.array(DL), np.array(DV), np.array(DF)
        k, b, rms = fit_kb(DL, DV, DF)
        contrib[m] = (np.abs(k[None, :] * DL), np.abs(b[None, :] * DV))
        # the other reading of 2.3.2: increments accumulated from the start of segment 0 (edge_frames
        # after the onset) instead of over each segment -- reported beside the main reading
        DLc, DFc = np.cumsum(DL, axis=1), np.cumsum(DF, axis=1)
        kc, bc, _ = fit_kb(DLc, DV, DFc)
        res.setdefault("onset_referenced", {"stiffness_N_per_m": {}, "damping_Ns_per_m": {}})
        res["onset_referenced"]["stiffness_N_per_m"][m] = kc
        res["onset_referenced"]["damping_Ns_per_m"][m] = bc
        res.setdefault("segment_force_increments_N", {})[m] = DF
        res["stiffness_N_per_m"][m] = k
        res["damping_Ns_per_m"][m] = b
        res["fit_rms_residual_N"][m] = float(np.sqrt(np.mean(rms ** 2)))
        res["peak_stiffness_N_per_m"][m] = float(k.max())
        res["peak_stiffness_segment"][m] = int(k.argmax())
        res["peak_damping_Ns_per_m"][m] = float(b.max())
        res["peak_damping_segment"][m] = int(b.argmax())
        s0 = series[mr[0]["id"]]
        i0 = int(np.argmin(np.abs(s0["t_s"] - cfg["small_stretch"]["t_start"])))
        res["ce_stiffness_at_onset_N_per_m"][m] = float(s0["stiffness_N_per_m"][i0])
        res["force_at_onset_N"][m] = float(s0["force_N"][i0])
        # F_SE - F_CE - F_PE at the onset: ~1e-15 N where the equilibrium is enforced every step;
        # the drift of a scheme that integrates the velocity equation without correction
        res.setdefault("equilibrium_residual_at_onset_N", {})[m] = float(
            s0["f_se_N"][i0] - s0["f_ce_N"][i0] - s0["f_pe_N"][i0])

    checks = []
    seg_len = cfg["small_stretch"]["length"] / nseg
    if "huxley" in models:
        res["peak_stiffness_huxley"] = res["peak_stiffness_N_per_m"]["huxley"]
        res["peak_damping_huxley"] = res["peak_damping_Ns_per_m"]["huxley"]
    if "hill_expanded" in models:
        res["peak_stiffness_hill_expanded"] = res["peak_stiffness_N_per_m"]["hill_expanded"]
        res["peak_damping_hill_expanded"] = res["peak_damping_Ns_per_m"]["hill_expanded"]
    if "huxley_thesis" in models and "hill_expanded" in models:  # the thesis's numerics as a control
        ke = res["stiffness_N_per_m"]["hill_expanded"]
        kt = res["stiffness_N_per_m"]["huxley_thesis"]
        res["stiffness_ratio_huxley_thesis"] = float(kt.max() / ke.max()) if ke.max() > 0 else None
    if "huxley" in models and "hill_expanded" in models:
        kh, ke = res["stiffness_N_per_m"]["huxley"], res["stiffness_N_per_m"]["hill_expanded"]
        bh, be = res["damping_Ns_per_m"]["huxley"], res["damping_Ns_per_m"]["hill_expanded"]
        res["stiffness_ratio"] = float(kh.max() / ke.max()) if ke.max() > 0 else None
        oc = res["onset_referenced"]["stiffness_N_per_m"]
        res["onset_referenced"]["stiffness_ratio"] = float(oc["huxley"].max() / oc["hill_expanded"].max())
        res["damping_ratio"] = float(bh.max() / be.max()) if be.max() > 0 else None
        higher = kh > ke
        n_srs = int(np.argmin(higher)) if not higher.all() else nseg
        res["srs_segments"] = n_srs
        res["srs_duration_ms"] = [1e3 * n_srs * seg_len / max(vel), 1e3 * n_srs * seg_len / min(vel)]
        checks.append(check(cfg, "huxley_peak_stiffness_higher", kh.max() > ke.max(),
                            "max over segments of Huxley's k > Hill_expanded's",
                            huxley_N_per_m=kh.max(), hill_expanded_N_per_m=ke.max()))
        checks.append(check(cfg, "hill_expanded_peak_delayed", int(ke.argmax()) > int(kh.argmax()),
                            "segment of Hill_expanded's peak k comes after Huxley's",
                            huxley_segment=int(kh.argmax()), hill_expanded_segment=int(ke.argmax())))
        checks.append(check(cfg, "huxley_first_segment_damping_higher", bh[0] > be[0],
                            "b in segment 0: Huxley > Hill_expanded",
                            huxley_Ns_per_m=bh[0], hill_expanded_Ns_per_m=be[0]))
        exp_lo, exp_hi = cfg["analysis"]["srs_experimental_ms"][:2]
        d_lo, d_hi = res["srs_duration_ms"]
        checks.append(check(cfg, "srs_duration_consistent", n_srs > 0 and d_lo <= exp_hi and exp_lo <= d_hi,
                            "Huxley's k exceeds Hill_expanded's in the first N segments (N > 0); N segments last "
                            f"N*{1e3 * seg_len:g} mm / v over the velocities; that range overlaps the experimental "
                            f"[{exp_lo:g}, {exp_hi:g}] ms",
                            n_segments=n_srs, duration_ms=[d_lo, d_hi], experimental_ms=[exp_lo, exp_hi]))
    if "huxley" in models:
        bh = res["damping_Ns_per_m"]["huxley"]
        later = bh[1:min(5, nseg)]
        checks.append(check(cfg, "huxley_damping_drops", later.size > 0 and bool((later < 0).any()),
                            "Huxley's b is negative in at least one of segments 1-4",
                            huxley_b_segments_1_to_4_Ns_per_m=later))
        ks, bs = contrib["huxley"]
        n_peak = max(res.get("srs_segments", 0), res["peak_stiffness_segment"]["huxley"] + 1, 1)
        share = float(ks[:, :n_peak].sum() / (ks[:, :n_peak].sum() + bs[:, :n_peak].sum()))
        res["huxley_stiffness_share_srs"] = share
        checks.append(check(cfg, "srs_is_stiffness", share > 0.5,
                            f"over Huxley's first {n_peak} segment(s) (the stiffness peak) and all velocities, "
                            "sum |k dl| / (sum |k dl| + sum |b dv|) > 0.5", stiffness_share=share,
                            segments=n_peak))
    if "hill_simple" in models:
        ks_, bs_ = res["stiffness_N_per_m"]["hill_simple"], res["damping_Ns_per_m"]["hill_simple"]
        checks.append(check(cfg, "hill_simple_negative_stiffness", bool((ks_ < 0).all()),
                            "Hill_simple's k < 0 in every segment", max_k_N_per_m=ks_.max(),
                            n_negative=int((ks_ < 0).sum()), n_segments=nseg))
        checks.append(check(cfg, "hill_simple_negative_damping", bool((bs_ < 0).all()),
                            "Hill_simple's b < 0 in every segment", max_b_Ns_per_m=bs_.max(),
                            n_negative=int((bs_ < 0).sum()), n_segments=nseg))
    res["augmented_vs_intrinsic"] = srs_compare.exp1b(cfg, res)  # hill_srs beside Huxley (None without it)
    return res, checks


def figures(folder: Path, summary: Mapping[str, Any], series: Mapping[str, Mapping[str, np.ndarray]]) -> list[str]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cfg = summary["parameters"]["config"]
    res = summary["results"]
    nseg = cfg["analysis"]["n_segments"]
    v_ex = cfg["analysis"]["example_velocity"]
    fig, (a, b, c) = plt.subplots(1, 3, figsize=(15, 4.5))
    runs = summary["runs"]
    models = list(dict.fromkeys(r["model"] for r in runs))
    for m in models:
        var = VARIANTS[m]
        mr = min((r for r in runs if r["model"] == m), key=lambda r: abs(r["velocity_m_per_s"] - v_ex))
        tt, _, F, _ = _stretch(cfg, mr, series[mr["id"]])
        a.plot(1e3 * tt, F - F[0], color=var.color, label=var.label)
        seg = np.arange(nseg)
        b.plot(seg, res["stiffness_N_per_m"][m], "o-", color=var.color, label=var.label, ms=3)
        c.plot(seg, res["damping_Ns_per_m"][m], "o-", color=var.color, label=var.label, ms=3)
    mr0 = min(runs, key=lambda r: abs(r["velocity_m_per_s"] - v_ex))
    starts, ends = segment_bounds(int(mr0["stretch_steps"]), nseg, cfg["analysis"]["edge_frames"])
    for e in np.unique(np.concatenate((starts, ends))):
        a.axvline(1e3 * e * cfg["simulation"]["dt"], color="0.85", lw=0.6)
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
