"""wrist_validation (the wrist fit on another model's data): the simulations of the scenario (``run``;
the :class:`~musclesim.experiments.protocol.Protocol` contract)."""

from __future__ import annotations

from dataclasses import replace
from typing import Any, Mapping

import numpy as np

from musclesim.executor import get_executor
from musclesim.progress import bar
from musclesim.wrist.crossmodel import CrossModelSpec, crossmodel_tasks, crossmodel_trial_task, profile_task
from musclesim.wrist.fitset import fit_options_from_config, fit_set
from musclesim.wrist.model import HUXLEY_NAMES, load_setup
from musclesim.wrist.recordings import RecordingSet, Trial
from musclesim.wrist.sensor import SensorSpec
from musclesim.wrist.signal import detect_onset
from musclesim.wrist.synth import draw_subjects

from ..protocol import Outcome, RunOptions
from ..wrist_common import recovery, synthetic_spec
from .config import SIM_DT, of


_SIM_DT = SIM_DT  # s, the MuJoCo wrist model's step (models/wrist_perturbator.xml)


def crossmodel_spec(cfg: Mapping[str, Any], *, seed: int) -> CrossModelSpec:
    """The generating model and recording chain of the scenario's ``[sensor]``/``[generator]`` tables (the
    rules between them checked by :func:`~musclesim.experiments.wrist_validation.config.of`)."""
    c = of(cfg)
    s, g, v = c.sensor, c.generator, c.validation
    every = _SIM_DT * s.sample_rate
    k = int(round(1.0 / every))  # of(): it divides the simulation rate
    # conditions and subjects as in the wrist scenario; the noise comes from the sensor chain
    syn = synthetic_spec({**cfg, "noise": {"torque": 0.0, "angle_per_torque": 0.0}}, noise=0.0, seed=seed)
    sensor = SensorSpec(bandwidth_hz=s.bandwidth_hz, damping=s.damping, residual_inertia=s.residual_inertia,
                        sample_every=k, torque_lsb=s.torque_lsb, angle_lsb=s.angle_lsb,
                        noise_beta=s.noise_beta)
    return CrossModelSpec(synthetic=syn, kind=g.kind, n_bins=g.n_bins, bin_seed=g.seed,
                          moment_arm_factor=g.moment_arm_factor, sensor=sensor,
                          noise_losses=tuple(v.noise_losses), window=c.fit.window)


def _profiled(mode: str, labels: list[str], rows: list[Mapping[str, Any]]) -> list[str]:
    """The conditions profiled for ``[validation] profile`` = ``mode``."""
    if mode == "none":
        return []
    if mode == "all":
        return labels
    vs = [r["velocity"] for r in rows]
    Ts = [r["initial_torque"] for r in rows]
    corners = {(v, T) for v in (min(vs), max(vs)) for T in (min(Ts), max(Ts))}
    return [lab for lab in labels if any((r["velocity"], r["initial_torque"]) in corners and r["condition"] == lab
                                         for r in rows)]


def run(cfg: Mapping[str, Any], variants: list[str], opts: RunOptions) -> Outcome:
    from musclesim.io import UserError

    c = of(cfg)
    seed = int(c.seed)
    try:
        spec = crossmodel_spec(cfg, seed=seed)
    except ValueError as exc:
        raise UserError(f"{c.file}: {exc}") from None
    val = c.validation
    load_setup(n_bins=c.simulation.n_bins)
    truth = draw_subjects(spec.synthetic, val.subjects)
    rows: list[dict[str, Any]] = []
    tasks = crossmodel_tasks(spec, truth)
    with bar(total=len(tasks), desc="recordings", unit="run", enabled=opts.progress) as pbar:
        with get_executor(opts.executor, workers=max(1, opts.workers), address=opts.address) as ex:
            for _, rr in sorted(ex.map(crossmodel_trial_task, tasks), key=lambda kv: kv[0]):
                rows += rr
                pbar.update(1)
    fopts = fit_options_from_config(cfg, seed=seed, solver=val.solver)
    if val.model_sensor:
        fopts = replace(fopts, sensor_bandwidth_hz=spec.sensor.bandwidth_hz, sensor_damping=spec.sensor.damping)
    by_level: dict[str, Any] = {}
    trials_at: dict[float, list[Trial]] = {}
    for loss in spec.noise_losses:
        trials = _trials([r for r in rows if r["noise_loss"] == loss], fopts)
        trials_at[loss] = trials
        fit = fit_set(RecordingSet(source=f"cross-model synthetic, noise loss {loss:g}", trials=trials), fopts,
                      workers=opts.workers, progress=opts.progress, executor=opts.executor, address=opts.address)
        fit.pop("series")
        by_level[f"{loss:g}"] = fit
    # profile likelihood at the paper's noise level
    paper = val.paper_loss
    fit = by_level[f"{paper:g}"]
    tr = {t["subject"]: t for t in truth}
    labels = list(dict.fromkeys(r["condition"] for r in rows))
    chosen = set(_profiled(val.profile, labels, rows))
    ptasks = {}
    for t in trials_at[paper]:
        if t.condition not in chosen:
            continue
        sub = fit["subjects"][t.subject]
        est = next(x for x in sub["trials"] if x["trial"] == t.key)
        truth_c = tr[t.subject]["conditions"][t.condition]
        ptasks[t.key] = (t, {p: est[p] for p in HUXLEY_NAMES}, sub["hand"], fopts,
                         {p: truth_c[p] for p in HUXLEY_NAMES}, val.profile_points)
    profiles = {}
    if ptasks:
        with bar(total=len(ptasks), desc="profiles", unit="trial", enabled=opts.progress) as pbar:
            with get_executor(opts.executor, workers=max(1, opts.workers), address=opts.address) as ex:
                for key, res in ex.map(profile_task, ptasks):
                    profiles[key] = res
                    pbar.update(1)
    sens = _one_at_a_time(spec, truth, fopts, opts, corners=_profiled("corners", labels, rows)) \
        if val.one_at_a_time else []
    context = {"fits": by_level, "truth": truth, "profiles": [profiles[k] for k in ptasks], "spec": spec,
               "one_at_a_time": sens}
    muscles = {"huxley": {"kind": "huxley", **load_setup(n_bins=c.simulation.n_bins).muscle}}
    return Outcome(runs=[], series={}, muscles=muscles, context=context, record=None)


def _variants(spec: CrossModelSpec) -> list[tuple[str, dict[str, Any], bool]]:
    """(label, CrossModelSpec changes, the fit models the sensor low-pass) of each model difference alone."""
    ideal = SensorSpec.ideal()
    sen = spec.sensor
    same = {"kind": "huxley", "n_bins": 600, "moment_arm_factor": 1.0, "sensor": ideal}
    return [
        ("none (the fitted model's own data)", same, False),
        (f"{spec.kind}, {spec.n_bins} bins", {**same, "kind": spec.kind, "n_bins": spec.n_bins}, False),
        (f"moment arm x {spec.moment_arm_factor:g}", {**same, "moment_arm_factor": spec.moment_arm_factor}, False),
        (f"sensor {sen.bandwidth_hz:g} Hz, not modelled", {**same, "sensor": replace(ideal, bandwidth_hz=sen.bandwidth_hz,
                                                                                    damping=sen.damping)}, False),
        (f"sensor {sen.bandwidth_hz:g} Hz, modelled in the fit",
         {**same, "sensor": replace(ideal, bandwidth_hz=sen.bandwidth_hz, damping=sen.damping)}, True),
        (f"residual handle inertia {sen.residual_inertia:g} kg m^2",
         {**same, "sensor": replace(ideal, residual_inertia=sen.residual_inertia)}, False),
        (f"sampling {10000 / sen.sample_every:g} Hz", {**same, "sensor": replace(ideal, sample_every=sen.sample_every)},
         False),
        (f"quantisation {sen.torque_lsb:.3g} N m, {sen.angle_lsb:.3g} rad",
         {**same, "sensor": replace(ideal, torque_lsb=sen.torque_lsb, angle_lsb=sen.angle_lsb)}, False),
    ]


def _one_at_a_time(spec: CrossModelSpec, truth: list[Mapping[str, Any]], fopts: Any, opts: RunOptions,
                   corners: list[str]) -> list[dict[str, Any]]:
    """Noise-free fits of the corner conditions with each model difference alone (which one matters)."""
    out = []
    sub = [{**t, "conditions": {k: v for k, v in t["conditions"].items() if k in corners}} for t in truth]
    base = replace(fopts, sensor_bandwidth_hz=0.0)
    variants = _variants(spec)
    with bar(total=len(variants), desc="one at a time", unit="fit", enabled=opts.progress) as pbar:
        for label, changes, modelled in variants:
            vs = replace(spec, noise_losses=(0.0,), **changes)
            rows = []
            with get_executor(opts.executor, workers=max(1, opts.workers), address=opts.address) as ex:
                for _, rr in sorted(ex.map(crossmodel_trial_task, crossmodel_tasks(vs, sub)), key=lambda kv: kv[0]):
                    rows += rr
            fo = replace(base, sensor_bandwidth_hz=vs.sensor.bandwidth_hz, sensor_damping=vs.sensor.damping) \
                if modelled else base
            fit = fit_set(RecordingSet(source=label, trials=_trials(rows, fo)), fo, workers=opts.workers,
                          progress=False, executor=opts.executor, address=opts.address)
            fit.pop("series")
            lr = _level_results(fit, sub)
            out.append({"difference": label, "vaf_mean_pct": lr["vaf_mean_pct"], "vaf_min_pct": lr["vaf_min_pct"],
                        "median_abs_rel_error": lr["recovery"]["median_abs_rel_error"],
                        "max_abs_rel_error": lr["recovery"]["max_abs_rel_error"]})
            pbar.update(1)
    return out


def _trials(rows: list[Mapping[str, Any]], fopts: Any) -> list[Trial]:
    return [Trial(subject=r["subject"], condition=r["condition"], repetition=r["repetition"], velocity=r["velocity"],
                  initial_torque=r["initial_torque"], t=r["t"], angle=r["angle"], torque=r["torque"],
                  onset=detect_onset(r["t"], r["angle"], baseline_s=fopts.baseline), onset_source="detected",
                  rows=(0, 0)) for r in rows]


def _level_results(fit: Mapping[str, Any], truth: list[Mapping[str, Any]]) -> dict[str, Any]:
    tr = {t["subject"]: t for t in truth}
    conds = []
    for s, r in fit["subjects"].items():
        for c in r["conditions"]:
            t = tr[s]["conditions"][c["condition"]]
            conds.append({"subject": s, "condition": c["condition"], "vaf": c["vaf"], "vaf_raw": c["vaf_raw"],
                          "rel_error": {p: c[p] / t[p] - 1.0 for p in HUXLEY_NAMES}})
    vafs = np.array([c["vaf"] for c in conds])
    return {"vaf_mean_pct": float(vafs.mean()), "vaf_sd_pct": float(vafs.std(ddof=1)) if vafs.size > 1 else 0.0,
            "vaf_min_pct": float(vafs.min()), "recovery": recovery(fit, truth), "conditions": conds,
            "fit_wall_seconds": fit["wall_seconds"], "trade_offs": fit["identifiability"]["trade_offs"]}
