"""Force enhancement after active stretch of cat soleus: Herzog & Leonard 2002
(``scenarios/herzog_leonard2002.toml``; data ``data/cat_soleus/herzog_leonard2002``; model card "Cat soleus").

Every trial (isometric at 0 and 9 mm, active stretches from 6, 3 and 0 mm to 9 mm at 3, 9 and 27 mm/s,
a passive stretch) drives every model (the cat soleus unit of :mod:`.cat_soleus`) with its measured
length (zero-phase low-pass filtered, interpolated to the time step) and its stimulation timing,
read from its own force trace (:func:`stimulation`): full excitation from the onset of the steepest
force rise while the length is still at its start, off at the onset of the steepest fall after the
stretch. Compared: the RMS force error per trial, the isometric forces at 0 and 9 mm, the residual
force enhancement (force before deactivation minus the 9 mm isometric force of the same speed) per
stretch and speed, the passive force enhancement (force after deactivation minus the same).

Protocol (:mod:`.protocol`): :func:`run`, :func:`analyse`, :func:`figures`, :func:`notes`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

import numpy as np

from . import cat_soleus
from .base import N_BINS, N_BINS_THESIS, bin_override, save_figure
from .config import Key, Table
from .protocol import Outcome, RunOptions, run_recorded
from .validation_common import make_muscle, model_check
from .variants import VARIANTS

__all__ = ["SCHEMA", "THESIS_KEYS", "CLAIM_KEYS", "run", "analyse", "figures", "notes", "stimulation", "task",
           "trials"]

SCHEMA: dict[str, Any] = {
    "trials": Table({
        "speeds_mm_per_s": Key("floats", "mm/s", lo=0.0, lo_open=True, min_len=1,
                               doc="stretch speeds (files) to run: 3, 9, 27"),
        "exclude": Key("strs", required=False, doc="trial ids left out (reason in the scenario file)"),
    }),
    "timing": Table({
        "smooth_s": Key("float", "s", lo=0.0, lo_open=True, hi=1.0, doc="moving average of the force before its slope"),
        "onset_fraction": Key("float", "-", lo=0.0, lo_open=True, hi=1.0, hi_open=True,
                              doc="onset: where the slope last exceeded this fraction of its extreme"),
    }),
    "length": Table({
        "cutoff_Hz": Key("float", "Hz", lo=0.1, hi=49.0, doc="zero-phase 4th-order Butterworth low-pass of the length"),
    }),
    "windows": Table({
        "before_off_s": Key("floats", "s", min_len=2, doc="[from, to] relative to deactivation: the active force"),
        "after_off_s": Key("floats", "s", min_len=2, doc="[from, to] relative to deactivation: the passive force"),
    }),
    "simulation": Table({
        "dt": Key("float", "s", lo=0.0, lo_open=True, hi=0.005),
        "n_bins": N_BINS,
        "n_bins_thesis": N_BINS_THESIS,
    }),
    "criteria": Table({
        "rms_max_N": Key("float", "N", lo=0.0, doc="RMS force error of every trial at most this"),
        "isometric_rel_tol": Key("float", "-", lo=0.0),
        "enhancement_fraction": Key("float", "-", lo=0.0,
                                    doc="an enhancement 'is there' when it is at least this fraction of the measured"),
    }),
}
THESIS_KEYS: tuple[str, ...] = ()
CLAIM_KEYS: tuple[str, ...] = ("rms_error", "isometric_force", "rfe_9mm", "rfe_grows_with_stretch", "pfe_9mm")


# ---- the data: trials and their timing ------------------------------------------------------------------
def _onset(d: np.ndarray, i: int, frac: float, step: int) -> int:
    """Walk from the extreme slope ``d[i]`` in direction ``step`` (-1: back) to where |d| last exceeded
    ``frac`` of it."""
    lim = frac * abs(d[i])
    j = i
    while 0 < j < d.shape[0] - 1 and abs(d[j + step]) > lim and np.sign(d[j + step]) == np.sign(d[i]):
        j += step
    return j


def stimulation(t: np.ndarray, force: np.ndarray, length: np.ndarray, start_mm: float, end_mm: float, *,
                smooth_s: float, frac: float, tol_mm: float = 0.5) -> tuple[float, float]:
    """``(t_on, t_off)`` (s) of an active trial from its own traces: the force (moving average over
    ``smooth_s``) rises fastest before the length first leaves ``start_mm`` by ``tol_mm``, and falls fastest
    from 0.5 s after the length has reached ``end_mm`` (and after the rise); each time is the onset of that rise or fall, the last sample
    before it at which the slope was below ``frac`` of its extreme."""
    from scipy.ndimage import uniform_filter1d

    dt = float(t[1] - t[0])
    k = max(int(round(smooth_s / dt)), 1)
    fs = uniform_filter1d(force, k, mode="nearest")
    d = np.gradient(fs, dt)
    left = np.flatnonzero(np.abs(length - start_mm) >= tol_mm)
    # before the length first leaves its start (less the smoothing span): the rise there is activation
    n_still = max(int(left[0]) - k, 2) if left.size and start_mm != end_mm else d.shape[0]
    first_end = int(np.flatnonzero(np.abs(length - end_mm) < tol_mm)[0])
    rise = np.full(d.shape[0], -np.inf)
    rise[:n_still] = d[:n_still]
    i_on = int(np.argmax(rise))
    fall = d.copy()
    fall[: max(i_on, first_end) + int(round(0.5 / dt)) + 1] = np.inf  # 0.5 s on: past the stretch's own relaxation
    i_off = int(np.argmin(fall))
    return float(t[_onset(d, i_on, frac, -1)]), float(t[_onset(d, i_off, frac, -1)])


def trials(cfg: Mapping[str, Any]) -> list[dict[str, Any]]:
    """The trials to run: id, speed (mm/s), kind, start/end length (mm), stimulation times, and arrays
    ``t`` (s), ``force`` (N), ``length`` (mm) -- from the data, classified from their own columns."""
    from .cat_soleus_data import HERZOG_FILES, classify, herzog_leonard2002

    data = herzog_leonard2002()
    excl = set(cfg["trials"].get("exclude", []))
    known = {tid for per in data.values() for tid in per}
    if excl - known:
        raise ValueError(f"trials.exclude: no trial {sorted(excl - known)[0]!r}; trials: {', '.join(sorted(known, key=int))}")
    out = []
    for v in cfg["trials"]["speeds_mm_per_s"]:
        if v not in HERZOG_FILES:
            raise ValueError(f"trials.speeds_mm_per_s: {v:g} mm/s has no data; measured: "
                             f"{', '.join(f'{s:g}' for s in HERZOG_FILES)}")
        for tid, tr in data[v].items():
            if tid in excl:
                continue
            c = classify(tr)
            on = off = None
            if c["active"]:
                on, off = stimulation(tr.t, tr.force, tr.length, c["start_mm"], c["end_mm"],
                                      smooth_s=cfg["timing"]["smooth_s"], frac=cfg["timing"]["onset_fraction"])
            out.append({"id": tid, "speed_mm_per_s": v, "kind": c["kind"], "start_mm": c["start_mm"],
                        "end_mm": c["end_mm"], "t_on_s": on, "t_off_s": off, "t": tr.t, "force": tr.force,
                        "length": tr.length})
    return out


# ---- one task: one model, one trial ------------------------------------------------------------------------
def task(args: Mapping[str, Any]) -> dict[str, Any]:
    """Simulate one trial with one model; the force at the data's sample times (module-level)."""
    from scipy.signal import butter, filtfilt

    from musclesim.muscles import simulate

    muscle = make_muscle(args["variant"], args["extra"])
    td = np.asarray(args["t"], float)
    Ld = np.asarray(args["length_mm"], float)
    b, a = butter(4, float(args["cutoff_Hz"]), fs=1.0 / float(td[1] - td[0]))
    Lf = filtfilt(b, a, Ld)
    dt = float(args["dt"])
    t = np.arange(int(round((td[-1] - td[0]) / dt)) + 1) * dt + td[0]
    l = cat_soleus.l_ref() + 1e-3 * np.interp(t, td, Lf)
    u = np.zeros(t.shape[0])
    if args["t_on_s"] is not None:
        u[(t >= args["t_on_s"]) & (t < args["t_off_s"])] = 1.0
    r = simulate(muscle, t, l, excitation=u)
    return {"force_N": np.interp(td, t, r.force).tolist(), "length_filtered_mm": Lf.tolist(),
            "excitation": np.interp(td, t, u).tolist()}


def _extra(cfg: Mapping[str, Any], variant: str) -> dict[str, Any]:
    return bin_override(cfg, VARIANTS[variant].kind)


def run(cfg: Mapping[str, Any], variants: list[str], opts: RunOptions) -> Outcome:
    """One task per (model, trial), resumable; one series per trial: the measured force and length and
    every model's simulated force at the data's sample times."""
    import dataclasses

    from .config import ScenarioError

    try:
        trs = trials(cfg)
    except ValueError as exc:
        raise ScenarioError(f"{cfg['file']}: {exc}") from None
    tasks = {f"{v}/{tr['speed_mm_per_s']:g}/{tr['id']}": {
        "variant": v, "extra": _extra(cfg, v), "t": tr["t"].tolist(), "length_mm": tr["length"].tolist(),
        "t_on_s": tr["t_on_s"], "t_off_s": tr["t_off_s"], "dt": cfg["simulation"]["dt"],
        "cutoff_Hz": cfg["length"]["cutoff_Hz"]} for v in variants for tr in trs}
    done, record, wall = run_recorded(cfg, tasks, task, opts)
    runs, series = [], {}
    for tr in trs:
        sid = f"trial{tr['id']}_{tr['speed_mm_per_s']:g}mm_per_s"
        first = done[f"{variants[0]}/{tr['speed_mm_per_s']:g}/{tr['id']}"]
        cols = {"t_s": tr["t"], "length_mm": tr["length"], "length_filtered_mm": np.array(first["length_filtered_mm"]),
                "excitation": np.array(first["excitation"]), "force_measured_N": tr["force"]}
        for v in variants:
            cols[f"force_{v}_N"] = np.array(done[f"{v}/{tr['speed_mm_per_s']:g}/{tr['id']}"]["force_N"])
        series[sid] = cols
        runs.append({"id": sid, "file": f"series/{sid}.csv", "trial": tr["id"], "speed_mm_per_s": tr["speed_mm_per_s"],
                     "kind": tr["kind"], "start_mm": tr["start_mm"], "end_mm": tr["end_mm"],
                     "t_on_s": tr["t_on_s"], "t_off_s": tr["t_off_s"], "n_samples": int(tr["t"].shape[0])})
    muscles = {}
    for v in variants:
        m = make_muscle(v, _extra(cfg, v))
        muscles[v] = {"kind": m.kind, **dataclasses.asdict(m.params)}
    return Outcome(runs=runs, series=series, muscles=muscles, record=record,
                   context={"variants": list(variants), "wall_seconds": wall})


# ---- analysis --------------------------------------------------------------------------------------------
def _window(run: Mapping[str, Any], t: np.ndarray, f: np.ndarray, span: list[float]) -> float:
    m = (t >= run["t_off_s"] + span[0]) & (t <= run["t_off_s"] + span[1])
    return float(np.mean(f[m])) if m.any() else float("nan")


def _decay_s(run: Mapping[str, Any], t: np.ndarray, f: np.ndarray, iso: float) -> float | None:
    """Time from the end of the stretch until ``f`` is within 10 % of its peak excess over ``iso``."""
    end = run["stretch_end_s"]
    m = (t >= end) & (t < run["t_off_s"])
    if not m.any():
        return None
    ex = f[m] - iso
    peak = float(np.max(ex))
    if peak <= 0:
        return 0.0
    below = np.flatnonzero(ex < 0.1 * peak)
    return float(t[m][below[0]] - end) if below.size else None


def analyse(cfg: Mapping[str, Any], outcome: Outcome) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """``(results, checks)``: every model's numbers beside Herzog & Leonard's, and one check per claim and model."""
    models = outcome.context["variants"]
    win = cfg["windows"]
    crit = cfg["criteria"]
    who = ["measured"] + models
    col = {"measured": "force_measured_N", **{m: f"force_{m}_N" for m in models}}
    res: dict[str, Any] = {"rms_error_N": {m: {} for m in models}, "isometric_force_N": {w: {} for w in who},
                           "rfe_N": {w: {} for w in who}, "pfe_N": {w: {} for w in who},
                           "enhancement_decay_s": {w: {} for w in who}, "rise_time_90_s": {}, "trials": {},
                           "wall_seconds": outcome.context["wall_seconds"],
                           "excluded": list(cfg["trials"].get("exclude", []))}
    by_speed: dict[float, list[dict[str, Any]]] = {}
    for r in outcome.runs:
        s = outcome.series[r["id"]]
        t = s["t_s"]
        if r["kind"] == "active_stretch":
            moving = np.abs(s["length_filtered_mm"] - r["end_mm"]) > 0.05 * abs(r["end_mm"] - r["start_mm"])
            r = {**r, "stretch_end_s": float(t[np.flatnonzero(moving)[-1]]) if moving.any() else None}
        by_speed.setdefault(r["speed_mm_per_s"], []).append(r)
        res["trials"][r["id"]] = {k: r[k] for k in ("trial", "speed_mm_per_s", "kind", "start_mm", "end_mm",
                                                    "t_on_s", "t_off_s")}
        for m in models:
            res["rms_error_N"][m][r["id"]] = float(np.sqrt(np.mean((s[col[m]] - s["force_measured_N"]) ** 2)))
    for v, rs in by_speed.items():
        iso9 = [r for r in rs if r["kind"] == "isometric" and abs(r["start_mm"] - 9.0) < 1.0]
        iso0 = [r for r in rs if r["kind"] == "isometric" and abs(r["start_mm"]) < 1.0]
        key = f"{v:g}mm_per_s"
        for w in who:
            for name, group in (("0mm", iso0), ("9mm", iso9)):
                if group:
                    s = outcome.series[group[0]["id"]]
                    res["isometric_force_N"][w].setdefault(name, {})[key] = _window(group[0], s["t_s"], s[col[w]],
                                                                                   win["before_off_s"])
        if iso0:  # the time from stimulation to 90 % of the isometric plateau (activation dynamics)
            r0, s = iso0[0], outcome.series[iso0[0]["id"]]
            for w in who:
                plateau = _window(r0, s["t_s"], s[col[w]], win["before_off_s"])
                base = float(s[col[w]][0])
                up = np.flatnonzero((s["t_s"] >= r0["t_on_s"]) & (s[col[w]] >= base + 0.9 * (plateau - base)))
                res["rise_time_90_s"].setdefault(w, {})[key] = float(s["t_s"][up[0]] - r0["t_on_s"]) if up.size else None
        if not iso9:
            continue
        s9 = outcome.series[iso9[0]["id"]]
        for w in who:
            ref_act = _window(iso9[0], s9["t_s"], s9[col[w]], win["before_off_s"])
            ref_pas = _window(iso9[0], s9["t_s"], s9[col[w]], win["after_off_s"])
            for r in rs:
                if r["kind"] != "active_stretch":
                    continue
                s = outcome.series[r["id"]]
                name = f"{r['start_mm']:.0f}to{r['end_mm']:.0f}mm"
                res["rfe_N"][w].setdefault(name, {})[key] = _window(r, s["t_s"], s[col[w]], win["before_off_s"]) - ref_act
                res["pfe_N"][w].setdefault(name, {})[key] = _window(r, s["t_s"], s[col[w]], win["after_off_s"]) - ref_pas
                res["enhancement_decay_s"][w].setdefault(name, {})[key] = _decay_s(r, s["t_s"], s[col[w]], ref_act)
    checks = []
    meas = res["rfe_N"]["measured"]
    big = max(meas, key=lambda n: float(n.split("to")[1][:-2]) - float(n.split("to")[0])) if meas else None
    frac = crit["enhancement_fraction"]
    for m in models:
        active = {k: v for k, v in res["rms_error_N"][m].items()}
        worst = max(active, key=active.get)
        checks.append(model_check(cfg, "rms_error", m, active[worst] <= crit["rms_max_N"],
                                  f"RMS force error <= {crit['rms_max_N']:g} N in every trial", worst_trial=worst,
                                  worst_rms_N=active[worst], median_rms_N=float(np.median(list(active.values())))))
        iso_ok, iso_n = True, {}
        for name, per in res["isometric_force_N"]["measured"].items():
            for sp, fm in per.items():
                fo = res["isometric_force_N"][m][name][sp]
                iso_n[f"{name}@{sp}"] = {"measured_N": fm, "ours_N": fo}
                iso_ok &= abs(fo / fm - 1.0) <= crit["isometric_rel_tol"]
        checks.append(model_check(cfg, "isometric_force", m, iso_ok,
                                  f"isometric force before deactivation within {100 * crit['isometric_rel_tol']:g} % "
                                  f"at 0 and 9 mm", **iso_n))
        if big is None:
            continue
        ours = res["rfe_N"][m][big]
        checks.append(model_check(cfg, "rfe_9mm", m, all(ours[sp] >= frac * meas[big][sp] for sp in meas[big]),
                                  f"residual force enhancement after the {big} stretch >= {frac:g} x the measured at "
                                  f"every speed", ours_N=ours, measured_N=meas[big],
                                  decay_s=res["enhancement_decay_s"][m][big]))
        order = sorted(meas, key=lambda n: float(n.split("to")[1][:-2]) - float(n.split("to")[0]))
        mean = {n: float(np.mean(list(res["rfe_N"][m][n].values()))) for n in order}
        mmean = {n: float(np.mean(list(meas[n].values()))) for n in order}
        grows = all(mean[b] - mean[a] > 0.1 for a, b in zip(order, order[1:]))
        checks.append(model_check(cfg, "rfe_grows_with_stretch", m, grows,
                                  "mean residual force enhancement (over speeds) rises by > 0.1 N from each stretch "
                                  "to the next longer one", ours_N=mean, measured_N=mmean))
        pours, pmeas = res["pfe_N"][m][big], res["pfe_N"]["measured"][big]
        checks.append(model_check(cfg, "pfe_9mm", m, all(pours[sp] >= frac * pmeas[sp] for sp in pmeas),
                                  f"passive force enhancement after the {big} stretch >= {frac:g} x the measured at "
                                  f"every speed", ours_N=pours, measured_N=pmeas))
    return res, checks


# ---- figures and notes -----------------------------------------------------------------------------------
def figures(folder: Path, summary: Mapping[str, Any], series: Mapping[str, Any]) -> list[str]:
    """Every model beside the measurements, from the saved results."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    models = summary["models"]
    out = []
    speeds = sorted({r["speed_mm_per_s"] for r in summary["runs"]})
    for v in speeds:
        rs = [r for r in summary["runs"] if r["speed_mm_per_s"] == v]
        fig, ax = plt.subplots(len(rs), 1, figsize=(10, 2.3 * len(rs)), sharex=True, squeeze=False)
        for a, r in zip(ax[:, 0], rs):
            s = series[r["id"]]
            a.plot(s["t_s"], s["force_measured_N"], "k-", lw=1.2, label="Herzog & Leonard 2002")
            for m in models:
                a.plot(s["t_s"], s[f"force_{m}_N"], "-", color=VARIANTS[m].color, lw=0.9, label=VARIANTS[m].label)
            a2 = a.twinx()
            a2.plot(s["t_s"], s["length_filtered_mm"], ":", color="0.5", lw=0.8)
            a2.set_ylabel("length (mm, filtered)", color="0.5", fontsize=8)
            a.set_ylabel("force (N)")
            a.set_title(f"trial {r['trial']}: {r['kind'].replace('_', ' ')}, {r['start_mm']:.0f} -> {r['end_mm']:.0f} mm",
                        fontsize=9)
            a.grid(alpha=0.3)
        ax[0, 0].legend(fontsize=7, ncol=2)
        ax[-1, 0].set_xlabel("time (s)")
        fig.suptitle(f"Herzog & Leonard 2002, {v:g} mm/s: measured (black) vs simulated force")
        out.append(save_figure(fig, folder, f"herzog_leonard2002_{v:g}mm_per_s.png"))
    res = summary["results"]
    names = sorted(res["rfe_N"]["measured"], key=lambda n: float(n.split("to")[1][:-2]) - float(n.split("to")[0]))
    if names:
        fig, ax = plt.subplots(1, 2, figsize=(11, 4))
        who = ["measured"] + models
        for j, q in enumerate(("rfe_N", "pfe_N")):
            for k, w in enumerate(who):
                y = [np.mean(list(res[q][w][n].values())) for n in names]
                ax[j].bar(np.arange(len(names)) + (k - len(who) / 2) * 0.8 / len(who), y, width=0.8 / len(who),
                          color="k" if w == "measured" else VARIANTS[w].color,
                          label="Herzog & Leonard 2002" if w == "measured" else VARIANTS[w].label)
            ax[j].set_xticks(np.arange(len(names)), [n.replace("to", " -> ") for n in names])
            ax[j].axhline(0, color="k", lw=0.5)
            ax[j].set(ylabel="force (N)", title=("residual" if q == "rfe_N" else "passive") +
                      " force enhancement (mean over speeds)")
            ax[j].grid(alpha=0.3, axis="y")
        ax[0].legend(fontsize=7)
        out.append(save_figure(fig, folder, "herzog_leonard2002_enhancement.png"))
    return out


def notes(summary: Mapping[str, Any]) -> str:
    """The table model x (the compared numbers), measured values first."""
    res = summary["results"]
    models = summary["models"]
    names = sorted(res["rfe_N"]["measured"], key=lambda n: float(n.split("to")[1][:-2]) - float(n.split("to")[0]))
    lines = ["Force enhancement (N, mean over the stretch speeds) and RMS force error, measured vs each model:", "",
             "| | median RMS error (N) | " + " | ".join(f"RFE {n}" for n in names) + " | "
             + " | ".join(f"PFE {n}" for n in names) + " |", "|---|---" + "|---" * (2 * len(names)) + "|"]
    for w in ["measured"] + models:
        rms = "" if w == "measured" else f"{np.median(list(res['rms_error_N'][w].values())):.2f}"
        lines.append(f"| {'**Herzog & Leonard 2002**' if w == 'measured' else w} | {rms} | "
                     + " | ".join(f"{np.mean(list(res['rfe_N'][w][n].values())):.2f}" for n in names) + " | "
                     + " | ".join(f"{np.mean(list(res['pfe_N'][w][n].values())):.2f}" for n in names) + " |")
    if res.get("excluded"):
        lines += ["", f"Trials left out: {', '.join(res['excluded'])} (the scenario file says why)."]
    return "\n".join(lines)
