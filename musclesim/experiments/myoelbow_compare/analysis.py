"""The numbers and checks of ``myoelbow_compare`` from its series (:func:`analyse`).

Pattern: per model, the RMS and largest difference of the elbow angle to MuJoCo's muscles (rad), the
peak force of each muscle (N), and whether every value stayed finite and every force >= 0.

Stretch, per model, tendon and flexor, with dL the flexor's length change over the ramp (mm) and F0
its force just before it:

* ``k_peak`` = (largest force from the ramp's start to ``probe_s`` after its end - F0) / dL: the
  whole response to the stretch, elastic and viscous (force-velocity) together;
* ``k_held`` = (force ``probe_s`` after the ramp's end - F0) / dL: what stays once the motion has
  stopped, the short-range (elastic) stiffness; a rigid-tendon Hill muscle keeps only its
  force-length slope there, its force-velocity part goes with the velocity;
* ``k_static`` = (force ``static_s`` after the ramp's end - F0) / dL: the relaxed (isometric) slope.

All in N/mm of MTC stretch.
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from musclesim.sim.convert_check import CURVE_BOUND

from ..protocol import Outcome
from ..validation_common import explain, model_check
from ..base import check
from .config import MUJOCO, of

__all__ = ["analyse", "causes", "stretch_numbers", "pattern_numbers"]

_HILL = ("hill_expanded", "hill_simple")


def pattern_numbers(cols: Mapping[str, np.ndarray], ref: Mapping[str, np.ndarray], names: list[str]) -> dict[str, Any]:
    """Angle difference to the reference run (rad), peak forces (N), finiteness of one pattern run."""
    q, q0 = np.asarray(cols["angle_rad"]), np.asarray(ref["angle_rad"])
    forces = np.column_stack([cols[f"force_{n}_N"] for n in names])
    everything = np.column_stack([q, forces] + [cols[f"activation_{n}"] for n in names])
    return {"angle_rms_diff_rad": float(np.sqrt(np.mean((q - q0) ** 2))),
            "angle_max_diff_rad": float(np.max(np.abs(q - q0))),
            "angle_range_rad": [float(q.min()), float(q.max())],
            "peak_force_N": {n: float(forces[:, i].max()) for i, n in enumerate(names)},
            "finite": bool(np.all(np.isfinite(everything))), "min_force_N": float(forces.min())}


def stretch_numbers(cfg: Mapping[str, Any], cols: Mapping[str, np.ndarray]) -> dict[str, Any]:
    """``k_peak``, ``k_held``, ``k_static`` (N/mm), F0 (N) and dL (mm) of each flexor of one stretch run."""
    s = cfg["stretch"]
    t = np.asarray(cols["t_s"])
    on, end = s["settle_s"], s["settle_s"] + s["ramp_s"]
    i0 = int(np.flatnonzero(t <= on + 1e-12)[-1])
    ie = int(np.argmin(np.abs(t - end)))
    ip = int(np.argmin(np.abs(t - (end + s["probe_s"]))))
    i_st = int(np.argmin(np.abs(t - (end + s["static_s"]))))
    out = {}
    for n in cfg["muscles"]["flexors"]:
        f, L = np.asarray(cols[f"force_{n}_N"]), np.asarray(cols[f"length_{n}_mm"])
        dL = float(L[ie] - L[i0])
        out[n] = {"F0_N": float(f[i0]), "dL_mm": dL,
                  "k_peak_N_per_mm": float((f[i0:ip + 1].max() - f[i0]) / dL),
                  "k_held_N_per_mm": float((f[ip] - f[i0]) / dL),
                  "k_static_N_per_mm": float((f[i_st] - f[i0]) / dL)}
    return out


def analyse(cfg: Mapping[str, Any], outcome: Outcome) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """``(results, checks)`` (module docstring; the checks' criteria are in the TOML's ``[criteria]``)."""
    variants = outcome.context["variants"]
    crit = of(cfg).criteria
    ref = outcome.series[f"pattern_{MUJOCO}"]
    names = [k[len("force_"):-len("_N")] for k in ref if k.startswith("force_")]
    pattern = {m: pattern_numbers(outcome.series[f"pattern_{m}"], ref, names) for m in [MUJOCO, *variants]}
    stretch: dict[str, dict[str, Any]] = {MUJOCO: {"rigid (MuJoCo)": stretch_numbers(cfg, outcome.series[f"stretch_{MUJOCO}"])}}
    for v in variants:
        stretch[v] = {tn: stretch_numbers(cfg, outcome.series[f"stretch_{v}_{tn}"]) for tn in cfg["stretch"]["tendons"]}
    res = {"pattern": pattern, "stretch": stretch, "wall_seconds": outcome.context["wall_seconds"],
           "run_wall_seconds": outcome.context["run_wall_seconds"]}
    checks = []
    ok = {m: pattern[m]["finite"] and pattern[m]["min_force_N"] >= 0.0 for m in pattern}
    checks.append(check(cfg, "pattern_finite", all(ok.values()),
                        "every value of every pattern run finite and every force >= 0",
                        per_model=ok, min_force_N={m: pattern[m]["min_force_N"] for m in pattern}))
    for v in variants:
        if v in _HILL:
            rms = pattern[v]["angle_rms_diff_rad"]
            checks.append(model_check(cfg, "hill_tracks_mujoco", v, rms <= crit.angle_rms_max_rad,
                                      f"RMS elbow-angle difference to MuJoCo's muscles <= {crit.angle_rms_max_rad:g} rad",
                                      angle_rms_diff_rad=rms, angle_max_diff_rad=pattern[v]["angle_max_diff_rad"]))
    for v in variants:
        if v != "huxley":
            continue
        for tn, per in stretch[v].items():
            # the Hill model with the same mapping and tendon (only the CE differs); MuJoCo's (rigid) beside it
            if "hill_expanded" in stretch and tn in stretch["hill_expanded"]:
                ref_name, ref_k = "hill_expanded", stretch["hill_expanded"][tn]
            elif tn == "rigid":
                ref_name, ref_k = MUJOCO, stretch[MUJOCO]["rigid (MuJoCo)"]
            else:
                continue
            ratio = {n: per[n]["k_held_N_per_mm"] / ref_k[n]["k_held_N_per_mm"] for n in per}
            mj = stretch[MUJOCO]["rigid (MuJoCo)"]
            checks.append(model_check(cfg, "huxley_srs", v, all(r >= crit.srs_ratio_min for r in ratio.values()),
                                      f"{tn} tendon: held stiffness {cfg['stretch']['probe_s'] * 1e3:g} ms after the "
                                      f"stretch >= {crit.srs_ratio_min:g} x {ref_name}'s with the same tendon, "
                                      f"every flexor", tendon=tn, reference=ref_name, ratio=ratio,
                                      k_held_N_per_mm={n: per[n]["k_held_N_per_mm"] for n in per},
                                      k_held_reference_N_per_mm={n: ref_k[n]["k_held_N_per_mm"] for n in per},
                                      k_held_mujoco_N_per_mm={n: mj[n]["k_held_N_per_mm"] for n in per}))
            frac = {n: per[n]["k_static_N_per_mm"] / per[n]["k_held_N_per_mm"] for n in per}
            checks.append(model_check(cfg, "srs_transient", v, all(f <= crit.transient_max for f in frac.values()),
                                      f"{tn} tendon: relaxed stiffness ({cfg['stretch']['static_s'] * 1e3:g} ms after) <= "
                                      f"{crit.transient_max:g} x the held, every flexor", tendon=tn,
                                      static_over_held=frac))
    return res, checks


def causes(cid: str, s: Mapping[str, Any], c: Mapping[str, Any], _all: Any) -> dict[str, Any]:
    """Why a ``myoelbow_compare`` check does not hold, with the run's numbers."""
    m = c.get("model")
    res, n = s["results"], c.get("numbers", {})
    if cid == "hill_tracks_mujoco" and m in res["pattern"]:
        peak, peak0 = res["pattern"][m]["peak_force_N"], res["pattern"][MUJOCO]["peak_force_N"]
        ratio = {k: peak[k] / peak0[k] for k in peak if peak0.get(k)}
        return explain("physics",
                       f"the converted {m} muscles get MuJoCo's excitation, but their force-length and force-velocity "
                       "curves are the model card's, not MuJoCo's (the mapping matches F_max and the optimal length; "
                       f"the curves differ by design, up to {CURVE_BOUND:g} F0 in the mapping check): the same excitation gives "
                       f"other forces (peak force / MuJoCo's {min(ratio.values()):.3g}-{max(ratio.values()):.3g} over "
                       "the muscles), and on a free joint the angle integrates the difference",
                       peak_force_over_mujoco=ratio, angle_rms_diff_rad=n.get("angle_rms_diff_rad"))
    if cid == "huxley_srs" and n.get("tendon") not in (None, "rigid"):
        tn = n["tendon"]
        rigid = res["stretch"].get(m, {}).get("rigid", {})
        ref_rigid = res["stretch"].get(n.get("reference"), {}).get("rigid", {})
        rigid_ratio = {k: rigid[k]["k_held_N_per_mm"] / ref_rigid[k]["k_held_N_per_mm"] for k in rigid if k in ref_rigid}
        return explain("physics",
                       f"with the {tn} tendon part of the MTC stretch goes into the tendon, in series with the CE: the "
                       "held stiffness is the series pair's, k_t k_ce / (k_t + k_ce), which the tendon's k_t caps for "
                       "every CE, so the cross-bridges' short-range stiffness shows less "
                       f"(Huxley / {n.get('reference')}: {_span(n.get('ratio', {}))} with this tendon, "
                       f"{_span(rigid_ratio)} with a rigid one)",
                       ratio=n.get("ratio"), ratio_rigid_tendon=rigid_ratio, k_held_N_per_mm=n.get("k_held_N_per_mm"),
                       k_held_reference_N_per_mm=n.get("k_held_reference_N_per_mm"))
    return {}


def _span(values: Mapping[str, float]) -> str:
    v = [float(x) for x in values.values()]
    return f"{min(v):.3g}-{max(v):.3g}x" if v else "n/a"
