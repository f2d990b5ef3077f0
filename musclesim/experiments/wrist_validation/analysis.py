"""wrist_validation (the wrist fit on another model's data): numbers and checks from the outcome
(``analyse``) and why a check does not hold (``causes``)."""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from musclesim.wrist.crossmodel import CrossModelSpec
from musclesim.wrist.model import HUXLEY_NAMES

from ..protocol import Outcome
from .config import of
from .protocol import _SIM_DT, _level_results


def analyse(cfg: Mapping[str, Any], outcome: Outcome) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    from ..base import check

    ctx = outcome.context
    val = of(cfg).validation
    spec: CrossModelSpec = ctx["spec"]
    levels = {k: _level_results(f, ctx["truth"]) for k, f in ctx["fits"].items()}
    paper = levels[f"{val.paper_loss:g}"]
    profiles = [{k: v for k, v in p.items()} for p in ctx["profiles"]]
    per_param = {}
    for name in HUXLEY_NAMES:
        es = [p["params"][name] for p in profiles]
        per_param[name] = {"n": len(es), "determined": int(sum(e["determined"] for e in es)),
                           "covers_truth": int(sum(e.get("covers_truth", False) for e in es)),
                           "median_rel_width": float(np.median([e["rel_width"] for e in es])) if es else None}
    res: dict[str, Any] = {
        "vaf_pct": [paper["vaf_mean_pct"] - paper["vaf_sd_pct"], paper["vaf_mean_pct"] + paper["vaf_sd_pct"]],
        "levels": levels, "paper_loss": val.paper_loss, "profiles": profiles, "profile_summary": per_param,
        "one_at_a_time": ctx.get("one_at_a_time", []),
        "sensor_modelled_in_fit": bool(val.model_sensor),
        "generator": {"kind": spec.kind, "n_bins": spec.n_bins, "bin_seed": spec.bin_seed,
                      "moment_arm_factor": spec.moment_arm_factor},
        "sensor": {"bandwidth_hz": spec.sensor.bandwidth_hz, "damping": spec.sensor.damping,
                   "residual_inertia": spec.sensor.residual_inertia,
                   "sample_rate_hz": 1.0 / (_SIM_DT * spec.sensor.sample_every),
                   "torque_lsb": spec.sensor.torque_lsb, "angle_lsb": spec.sensor.angle_lsb,
                   "noise_beta": spec.sensor.noise_beta},
    }
    med = paper["recovery"]["median_abs_rel_error"]
    closed = {n: (v["determined"], v["n"]) for n, v in per_param.items()}
    reliable = all(med[p] <= val.max_error for p in HUXLEY_NAMES) and all(d == n for d, n in closed.values())
    checks = [
        check(cfg, "vaf_above_95", paper["vaf_min_pct"] >= 95.0,
              f"data from another model (noise at [V]'s level, loss {val.paper_loss:g}): VAF >= 95 % in every "
              "subject x condition", vaf_min_pct=paper["vaf_min_pct"], vaf_mean_pct=paper["vaf_mean_pct"]),
        check(cfg, "reliable_estimates", reliable,
              f"at [V]'s noise level on data from another model: the median |relative error| of the condition means "
              f"is <= {100 * val.max_error:g} % for each of h, f1, g1, g3, and every profiled 95 % profile-"
              f"likelihood interval is closed inside the bounds",
              **{f"median_abs_rel_error_{p}": med[p] for p in HUXLEY_NAMES},
              **{f"profiles_closed_{p}": f"{d}/{n}" for p, (d, n) in closed.items()}),
    ]
    return res, checks
