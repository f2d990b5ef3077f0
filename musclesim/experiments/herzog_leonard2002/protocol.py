"""herzog_leonard2002 (cat soleus force enhancement): the simulations of the scenario (``run``; the
:class:`~musclesim.experiments.protocol.Protocol` contract)."""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from .. import cat_soleus
from ..base import bin_override
from ..protocol import Outcome, RunOptions, run_recorded
from ..validation_common import make_muscle
from ..variants import VARIANTS
from .config import of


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
    from ..cat_soleus_data import HERZOG_FILES, classify, herzog_leonard2002

    c = of(cfg)
    data = herzog_leonard2002()
    excl = set(c.trials.exclude)
    known = {tid for per in data.values() for tid in per}
    if excl - known:
        raise ValueError(f"trials.exclude: no trial {sorted(excl - known)[0]!r}; trials: {', '.join(sorted(known, key=int))}")
    out = []
    for v in c.trials.speeds_mm_per_s:
        if v not in HERZOG_FILES:
            raise ValueError(f"trials.speeds_mm_per_s: {v:g} mm/s has no data; measured: "
                             f"{', '.join(f'{s:g}' for s in HERZOG_FILES)}")
        for tid, tr in data[v].items():
            if tid in excl:
                continue
            k = classify(tr)
            on = off = None
            if k["active"]:
                on, off = stimulation(tr.t, tr.force, tr.length, k["start_mm"], k["end_mm"],
                                      smooth_s=c.timing.smooth_s, frac=c.timing.onset_fraction)
            out.append({"id": tid, "speed_mm_per_s": v, "kind": k["kind"], "start_mm": k["start_mm"],
                        "end_mm": k["end_mm"], "t_on_s": on, "t_off_s": off, "t": tr.t, "force": tr.force,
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

    from ..config import ScenarioError

    try:
        c, trs = of(cfg), trials(cfg)
    except ValueError as exc:
        raise ScenarioError(f"{cfg['file']}: {exc}") from None
    tasks = {f"{v}/{tr['speed_mm_per_s']:g}/{tr['id']}": {
        "variant": v, "extra": _extra(cfg, v), "t": tr["t"].tolist(), "length_mm": tr["length"].tolist(),
        "t_on_s": tr["t_on_s"], "t_off_s": tr["t_off_s"], "dt": c.simulation.dt,
        "cutoff_Hz": c.length.cutoff_Hz} for v in variants for tr in trs}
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
