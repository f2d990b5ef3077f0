"""Benchmark of the wrist fit: wall time to fit one synthetic subject (15 conditions x 3 repetitions),
with its VAF, parameter recovery and the coverage of the +-2 stderr intervals.

    python bench/bench_wrist.py [--noise 0.02] [--repetitions 3] [--starts 3] [--subjects 1] [--workers 1]
                                [--solver trf|lm] [--no-smoothing]

The synthetic subjects come from the MuJoCo wrist model (scenarios/wrist.toml: nominal, spread,
trend, angle noise); the fit uses the scenario's [fit] settings (``--starts`` overrides n_starts,
``--no-smoothing`` switches the Savitzky-Golay filter off, e.g. for noise-free data).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import platform
import time

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--noise", type=float, default=0.02, help="torque noise sd (N m)")
    ap.add_argument("--repetitions", type=int, default=3)
    ap.add_argument("--subjects", type=int, default=1)
    ap.add_argument("--starts", type=int, default=None)
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--no-smoothing", action="store_true")
    ap.add_argument("--solver", choices=("trf", "lm"), default="trf")
    ap.add_argument("--json", default=None, help="also write the numbers to this file")
    a = ap.parse_args()

    from musclesim.executor import get_executor
    from musclesim.experiments import registry
    from musclesim.experiments.wrist import recovery, synthetic_spec
    from musclesim.wrist.fitset import fit_options_from_config, fit_set
    from musclesim.wrist.model import load_setup, simulate_reduced
    from musclesim.wrist.recordings import read_recordings, write_recordings
    from musclesim.wrist.synth import draw_subjects, simulate_trial_task, trial_tasks

    cfg = registry.load("wrist")
    spec = synthetic_spec(cfg, noise=a.noise, seed=a.seed)
    truth = draw_subjects(spec, a.subjects)
    t0 = time.perf_counter()
    rows = []
    with get_executor("local", workers=a.workers) as ex:
        for _, rr in sorted(ex.map(simulate_trial_task, trial_tasks(spec, truth, a.repetitions)), key=lambda kv: kv[0]):
            rows += rr
    t_gen = time.perf_counter() - t0
    path = write_recordings("/tmp/bench_wrist_recordings.csv", rows)
    opts = fit_options_from_config(cfg, seed=a.seed, n_starts=a.starts, solver=a.solver)
    if a.no_smoothing:
        opts = dataclasses.replace(opts, savgol_window=0.0)
    recs = read_recordings(path, window=opts.window, strict=True)
    # compile the reduced model before timing
    setup = load_setup(n_bins=opts.n_bins)
    tr0 = recs.trials[0]
    simulate_reduced(setup, {k: opts.resolved_nominal()[k] for k in ("h", "f1", "g1", "g3")},
                     __import__("musclesim.wrist.model", fromlist=["mjcf_hand"]).mjcf_hand(), tr0.angle[:50], tr0.dt, 1.0)
    t0 = time.perf_counter()
    fit = fit_set(recs, opts, workers=a.workers, progress=True)
    t_fit = time.perf_counter() - t0
    fit.pop("series")
    rec = recovery(fit, truth)
    conds = [c for s in fit["subjects"].values() for c in s["conditions"]]
    vafs = np.array([c["vaf"] for c in conds])
    per_subject = {s: r["wall_seconds"] for s, r in fit["subjects"].items()}
    out = {
        "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}",
        "noise_Nm": a.noise, "noise_rad": a.noise * spec.angle_per_torque, "subjects": a.subjects,
        "repetitions": a.repetitions, "n_trials": len(recs.trials), "n_starts": opts.n_starts,
        "smoothing_s": opts.savgol_window, "solver": opts.solver, "generate_s": t_gen, "fit_s": t_fit, "fit_s_per_subject": per_subject,
        "vaf_mean_pct": float(vafs.mean()), "vaf_sd_pct": float(vafs.std(ddof=1)) if vafs.size > 1 else 0.0,
        "vaf_min_pct": float(vafs.min()), **rec, "trade_offs": fit["identifiability"]["trade_offs"],
        "starts": {s: r["starts"] for s, r in fit["subjects"].items()},
    }
    print(json.dumps(out, indent=1))
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(out, fh, indent=1)


if __name__ == "__main__":
    main()
