"""herzog_leonard2002 (cat soleus force enhancement): numbers and checks from the outcome (``analyse``)
and why a check does not hold (``causes``)."""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

from ..protocol import Outcome
from .config import of
from ..validation_common import explain, kind_of, HUXLEY_KINDS, model_check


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
    c = of(cfg)
    win, crit = c.windows, c.criteria
    who = ["measured"] + models
    col = {"measured": "force_measured_N", **{m: f"force_{m}_N" for m in models}}
    res: dict[str, Any] = {"rms_error_N": {m: {} for m in models}, "isometric_force_N": {w: {} for w in who},
                           "rfe_N": {w: {} for w in who}, "pfe_N": {w: {} for w in who},
                           "enhancement_decay_s": {w: {} for w in who}, "rise_time_90_s": {}, "trials": {},
                           "wall_seconds": outcome.context["wall_seconds"],
                           "excluded": list(c.trials.exclude)}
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
                                                                                   win.before_off_s)
        if iso0:  # the time from stimulation to 90 % of the isometric plateau (activation dynamics)
            r0, s = iso0[0], outcome.series[iso0[0]["id"]]
            for w in who:
                plateau = _window(r0, s["t_s"], s[col[w]], win.before_off_s)
                base = float(s[col[w]][0])
                up = np.flatnonzero((s["t_s"] >= r0["t_on_s"]) & (s[col[w]] >= base + 0.9 * (plateau - base)))
                res["rise_time_90_s"].setdefault(w, {})[key] = float(s["t_s"][up[0]] - r0["t_on_s"]) if up.size else None
        if not iso9:
            continue
        s9 = outcome.series[iso9[0]["id"]]
        for w in who:
            ref_act = _window(iso9[0], s9["t_s"], s9[col[w]], win.before_off_s)
            ref_pas = _window(iso9[0], s9["t_s"], s9[col[w]], win.after_off_s)
            for r in rs:
                if r["kind"] != "active_stretch":
                    continue
                s = outcome.series[r["id"]]
                name = f"{r['start_mm']:.0f}to{r['end_mm']:.0f}mm"
                res["rfe_N"][w].setdefault(name, {})[key] = _window(r, s["t_s"], s[col[w]], win.before_off_s) - ref_act
                res["pfe_N"][w].setdefault(name, {})[key] = _window(r, s["t_s"], s[col[w]], win.after_off_s) - ref_pas
                res["enhancement_decay_s"][w].setdefault(name, {})[key] = _decay_s(r, s["t_s"], s[col[w]], ref_act)
    checks = []
    meas = res["rfe_N"]["measured"]
    big = max(meas, key=lambda n: float(n.split("to")[1][:-2]) - float(n.split("to")[0])) if meas else None
    frac = crit.enhancement_fraction
    for m in models:
        active = {k: v for k, v in res["rms_error_N"][m].items()}
        worst = max(active, key=active.get)
        checks.append(model_check(cfg, "rms_error", m, active[worst] <= crit.rms_max_N,
                                  f"RMS force error <= {crit.rms_max_N:g} N in every trial", worst_trial=worst,
                                  worst_rms_N=active[worst], median_rms_N=float(np.median(list(active.values())))))
        iso_ok, iso_n = True, {}
        for name, per in res["isometric_force_N"]["measured"].items():
            for sp, fm in per.items():
                fo = res["isometric_force_N"][m][name][sp]
                iso_n[f"{name}@{sp}"] = {"measured_N": fm, "ours_N": fo}
                iso_ok &= abs(fo / fm - 1.0) <= crit.isometric_rel_tol
        checks.append(model_check(cfg, "isometric_force", m, iso_ok,
                                  f"isometric force before deactivation within {100 * crit.isometric_rel_tol:g} % "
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


# ---- causes of the checks that do not hold (the causes hook) -------------------------------------
def causes(cid: str, s: Mapping[str, Any], c: Mapping[str, Any], _all: Any) -> dict[str, Any]:
    """Rules for the Herzog & Leonard 2002 checks."""
    m = c.get("model")
    if m is None:
        return {}
    res = s["results"]
    kind = kind_of(s, m)
    p = s["parameters"]["muscles"].get(m, {})
    if cid in ("rfe_9mm", "rfe_grows_with_stretch", "pfe_9mm"):
        big = max(res["rfe_N"]["measured"], key=lambda k: float(k.split("to")[1][:-2]) - float(k.split("to")[0]))
        ev = {"rfe_ours_N": res["rfe_N"][m].get(big), "rfe_measured_N": res["rfe_N"]["measured"].get(big),
              "pfe_ours_N": res["pfe_N"][m].get(big), "pfe_measured_N": res["pfe_N"]["measured"].get(big),
              "decay_s": res["enhancement_decay_s"][m].get(big)}
        if kind == "huxley_thesis":
            return explain("numerics",
                        "the thesis's numerics (forward Euler, random bins, no drift correction) leave a small force "
                        "after the stretch and after deactivation that the same model with exact transport (huxley) "
                        "does not have; it shrinks with the time step, not with the bin count (docs/models.md, Cat "
                        "soleus): a step error, not history dependence",
                        also=["physics"], huxley_rfe_N=res["rfe_N"].get("huxley", {}).get(big),
                        huxley_pfe_N=res["pfe_N"].get("huxley", {}).get(big), **ev)
        if kind in HUXLEY_KINDS:
            why = ("a cross-bridge model without titin has no memory of the stretch: the bridge distribution returns "
                   f"to its isometric form at the rates f1 + g1 = {p.get('f1', math.nan) + p.get('g1', math.nan):.4g} /s, "
                   "so the force falls back to the isometric force at 9 mm within the decay time given, and nothing "
                   "stays after deactivation (Herzog & Leonard's proposed mechanism, a titin-like element engaged by "
                   "activation, is absent)")
        elif kind == "hill_srs" and p.get("srs_reference", "onset") == "onset":
            why = ("De Groote's SRS element (reference fixed at the onset, no turnover) holds its force "
                   "gamma delta a F_L F_max (gamma delta = 1.6) once stretched past delta, for as long as the muscle "
                   "is active: a lasting force, not the measured enhancement (rfe_ours_N beside rfe_measured_N); "
                   "it is proportional to the activation, so nothing stays after deactivation, and no element is "
                   "engaged by activation")
        elif kind == "hill_srs":
            why = ("the SRS element's force relaxes with its turnover time srs_tau; like the Hill CE it has no memory "
                   "beyond it, and no element is engaged by activation")
        else:
            why = ("a Hill CE's force depends only on its present length, velocity and activation: once the stretch "
                   "stops it is the isometric force at the final length, and the PE is purely elastic")
        return explain("physics", why, **ev)
    if cid == "isometric_force" and kind == "hill_simple":
        return explain("physics", "Hill_simple has no parallel element: at 9 mm it misses the passive force of the "
                    "muscle (6-7 N measured before stimulation) and its CE sits on the descending limb",
                    **c["numbers"])
    if cid == "isometric_force":
        return explain("tolerance", "the isometric forces are predicted from F_max at 0 mm and the kinds' force-length "
                    "width (not fitted at 9 mm)", **c["numbers"])
    if cid == "rms_error":
        rise = res.get("rise_time_90_s", {})
        return explain("seed_gap",
                    "the force rises and falls with the thesis's activation time constants (40 / 70 ms), far faster than "
                    "the slow-twitch soleus (90 % rise times given), and no kind reproduces the force enhancement; the "
                    "worst trials are the long active stretches",
                    also=["physics"], rise_time_90_ours_s=rise.get(m), rise_time_90_measured_s=rise.get("measured"),
                    t_act_s=p.get("t_act"), t_deact_s=p.get("t_deact"), **c["numbers"])
    return {}
