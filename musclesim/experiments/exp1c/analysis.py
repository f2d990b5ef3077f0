"""Experiment 1c (eccentric force): numbers and checks from the outcome (``analyse``) and why a check
does not hold (``causes``)."""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from ..base import check
from ..causes import explain
from ..protocol import Outcome
from .config import of
from .protocol import run


def _span(t: np.ndarray, ph: Mapping[str, Any], dt: float) -> np.ndarray:
    return np.flatnonzero((t >= ph["t_start"] - 0.5 * dt) & (t <= ph["t_start"] + ph["duration"] + 0.5 * dt))


def analyse(cfg: Mapping[str, Any], outcome: Outcome) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """Results and checks, with the Hill-side controls of ``[hill_controls]`` (:mod:`.hill_controls`)."""
    res, checks = _analyse(cfg, outcome)
    from ..hill_controls import attach
    hc = attach(cfg, outcome, checks, run=run, analyse=_analyse)
    if hc is not None:
        res["hill_controls"] = hc
    return res, checks


def _analyse(cfg: Mapping[str, Any], outcome: Outcome) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    runs, series = outcome.runs, outcome.series
    cf = of(cfg)
    dt = cf.simulation.dt
    l_opt = cf.initial.l_ce_opt
    frac = cf.analysis.early_fraction
    top_frac = cf.analysis.top_fraction
    models = list(dict.fromkeys(r["model"] for r in runs))
    speeds = sorted({r["speed_m_per_s"] for r in runs})
    res: dict[str, Any] = {"speeds_m_per_s": speeds, "concentric_force_at_l_ce_opt_N": {},
                           "eccentric_force_at_l_ce_opt_N": {}, "eccentric_onset_peak_N": {}, "top_force_N": {}}
    for m in models:
        for key in ("concentric_force_at_l_ce_opt_N", "eccentric_force_at_l_ce_opt_N", "eccentric_onset_peak_N",
                    "top_force_N"):
            res[key][m] = []
        for v in speeds:
            r = next(r for r in runs if r["model"] == m and r["speed_m_per_s"] == v)
            s = series[r["id"]]
            t, F, lce = s["t_s"], s["force_N"], s["l_ce_m"]
            st, sh, back = (_span(t, ph, dt) for ph in r["phases"])
            res["concentric_force_at_l_ce_opt_N"][m].append(float(F[sh[np.argmin(np.abs(lce[sh] - l_opt))]]))
            res["eccentric_force_at_l_ce_opt_N"][m].append(float(F[back[np.argmin(np.abs(lce[back] - l_opt))]]))
            lm = s["l_mtc_m"][st]
            early = st[lm - lm[0] <= frac * (lm[-1] - lm[0])]
            res["eccentric_onset_peak_N"][m].append(float(F[early].max() - F[st[0]]))
            top = st[lm - lm[0] >= (1.0 - top_frac) * (lm[-1] - lm[0])]
            res["top_force_N"][m].append(float(F[top].max()))

    checks = []
    conc = res["concentric_force_at_l_ce_opt_N"]
    hills = [m for m in ("hill_expanded", "hill_simple") if m in models]
    if "huxley" in models and hills:
        ok = all(h > x for m in hills for h, x in zip(conc["huxley"], conc[m]))
        checks.append(check(cfg, "huxley_higher_concentric_force", ok,
                            "during shortening, at l_CE = l_CE,opt, Huxley's force exceeds every Hill model's at every "
                            "speed", speeds_m_per_s=speeds, **{f"{m}_N": conc[m] for m in ["huxley"] + hills}))
    if "huxley" in models and "hill_expanded" in models and len(speeds) > 1:
        ex = np.array(conc["huxley"]) - np.array(conc["hill_expanded"])
        res["concentric_excess_over_hill_expanded_N"] = ex
        checks.append(check(cfg, "huxley_excess_grows_with_speed", bool(np.all(np.diff(ex) > 0)),
                            "Huxley - Hill_expanded concentric force at l_CE,opt increases with every speed step",
                            speeds_m_per_s=speeds, excess_N=ex))
    if hills and len(speeds) > 1:
        ok = all(bool(np.all(np.diff(conc[m]) < 0)) for m in hills)
        checks.append(check(cfg, "hill_force_drops_with_speed", ok,
                            "Hill models' concentric force at l_CE,opt decreases with every speed step",
                            speeds_m_per_s=speeds, **{f"{m}_N": conc[m] for m in hills}))
    if "huxley" in models and "hill_expanded" in models and len(speeds) > 1:
        pk = np.array(res["eccentric_onset_peak_N"]["huxley"])
        pe = np.array(res["eccentric_onset_peak_N"]["hill_expanded"])
        checks.append(check(cfg, "huxley_eccentric_onset_peak_grows",
                            bool(pk[-1] > pe[-1] and np.all(np.diff(pk) > 0)),
                            f"force rise above the onset force in the first {100 * frac:g} % of the first stretch: "
                            "Huxley's increases with every speed step and exceeds Hill_expanded's at the top speed",
                            speeds_m_per_s=speeds, huxley_onset_rise_N=pk, hill_expanded_onset_rise_N=pe))
    if "huxley" in models and "hill_expanded" in models:
        th, te = np.array(res["top_force_N"]["huxley"]), np.array(res["top_force_N"]["hill_expanded"])
        checks.append(check(cfg, "huxley_top_peak_higher", bool(np.all(th > te)),
                            f"the peak force in the last {100 * top_frac:g} % of the first stretch (the longest lengths) "
                            "is higher for Huxley than for Hill_expanded at every speed", speeds_m_per_s=speeds, huxley_N=th, hill_expanded_N=te))
    return res, checks


# ---- causes of the checks that do not hold (the causes hook; :mod:`.causes`) ----------------------
def causes(cid: str, s: Mapping[str, Any], check: Mapping[str, Any], _all: Mapping[str, Any]) -> dict[str, Any]:
    """Why the Exp 1c check ``cid`` does not hold (the :meth:`~musclesim.experiments.protocol.Protocol.causes` hook)."""
    if cid != "huxley_top_peak_higher":
        return {}
    from musclesim.muscles import create, kernels as K
    from musclesim.muscles.analytic import huxley_force_velocity

    n = check["numbers"]
    mus = s["parameters"]["muscles"]
    if "huxley" not in mus or "hill_expanded" not in mus:
        return {}
    hx = create("huxley", **{k: v for k, v in mus["huxley"].items() if k != "kind"})
    hl = create("hill_expanded", **{k: v for k, v in mus["hill_expanded"].items() if k != "kind"})
    vmax = K.hill_vmax(hl.p, 1.0)
    fv = {"huxley": [huxley_force_velocity(hx.params, v) for v in n["speeds_m_per_s"]],
          "hill_expanded": [K.hill_fv(hl.p, v, vmax)[0] for v in n["speeds_m_per_s"]]}
    lower = [v for v, a, b in zip(n["speeds_m_per_s"], n["huxley_N"], n["hill_expanded_N"]) if not a > b]
    return explain("physics",
                "the steady-state eccentric force-velocity curves cross: F/F_iso at v_CE = "
                + ", ".join(f"{v:g} m/s Huxley {a:.3f} / Hill {b:.3f}" for v, a, b in
                            zip(n["speeds_m_per_s"], fv["huxley"], fv["hill_expanded"]))
                + f" (Huxley's closed form, Hill's F_V; the tendon's share of the speed neglected), and Huxley's "
                f"peak is lower exactly at the speeds where its curve is below Hill's ({', '.join(f'{v:g}' for v in lower)} m/s)",
                steady_force_velocity=fv, huxley_not_higher_at_m_per_s=lower, **n)
