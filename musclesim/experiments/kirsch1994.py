"""Impedance of cat soleus under stochastic length perturbation: Kirsch, Boskov & Rymer 1994
(``scenarios/kirsch1994.toml``; data ``data/cat_soleus/kirsch1994``; model card "Cat soleus").

Each model (the cat soleus unit of :mod:`.cat_soleus`) is held at the reference length with the
constant activation that gives a nominal force, then driven by a band-limited Gaussian length
perturbation (the first ``lead_in_s`` of it not analysed): white noise through a 2nd-order Butterworth low-pass at the bandwidth, scaled so that
its peak is the amplitude (:func:`perturbation`). The non-parametric frequency response
``H = S_xf / S_xx`` (Welch's averaged periodograms, Hann windows, half overlap; and the coherence)
is identified from the length change and the force, and a spring-damper ``K + j w B`` is fitted to it
over ``[fit_low_Hz, bandwidth]`` (:func:`identify`), with the variance of the force it accounts for
(VAF, time domain). Results per model: K and B against the steady force (Fig. 12), gain and phase at
5 N (Fig. 3: 1.6 mm at 90 and 15 Hz), each compared with the digitised data.

Protocol (:mod:`.protocol`): :func:`run`, :func:`analyse`, :func:`figures`, :func:`notes`.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from . import cat_soleus
from .base import N_BINS, N_BINS_THESIS, save_figure
from .config import Key, Table
from .protocol import Outcome, RunOptions, run_recorded
from .validation_common import activation_for_force, make_muscle, model_check
from .variants import VARIANTS

__all__ = ["SCHEMA", "THESIS_KEYS", "CLAIM_KEYS", "run", "analyse", "figures", "notes", "perturbation",
           "identify", "task", "linear_fit", "data_reference"]

SCHEMA: dict[str, Any] = {
    "perturbation": Table({
        "amplitude_mm": Key("float", "mm", lo=0.0, lo_open=True, hi=5.0, doc="peak of the length perturbation"),
        "bandwidth_Hz": Key("float", "Hz", lo=0.0, lo_open=True, hi=500.0,
                            doc="corner of the 2nd-order Butterworth low-pass"),
        "record_s": Key("float", "s", lo=0.1, hi=60.0, doc="length of the perturbed record"),
        "settle_s": Key("float", "s", lo=0.0, hi=10.0, doc="held at the nominal force before the perturbation"),
        "lead_in_s": Key("float", "s", lo=0.0, hi=10.0,
                         doc="perturbed but not analysed: the mean force's transient to its perturbed level"),
    }),
    "operating": Table({
        "forces_N": Key("floats", "N", lo=0.0, lo_open=True, min_len=2, doc="nominal steady forces"),
    }),
    "figure3": Table({
        "amplitude_mm": Key("float", "mm", lo=0.0, lo_open=True, hi=5.0),
        "bandwidths_Hz": Key("floats", "Hz", lo=0.0, lo_open=True, hi=500.0, min_len=1,
                             doc="Fig. 3's curves: 90 and 15 Hz"),
        "force_N": Key("float", "N", lo=0.0, lo_open=True),
    }),
    "simulation": Table({
        "dt": Key("float", "s", lo=0.0, lo_open=True, hi=0.002, doc="time step = sampling interval"),
        "n_bins": N_BINS,
        "n_bins_thesis": N_BINS_THESIS,
    }),
    "identification": Table({
        "segment_s": Key("float", "s", lo=0.01, doc="Welch segment length (frequency resolution 1 / segment_s)"),
        "fit_low_Hz": Key("float", "Hz", lo=0.0, doc="spring-damper fit band: fit_low_Hz to the bandwidth"),
        "response_max_Hz": Key("float", "Hz", lo=1.0, doc="frequency response stored up to this frequency"),
    }),
    "criteria": Table({
        "r2_min": Key("float", "-", lo=0.0, hi=1.0, doc="K linear in force: R^2 of the fit at least this"),
        "slope_rel_tol": Key("float", "-", lo=0.0, doc="K/F and B/F slopes within this of Kirsch's"),
        "gain_rel_tol": Key("float", "-", lo=0.0, doc="RMS relative gain error against Fig. 3"),
        "phase_tol_deg": Key("float", "deg", lo=0.0, doc="RMS phase error against Fig. 3"),
    }),
}
THESIS_KEYS: tuple[str, ...] = ()
CLAIM_KEYS: tuple[str, ...] = ("k_linear_in_force", "k_slope", "b_slope", "phase_positive", "gain_fig3",
                               "phase_fig3")
#: the Fig. 3 curve of each bandwidth (cat_soleus_data.KIRSCH_FILES labels)
FIG3_LABELS = {90.0: "90Hz", 15.0: "15Hz"}


# ---- the perturbation and the identification (pure functions, tested on a known system) -------------
def perturbation(n: int, dt: float, amplitude: float, bandwidth: float, rng: np.random.Generator) -> np.ndarray:
    """``n`` samples (interval ``dt``) of Gaussian white noise through a 2nd-order Butterworth
    low-pass at ``bandwidth`` (Hz), scaled so that its largest magnitude is ``amplitude``."""
    from scipy.signal import butter, lfilter

    if not 0.0 < bandwidth < 0.5 / dt:
        raise ValueError(f"perturbation.bandwidth_Hz = {bandwidth:g} Hz must lie below the Nyquist frequency "
                         f"{0.5 / dt:g} Hz of simulation.dt = {dt:g} s")
    b, a = butter(2, bandwidth, fs=1.0 / dt)
    x = lfilter(b, a, rng.standard_normal(n))
    return amplitude * x / np.max(np.abs(x))


def identify(x: np.ndarray, f: np.ndarray, fs: float, segment_s: float, band: tuple[float, float],
             f_max: float | None = None) -> dict[str, Any]:
    """Frequency response of force ``f`` to length ``x`` (sampled at ``fs`` Hz): ``H = S_xf / S_xx``
    and the coherence (Welch, Hann segments of ``segment_s``, half overlap, linear detrend), and the
    spring-damper ``H ~ K + j w B`` fitted by least squares over ``band`` (Hz): ``K`` the mean of
    ``Re H``, ``B = sum(w Im H) / sum(w^2)``. ``vaf``: ``1 - var(f - K x - B x') / var(f)`` of the
    detrended signals band-passed to ``band`` (``x'`` by central differences); ``vaf_full``: the same
    unfiltered (every frequency of the record). Units: those of ``f`` per those of ``x``."""
    from scipy.signal import coherence, csd, detrend, welch

    nper = int(round(segment_s * fs))
    if nper < 8 or nper > x.shape[0]:
        raise ValueError(f"identification.segment_s = {segment_s:g} s is {nper} samples; it must be at least 8 "
                         f"and at most the record's {x.shape[0]}")
    kw = dict(fs=fs, window="hann", nperseg=nper, detrend="linear")
    fr, pxx = welch(x, **kw)
    _, pxf = csd(x, f, **kw)
    _, coh = coherence(x, f, **kw)
    H = pxf / pxx
    m = (fr >= band[0]) & (fr <= band[1]) & (fr > 0)
    if m.sum() < 2:
        raise ValueError(f"the fit band {band[0]:g}-{band[1]:g} Hz holds {int(m.sum())} frequencies of the "
                         f"{fs / nper:g} Hz grid; widen it or lengthen identification.segment_s")
    w = 2.0 * np.pi * fr[m]
    K = float(np.mean(H[m].real))
    B = float(np.sum(w * H[m].imag) / np.sum(w * w))
    xd, fd = detrend(x), detrend(f)
    fhat = K * xd + B * np.gradient(xd, 1.0 / fs)
    vaf_full = float(1.0 - np.var(fd - fhat) / np.var(fd))
    # the same within the fit band: both signals band-passed (zero phase, by their DFTs)
    fb = np.fft.rfftfreq(x.shape[0], 1.0 / fs)
    inband = (fb >= band[0]) & (fb <= band[1])
    xb, fbd = (np.fft.irfft(np.fft.rfft(s) * inband, n=x.shape[0]) for s in (xd, fd))
    fhat_b = K * xb + B * np.gradient(xb, 1.0 / fs)
    vaf = float(1.0 - np.var(fbd - fhat_b) / np.var(fbd))
    keep = (fr > 0) & (fr <= (f_max if f_max is not None else fr[-1]))
    return {"K": K, "B": B, "vaf": vaf, "vaf_full": vaf_full, "frequency_Hz": fr[keep], "gain": np.abs(H[keep]),
            "phase_deg": np.degrees(np.angle(H[keep])), "coherence": coh[keep], "n_fit": int(m.sum())}


def linear_fit(x: Any, y: Any) -> dict[str, float]:
    """Least-squares line ``y = slope x + intercept`` and its R^2."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    slope, icpt = np.polyfit(x, y, 1)
    res = y - (slope * x + icpt)
    ss = float(np.sum((y - y.mean()) ** 2))
    return {"slope": float(slope), "intercept": float(icpt), "r2": float(1.0 - np.sum(res ** 2) / ss) if ss > 0 else 1.0}


def data_reference() -> dict[str, Any]:
    """Kirsch et al.'s soleus numbers from the digitised Fig. 12: linear fits of K and B to force."""
    from .cat_soleus_data import kirsch1994

    d = kirsch1994()
    k, b = d["fig12_k"]["soleus"], d["fig12_d"]["soleus"]
    return {"K": linear_fit(k["x"], k["y"]), "B": linear_fit(b["x"], b["y"]),
            "force_range_N": [float(min(k["x"].min(), b["x"].min())), float(max(k["x"].max(), b["x"].max()))]}


# ---- one task: one model at one nominal force under one perturbation ---------------------------------
def task(args: Mapping[str, Any]) -> dict[str, Any]:
    """Hold, perturb, identify (module-level, for the executor)."""
    from musclesim.muscles import simulate

    muscle = make_muscle(args["variant"], args["extra"])
    l0 = cat_soleus.l_ref()
    a = activation_for_force(muscle, l0, float(args["force_N"]))
    dt = float(args["dt"])
    n_set = int(round(args["settle_s"] / dt))
    n_lead = int(round(args["lead_in_s"] / dt))
    n = int(round(args["record_s"] / dt))
    rng = np.random.default_rng([int(args["seed"]), int(args["condition"])])
    xp = perturbation(n_lead + n, dt, float(args["amplitude_mm"]), float(args["bandwidth_Hz"]), rng)
    xs = np.concatenate((np.zeros(n_set + 1), xp))
    t = np.arange(xs.shape[0]) * dt
    r = simulate(muscle, t, l0 + 1e-3 * xs, activation=np.full(t.shape[0], a))
    x, f = xp[n_lead:], r.force[n_set + 1 + n_lead:]
    ident = identify(x, f, 1.0 / dt, float(args["segment_s"]),
                     (float(args["fit_low_Hz"]), float(args["bandwidth_Hz"])), float(args["response_max_Hz"]))
    return {"activation": a, "nominal_force_N": float(args["force_N"]), "force_N": float(np.mean(f)),
            "force_before_N": float(r.force[n_set]), "K_N_per_mm": ident["K"], "B_Ns_per_mm": ident["B"],
            "vaf": ident["vaf"], "vaf_full": ident["vaf_full"], "frequency_Hz": ident["frequency_Hz"].tolist(),
            "gain_N_per_mm": ident["gain"].tolist(), "phase_deg": ident["phase_deg"].tolist(),
            "coherence": ident["coherence"].tolist(), "amplitude_mm": float(args["amplitude_mm"]),
            "bandwidth_Hz": float(args["bandwidth_Hz"])}


def _extra(cfg: Mapping[str, Any], variant: str) -> dict[str, Any]:
    from .base import bin_override

    return bin_override(cfg, VARIANTS[variant].kind)


def _tasks(cfg: Mapping[str, Any], variants: list[str]) -> dict[str, dict[str, Any]]:
    p, idf, sim, f3 = cfg["perturbation"], cfg["identification"], cfg["simulation"], cfg["figure3"]
    common = {"dt": sim["dt"], "settle_s": p["settle_s"], "lead_in_s": p["lead_in_s"], "record_s": p["record_s"], "seed": cfg.get("seed", 0),
              "segment_s": idf["segment_s"], "fit_low_Hz": idf["fit_low_Hz"], "response_max_Hz": idf["response_max_Hz"]}
    conds = [("fig12", F, p["amplitude_mm"], p["bandwidth_Hz"]) for F in cfg["operating"]["forces_N"]]
    conds += [(f"fig3_{bw:g}Hz", f3["force_N"], f3["amplitude_mm"], bw) for bw in f3["bandwidths_Hz"]]
    for _, _, _, bw in conds:
        if not bw < 0.5 / sim["dt"]:
            raise ValueError(f"bandwidth {bw:g} Hz must lie below the Nyquist frequency {0.5 / sim['dt']:g} Hz of "
                             f"simulation.dt = {sim['dt']:g} s")
        if idf["fit_low_Hz"] >= bw:
            raise ValueError(f"identification.fit_low_Hz = {idf['fit_low_Hz']:g} Hz must lie below the bandwidth {bw:g} Hz")
        if (bw - idf["fit_low_Hz"]) * idf["segment_s"] < 2.0:
            raise ValueError(f"identification.segment_s = {idf['segment_s']:g} s gives a {1 / idf['segment_s']:g} Hz grid, "
                             f"fewer than 2 frequencies in the fit band {idf['fit_low_Hz']:g}-{bw:g} Hz; lengthen it")
    if not 8 * sim["dt"] <= idf["segment_s"] <= p["record_s"]:
        raise ValueError(f"identification.segment_s = {idf['segment_s']:g} s must lie between 8 time steps "
                         f"({8 * sim['dt']:g} s) and perturbation.record_s = {p['record_s']:g} s")
    tasks = {}
    for v in variants:
        for i, (name, F, amp, bw) in enumerate(conds):
            tasks[f"{v}/{name}/{F:g}N"] = {**common, "variant": v, "extra": _extra(cfg, v), "force_N": F,
                                           "amplitude_mm": amp, "bandwidth_Hz": bw, "condition": i}
    return tasks


# ---- the protocol hooks ------------------------------------------------------------------------------
def run(cfg: Mapping[str, Any], variants: list[str], opts: RunOptions) -> Outcome:
    """One task per (model, nominal force) and per (model, Fig. 3 bandwidth), resumable; no series
    (the identified responses are in the summary)."""
    import dataclasses

    from .config import ScenarioError

    try:
        tasks = _tasks(cfg, variants)
    except ValueError as exc:
        raise ScenarioError(f"{cfg['file']}: {exc}") from None
    done, record, wall = run_recorded(cfg, tasks, task, opts)
    muscles = {}
    for v in variants:
        m = make_muscle(v, _extra(cfg, v))
        muscles[v] = {"kind": m.kind, **dataclasses.asdict(m.params)}
    return Outcome(runs=[], series={}, muscles=muscles, record=record,
                   context={"tasks": done, "variants": list(variants), "wall_seconds": wall})


def _fig3_error(resp: Mapping[str, Any], data: Mapping[str, Any], band: tuple[float, float]) -> dict[str, Any]:
    """RMS relative gain error and RMS phase error (deg) of ``resp`` at the digitised points in ``band``."""
    f = np.array(resp["frequency_Hz"])
    out: dict[str, Any] = {"band_Hz": list(band)}
    for key, ours, fig in (("gain", resp["gain_N_per_mm"], "fig3_gain"), ("phase", resp["phase_deg"], "fig3_phase")):
        x, y = data[fig]["x"], data[fig]["y"]
        m = (x >= band[0]) & (x <= band[1])
        o = np.interp(x[m], f, np.array(ours))
        if key == "gain":
            out["gain_rms_rel"] = float(np.sqrt(np.mean((o / y[m] - 1.0) ** 2)))
            out["gain_mean_ratio"] = float(np.mean(o / y[m]))
        else:
            out["phase_rms_deg"] = float(np.sqrt(np.mean((o - y[m]) ** 2)))
            out["phase_mean_diff_deg"] = float(np.mean(o - y[m]))
        out["n_points"] = int(m.sum())
    return out


def analyse(cfg: Mapping[str, Any], outcome: Outcome) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """``(results, checks)``: every model's numbers beside Kirsch's, and one check per claim and model."""
    from .cat_soleus_data import kirsch1994 as kirsch_data

    done, models = outcome.context["tasks"], outcome.context["variants"]
    p, f3, crit = cfg["perturbation"], cfg["figure3"], cfg["criteria"]
    lo = cfg["identification"]["fit_low_Hz"]
    data = kirsch_data()
    ref = data_reference()
    forces = cfg["operating"]["forces_N"]
    near5 = min(forces, key=lambda F: abs(F - 5.0))
    res: dict[str, Any] = {"impedance": {}, "frequency_response": {}, "fig3_response": {}, "fig3_error": {},
                           "slopes": {}, "kirsch_soleus": ref, "wall_seconds": outcome.context["wall_seconds"],
                           "perturbation": {"amplitude_mm": p["amplitude_mm"], "bandwidth_Hz": p["bandwidth_Hz"],
                                            "fit_band_Hz": [lo, p["bandwidth_Hz"]]}}
    checks = []
    cols = ("frequency_Hz", "gain_N_per_mm", "phase_deg", "coherence")
    for m in models:
        rows = [done[f"{m}/fig12/{F:g}N"] for F in forces]
        imp = {"force_N": [r["force_N"] for r in rows], "nominal_force_N": list(forces),
               "activation": [r["activation"] for r in rows], "K_N_per_mm": [r["K_N_per_mm"] for r in rows],
               "B_Ns_per_mm": [r["B_Ns_per_mm"] for r in rows], "vaf": [r["vaf"] for r in rows],
               "vaf_full": [r["vaf_full"] for r in rows]}
        res["impedance"][m] = imp
        r5 = done[f"{m}/fig12/{near5:g}N"]
        res["frequency_response"][m] = {**{c: r5[c] for c in cols}, "force_N": r5["force_N"],
                                        "nominal_force_N": near5, "amplitude_mm": r5["amplitude_mm"],
                                        "bandwidth_Hz": r5["bandwidth_Hz"]}
        kf, bf = linear_fit(imp["force_N"], imp["K_N_per_mm"]), linear_fit(imp["force_N"], imp["B_Ns_per_mm"])
        res["slopes"][m] = {"K": kf, "B": bf}
        res["fig3_response"][m], res["fig3_error"][m] = {}, {}
        for bw in f3["bandwidths_Hz"]:
            r = done[f"{m}/fig3_{bw:g}Hz/{f3['force_N']:g}N"]
            label = FIG3_LABELS.get(bw, f"{bw:g}Hz")
            res["fig3_response"][m][label] = {**{c: r[c] for c in cols}, "force_N": r["force_N"], "K_N_per_mm": r["K_N_per_mm"],
                                              "B_Ns_per_mm": r["B_Ns_per_mm"], "vaf": r["vaf"]}
            if label in data["fig3_gain"]:
                fig = {k: data[k][label] for k in ("fig3_gain", "fig3_phase")}
                res["fig3_error"][m][label] = _fig3_error(res["fig3_response"][m][label], fig, (lo, bw))
        # ---- checks, per model ----
        tol = crit["slope_rel_tol"]
        checks.append(model_check(cfg, "k_linear_in_force", m, kf["r2"] >= crit["r2_min"],
                                  f"R^2 of the line K(F) >= {crit['r2_min']:g}", r2=kf["r2"], kirsch_r2=ref["K"]["r2"]))
        for key, q in (("k_slope", "K"), ("b_slope", "B")):
            ratio = res["slopes"][m][q]["slope"] / ref[q]["slope"]
            checks.append(model_check(cfg, key, m, abs(ratio - 1.0) <= tol,
                                      f"|slope / Kirsch's - 1| <= {tol:g}", slope_per_mm=res["slopes"][m][q]["slope"],
                                      kirsch_slope_per_mm=ref[q]["slope"], ratio=ratio))
        fr = np.array(res["frequency_response"][m]["frequency_Hz"])
        band = (fr >= lo) & (fr <= p["bandwidth_Hz"])
        ph = np.array(res["frequency_response"][m]["phase_deg"])[band]
        checks.append(model_check(cfg, "phase_positive", m, bool(np.all(ph > 0)),
                                  f"phase > 0 at every frequency in {lo:g}-{p['bandwidth_Hz']:g} Hz, at {near5:g} N",
                                  min_phase_deg=float(ph.min()), max_phase_deg=float(ph.max())))
        errs = res["fig3_error"][m]
        if errs:
            g = {k: v["gain_rms_rel"] for k, v in errs.items()}
            ph3 = {k: v["phase_rms_deg"] for k, v in errs.items()}
            checks.append(model_check(cfg, "gain_fig3", m, max(g.values()) <= crit["gain_rel_tol"],
                                      f"RMS relative gain error <= {crit['gain_rel_tol']:g} on every Fig. 3 curve "
                                      f"({lo:g} Hz to its bandwidth)", gain_rms_rel=g,
                                      gain_mean_ratio={k: v["gain_mean_ratio"] for k, v in errs.items()}))
            checks.append(model_check(cfg, "phase_fig3", m, max(ph3.values()) <= crit["phase_tol_deg"],
                                      f"RMS phase error <= {crit['phase_tol_deg']:g} deg on every Fig. 3 curve",
                                      phase_rms_deg=ph3,
                                      phase_mean_diff_deg={k: v["phase_mean_diff_deg"] for k, v in errs.items()}))
    return res, checks


# ---- figures and notes ---------------------------------------------------------------------------------
def figures(folder: Path, summary: Mapping[str, Any], series: Mapping[str, Any]) -> list[str]:
    """Every model beside the measurements, from the saved results."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .cat_soleus_data import kirsch1994 as kirsch_data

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
