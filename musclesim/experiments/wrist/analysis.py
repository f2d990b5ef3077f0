"""wrist (Vardy et al.: perturbations and the Huxley fit): numbers and checks from the outcome
(``analyse``) and why a check does not hold (``causes``)."""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from ..base import check
from ..wrist_common import HUXLEY_PARAMS, recovery
from ..protocol import Outcome
from .config import of


def fit_results(cfg: Mapping[str, Any], fit: Mapping[str, Any], truth: list | None = None, *,
                circular: str | None = None) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """Results and checks of a fit (``musclesim fit`` and the demo). ``circular``: why the recordings
    cannot test the claim (the demo's are made by the fitted model itself): the VAF check is then
    ``inconclusive`` with that reason."""
    g = fit["group"]
    conds = [c for r in fit["subjects"].values() for c in r["conditions"]]
    vafs = [c["vaf"] for c in conds]
    res: dict[str, Any] = {
        "vaf_pct": [g["vaf_pct"]["mean"] - (g["vaf_pct"]["sd"] or 0.0), g["vaf_pct"]["mean"] + (g["vaf_pct"]["sd"] or 0.0)],
        "vaf_mean_pct": g["vaf_pct"]["mean"], "vaf_sd_pct": g["vaf_pct"]["sd"], "vaf_min_condition_pct": min(vafs),
        "n_subjects": len(fit["subjects"]), "n_trials": sum(len(r["trials"]) for r in fit["subjects"].values()),
        "n_skipped": len(fit.get("skipped_trials", [])),
        "hand": g["hand"],
        "trade_offs": fit["identifiability"]["trade_offs"],
        "group_by_torque_velocity": g["by_initial_torque_and_velocity"],
        "fit_wall_seconds": fit["wall_seconds"],
        "fit_wall_seconds_per_subject": {s: r["wall_seconds"] for s, r in fit["subjects"].items()},
        "median_rel_stderr": {p: float(np.median([t["rel_stderr"][p] for r in fit["subjects"].values()
                                                  for t in r["trials"]])) for p in HUXLEY_PARAMS},
    }
    if truth is not None:
        res["recovery"] = recovery(fit, truth)
    checks = [check(cfg, "vaf_above_95", min(vafs) >= 95.0, "VAF >= 95 % in every subject x condition (mean over "
                    "repetitions)", inconclusive=circular, circular=circular is not None, vaf_min_pct=min(vafs),
                    vaf_mean_pct=g["vaf_pct"]["mean"])]
    return res, checks


def analyse(cfg: Mapping[str, Any], outcome: Outcome) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    runs, series, context = outcome.runs, outcome.series, outcome.context
    c = of(cfg)
    p = c.protocol
    res: dict[str, Any] = {"conditions": []}
    drift = []
    for r in runs:
        if r["kind"] != "nominal":
            continue
        s = series[r["id"]]
        t, tau = s["t_s"], s["torque_Nm"]
        pre = t < p.onset - 1e-9
        win = (t >= p.onset) & (t <= p.onset + c.fit.window + 1e-9)
        d = float(np.max(np.abs(tau[pre] - r["initial_torque"])))
        drift.append(d)
        res["conditions"].append({"velocity": r["velocity"], "initial_torque": r["initial_torque"],
                                  "pre_onset_torque_error_Nm": d, "peak_torque_Nm": float(tau[win].max()),
                                  "torque_at_window_end_Nm": float(tau[win][-1]),
                                  "peak_muscle_force_N": float(s["force_N"][win].max())})
    checks = [check(cfg, "initial_torque_held", max(drift) <= 1e-6,
                    "before the onset the simulated torque stays within 1e-6 N m of the initial torque in every "
                    "condition, with the activation a = tau0 / (r F_max)", max_error_Nm=max(drift))]
    if context.get("fit") is not None:
        fr, fc = fit_results(cfg, context["fit"], context["truth"], circular=(
            "circular: the demo's recordings are made by the fitted model itself (600-bin huxley, the fitted moment "
            "arm, white noise), so a high VAF tests the optimiser, not the model; the test on data from another "
            "model (huxley_thesis with 3000 random bins, a 5 % moment-arm error, sensor bandwidth, pink noise) is "
            "musclesim run wrist_validation (28 min; docs/models.md, its run at [V]'s noise: VAF 97.77 +- 0.61 %, "
            "min 96.87 %)"))
        res.update(fr)
        checks += fc
        res["demo"] = {"subjects": c.demo.subjects, "repetitions": c.demo.repetitions, "noise_Nm": c.demo.noise}
    return res, checks
