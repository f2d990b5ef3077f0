"""kirsch1994 (cat soleus impedance): the simulations of the scenario (``run``; the
:class:`~musclesim.experiments.protocol.Protocol` contract)."""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from .. import cat_soleus
from ..protocol import Outcome, RunOptions, run_recorded
from ..validation_common import activation_for_force, make_muscle
from ..variants import VARIANTS
from .config import Kirsch1994Config, conditions, of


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
    from ..cat_soleus_data import kirsch1994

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
    from ..base import bin_override

    return bin_override(cfg, VARIANTS[variant].kind)


def _tasks(cfg: Mapping[str, Any], c: Kirsch1994Config, variants: list[str]) -> dict[str, dict[str, Any]]:
    p, idf, sim = c.perturbation, c.identification, c.simulation
    common = {"dt": sim.dt, "settle_s": p.settle_s, "lead_in_s": p.lead_in_s, "record_s": p.record_s, "seed": c.seed,
              "segment_s": idf.segment_s, "fit_low_Hz": idf.fit_low_Hz, "response_max_Hz": idf.response_max_Hz}
    tasks = {}
    for v in variants:
        for i, (name, F, amp, bw) in enumerate(conditions(c)):
            tasks[f"{v}/{name}/{F:g}N"] = {**common, "variant": v, "extra": _extra(cfg, v), "force_N": F,
                                           "amplitude_mm": amp, "bandwidth_Hz": bw, "condition": i}
    return tasks


# ---- the protocol hooks ------------------------------------------------------------------------------
def run(cfg: Mapping[str, Any], variants: list[str], opts: RunOptions) -> Outcome:
    """One task per (model, nominal force) and per (model, Fig. 3 bandwidth), resumable; no series
    (the identified responses are in the summary)."""
    import dataclasses

    tasks = _tasks(cfg, of(cfg), variants)
    done, record, wall = run_recorded(cfg, tasks, task, opts)
    muscles = {}
    for v in variants:
        m = make_muscle(v, _extra(cfg, v))
        muscles[v] = {"kind": m.kind, **dataclasses.asdict(m.params)}
    return Outcome(runs=[], series={}, muscles=muscles, record=record,
                   context={"tasks": done, "variants": list(variants), "wall_seconds": wall})


def preflight(cfg: Mapping[str, Any], variants: list[str]) -> None:
    """Before any part of a run simulates: the config's cross-key rules (:func:`musclesim.experiments.kirsch1994.config.of`)."""
    of(cfg)
