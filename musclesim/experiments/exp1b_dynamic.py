"""Dynamic stiffness at the Exp 1b operating point (``scenarios/exp1b_dynamic.toml``).

The thesis's Exp 1b fits ``dF = k dl + b dv`` per segment of a slow ramp; with a compliant tendon and
a force-velocity damper that fit mixes elastic stiffness and series viscosity. Here the complex
stiffness ``K(jw) = dF/dl`` is identified directly, per model and frequency, from small sinusoidal
MTC length changes (one frequency per simulation), at the MTC (force over MTC length) and at the CE
(CE force over CE length, the same runs). ``Re K`` is the elastic stiffness (N/m), ``Im K / w`` the
damping (N s/m). For Huxley's CE, ``Re K`` must rise to the short-range stiffness of the bound
bridges, ``a F_L C2 N0 / lambda``, isometrically ``2 a F_L F_max / (lambda h)``; a Hill CE's ``Re K``
is its force-length slope ``a F_max F_L'`` at every frequency (its F-V relation adds only damping).
Also the stiffness ``dF/dl`` at the end of a fast ramp of the Exp 1b stretch length vs the ramp duration.

Each model's history (scenario ``operating_point.scenario``: excitation step, 80 mm/s stretch, hold,
up to the onset of its small stretch) is simulated once per task; every perturbation starts from a
copy of that state, beside an unperturbed copy over the same time grid whose output is subtracted
(it removes the slow force drift after the hold exactly, in a linear response).

Protocol (:mod:`.protocol`): :func:`run` (tasks through :mod:`musclesim.executor`, recorded,
resumable), :func:`analyse`, :func:`figures`, :func:`notes`.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from .base import grid, ramp_profile, save_figure, step_excitation
from .config import Key, ScenarioError, Table
from .protocol import Outcome, RunOptions, run_recorded
from .overrides import DRAW
from .variants import VARIANTS

__all__ = ["SCHEMA", "THESIS_KEYS", "CLAIM_KEYS", "run", "analyse", "figures", "notes", "task",
           "task_args", "identify"]

SCHEMA: dict[str, Any] = {
    "operating_point": Table({
        "scenario": Key("str", choices=("exp1b",), doc="scenario whose history up to small_stretch.t_start "
                                                      "sets the operating point"),
    }),
    "sine": Table({
        "frequencies": Key("floats", "Hz", lo=0.0, lo_open=True, min_len=1),
        "amplitude": Key("float", "m", lo=0.0, lo_open=True, doc="MTC length amplitude"),
        "samples_per_period": Key("int", "-", lo=8),
        "settle_s": Key("float", "s", lo=0.0),
        "settle_cycles": Key("int", "-", lo=0),
        "measure_cycles": Key("int", "-", lo=1),
        "max_velocity": Key("float", "m/s", lo=0.0, lo_open=True,
                            doc="the amplitude at f is min(amplitude, max_velocity / (2 pi f))"),
        "linearity_factor": Key("float", "-", lo=1.0, lo_open=True),
    }),
    "fast_ramp": Table({
        "length": Key("float", "m", lo=0.0, lo_open=True),
        "durations_ms": Key("floats", "ms", lo=0.0, lo_open=True, min_len=1),
        "samples": Key("int", "-", lo=2),
    }),
}
THESIS_KEYS: tuple[str, ...] = ()
CLAIM_KEYS: tuple[str, ...] = ()
LEVELS = ("ce", "mtc")


# ---- configuration -----------------------------------------------------------------------------
def _history(cfg: Mapping[str, Any]) -> dict[str, Any]:
    """The operating point's scenario config (same --quick as this one)."""
    from musclesim.resources import scenario_path

    from . import exp1b
    from .config import load_protocol_config

    name = cfg["operating_point"]["scenario"]  # the schema allows exp1b only
    op = load_protocol_config(scenario_path(name), exp1b, quick=bool(cfg.get("quick", False)))
    if cfg.get("muscle_spec"):  # --set spec.*.PARAM: the muscles are built from the operating point's config
        op["muscle_spec"] = cfg["muscle_spec"]
    if cfg.get(DRAW):  # --ensemble: the same for a variant's draw
        op[DRAW] = cfg[DRAW]
    return op


def task_args(cfg: Mapping[str, Any], op: Mapping[str, Any], variant: str, part: str) -> dict[str, Any]:
    """Arguments of :func:`task` (plain, picklable, JSON-able): one model, ``part`` = ``sine`` or ``ramp``."""
    from .base import muscle_overrides

    ini = op["initial"]
    var = VARIANTS[variant]
    over = muscle_overrides(op, variant, l_ce_opt=ini["l_ce_opt"], l_mtc0=ini["l_mtc"], l_ce0=ini["l_ce0"])
    return {"variant": variant, "kind": var.kind, "overrides": {**over, **var.options}, "part": part,
            "dt": op["simulation"]["dt"], "l_mtc0": ini["l_mtc"], "ramps": list(op["ramps"]),
            "excitation": dict(op["excitation"]), "t_op": op["small_stretch"]["t_start"],
            "sine": dict(cfg["sine"]), "fast_ramp": dict(cfg["fast_ramp"])}


# ---- one task ------------------------------------------------------------------------------------
def _run(muscle, s0: np.ndarray, t: np.ndarray, l: np.ndarray, u: float) -> np.ndarray:
    from musclesim.muscles import kernels as K

    s = s0.copy()
    out = np.empty((t.shape[0], K.N_OUT))
    bad = muscle.kernels.run(muscle.p, s, t, l, np.full(t.shape[0], u), False, out)
    if bad >= 0:
        raise FloatingPointError(f"{muscle.kind}: non-finite force at step {bad}")
    return out


def identify(x: np.ndarray, y: np.ndarray, w: float, t: np.ndarray) -> complex:
    """``Y/X`` of two signals sampled at ``t`` (whole periods of ``2 pi / w``, uniform, the last
    sample left out): the ratio of their DFT coefficients at ``w``."""
    e = np.exp(-1j * w * t)
    return complex(np.sum(y * e) / np.sum(x * e))


def identify_kb(l: np.ndarray, v: np.ndarray, F: np.ndarray, w: float, t: np.ndarray) -> tuple[float, float]:
    """Real ``k`` (N/m) and ``b`` (N s/m) with ``F = k l + b v`` at frequency ``w`` (the DFT
    coefficients' real and imaginary parts: two equations), ``v`` being the velocity the model itself
    used in each step -- the frequency-domain form of the thesis's ``dF = k dl + b dv``. For an exact
    time integration it equals ``(Re K, Im K / w)``; for a scheme whose force depends on a
    backward-difference velocity (the Hill CE) it removes that scheme's phase lag of half a step."""
    e = np.exp(-1j * w * t)
    L, V, Fh = np.sum(l * e), np.sum(v * e), np.sum(F * e)
    A = np.array([[L.real, V.real], [L.imag, V.imag]])
    k, b = np.linalg.solve(A, np.array([Fh.real, Fh.imag]))
    return float(k), float(b)


def task(args: Mapping[str, Any]) -> dict[str, Any]:
    """One model's history, then its sine or ramp perturbations (module-level, for the executor)."""
    from musclesim.muscles import OUT_F_CE, OUT_FORCE, OUT_L_CE, OUT_STIFF, OUT_V_CE, create

    wall0 = time.perf_counter()
    muscle = create(args["kind"], **args["overrides"])
    dt = float(args["dt"])
    t = grid(args["t_op"], dt)
    l, _ = ramp_profile(t.shape[0], dt, args["l_mtc0"], args["ramps"])
    u = step_excitation(t, dt, args["excitation"])
    s = muscle.initial_state(l[0], u[0])
    from musclesim.muscles import kernels as K

    out = np.empty((t.shape[0], K.N_OUT))
    bad = muscle.kernels.run(muscle.p, s, t, l, u, False, out)  # advances s to t_op
    if bad >= 0:
        raise FloatingPointError(f"{muscle.kind}: non-finite force in the history at step {bad}")
    l_op, u_op = float(l[-1]), float(u[-1])
    op = {"l_mtc_m": l_op, "excitation": u_op, "activation": float(s[0]), "l_ce_m": float(out[-1, OUT_L_CE]),
          "force_N": float(out[-1, OUT_FORCE]), "ce_stiffness_N_per_m": float(out[-1, OUT_STIFF])}
    res: dict[str, Any] = {"operating_point": op}

    def sine(f: float, amp: float) -> dict[str, complex]:
        sp = args["sine"]
        n_per = max(int(sp["samples_per_period"]), int(round(1.0 / (f * dt))))
        h = 1.0 / (f * n_per)
        n_set = max(int(sp["settle_cycles"]), math.ceil(sp["settle_s"] * f))
        n = (n_set + int(sp["measure_cycles"])) * n_per
        tt = np.arange(n + 1) * h
        w = 2.0 * math.pi * f
        lp = l_op + amp * np.sin(w * tt)
        po = _run(muscle, s, tt, lp, u_op)
        bo = _run(muscle, s, tt, np.full_like(tt, l_op), u_op)
        win = slice(n_set * n_per, n)
        tw = tt[win]
        dl = lp - l_op
        dv = np.concatenate(([0.0], np.diff(lp) / h))  # the MTC velocity of each step, at its end sample
        dF = po[:, OUT_FORCE] - bo[:, OUT_FORCE]
        dlc = po[:, OUT_L_CE] - bo[:, OUT_L_CE]
        dvc = po[:, OUT_V_CE] - bo[:, OUT_V_CE]
        dFc = po[:, OUT_F_CE] - bo[:, OUT_F_CE]
        return {"mtc": identify(dl[win], dF[win], w, tw), "ce": identify(dlc[win], dFc[win], w, tw),
                "mtc_kb": identify_kb(dl[win], dv[win], dF[win], w, tw),
                "ce_kb": identify_kb(dlc[win], dvc[win], dFc[win], w, tw),
                "ce_excursion_m": float(np.max(np.abs(dlc))), "amplitude_m": amp, "dt_s": h}

    if args["part"] == "sine":
        sp = args["sine"]
        freqs = [float(f) for f in sp["frequencies"]]
        amp = lambda f: min(float(sp["amplitude"]), float(sp["max_velocity"]) / (2.0 * math.pi * f))  # noqa: E731
        K = {lev: [] for lev in LEVELS}
        KB = {lev: [] for lev in LEVELS}
        excursion, amps, steps = [], [], []
        for f in freqs:
            r = sine(f, amp(f))
            for lev in LEVELS:
                K[lev].append([r[lev].real, r[lev].imag])
                KB[lev].append(list(r[f"{lev}_kb"]))
            excursion.append(r["ce_excursion_m"])
            amps.append(r["amplitude_m"])
            steps.append(r["dt_s"])
        lin = {}
        for f in sorted({freqs[0], freqs[-1]}):
            r1 = sine(f, amp(f))
            r2 = sine(f, amp(f) * float(sp["linearity_factor"]))
            lin[f"{f:g}"] = {lev: abs(r2[lev] - r1[lev]) / abs(r1[lev]) for lev in LEVELS}
        res.update(frequency_Hz=freqs, K=K, kb=KB, amplitude_m=amps, dt_s=steps, ce_excursion_m=excursion,
                   linearity_rel_change=lin)
    else:
        fr = args["fast_ramp"]
        L = float(fr["length"])
        ramp = {lev: [] for lev in LEVELS}
        for d_ms in fr["durations_ms"]:
            T = 1e-3 * float(d_ms)
            n = max(int(fr["samples"]), int(round(T / dt)))
            tt = np.linspace(0.0, T, n + 1)
            po = _run(muscle, s, tt, l_op + L * tt / T, u_op)
            bo = _run(muscle, s, tt, np.full_like(tt, l_op), u_op)
            dF = po[-1, OUT_FORCE] - bo[-1, OUT_FORCE]
            ramp["mtc"].append(float(dF / L))
            dlc = po[-1, OUT_L_CE] - bo[-1, OUT_L_CE]
            ramp["ce"].append(float((po[-1, OUT_F_CE] - bo[-1, OUT_F_CE]) / dlc) if dlc != 0 else None)
        res.update(durations_ms=[float(d) for d in fr["durations_ms"]], ramp=ramp)
    res["wall_s"] = time.perf_counter() - wall0
    return res


# ---- the protocol hook ------------------------------------------------------------------------------
def run(cfg: Mapping[str, Any], variants: list[str], opts: RunOptions) -> Outcome:
    """One task per (model, part), through the executor and recorded in ``opts.work/tasks.jsonl``
    (resumable); the outcome has no series (the results are in the summary)."""
    import dataclasses

    from musclesim.muscles import create

    try:
        op = _history(cfg)
    except ScenarioError as exc:
        raise ScenarioError(f"{cfg['file']}: operating_point.scenario: {exc}") from None
    tasks = {f"{m}/{part}": task_args(cfg, op, m, part) for m in variants for part in ("sine", "ramp")}
    done, record, wall = run_recorded(cfg, tasks, task, opts)
    muscles = {}
    for m in variants:
        mus = create(VARIANTS[m].kind, **tasks[f"{m}/sine"]["overrides"])
        muscles[m] = {"kind": mus.kind, **dataclasses.asdict(mus.params)}
    context = {"tasks": done, "variants": list(variants), "muscles": muscles,
               "wall_seconds": wall,
               "operating_point_scenario": cfg["operating_point"]["scenario"]}
    return Outcome(runs=[], series={}, muscles=muscles, context=context, record=record)


# ---- analysis ---------------------------------------------------------------------------------------
def srs_limit(params: Mapping[str, Any], activation: float, fl: float = 1.0) -> float:
    """Isometric short-range stiffness of the Huxley CE, ``2 a F_L F_max / (lambda h)`` (N/m),
    ``lambda = 2 l_ce_opt / s``."""
    lam = 2.0 * params["l_ce_opt"] / params["s"]
    return 2.0 * activation * fl * params["f_max"] / (lam * params["h"])


def _fl(params: Mapping[str, Any], l_ce: float) -> tuple[float, float]:
    """F_L and dF_L/dl (1/m) through the kernels' own force-length function."""
    from musclesim.muscles import create, kernels as K

    m = create(params["kind"], **{k: v for k, v in params.items() if k != "kind"})
    fl, dfl = K.force_length(m.p, l_ce)
    return float(fl), float(dfl)


def analyse(cfg: Mapping[str, Any], outcome: Outcome) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    context = outcome.context
    done = context["tasks"]
    models = context["variants"]
    params = context.get("muscles", {})
    res: dict[str, Any] = {"dynamic_stiffness": {}, "srs_limit_N_per_m": {}, "srs_limit_at_operating_point_N_per_m": {},
                           "fl_slope_stiffness_N_per_m": {}, "ramp_stiffness": {}, "operating_point": {},
                           "linearity_rel_change": {}, "ce_excursion_max_m": {},
                           "operating_point_scenario": context["operating_point_scenario"],
                           "wall_seconds": context["wall_seconds"]}
    for m in models:
        sn, rp = done[f"{m}/sine"], done[f"{m}/ramp"]
        f = np.array(sn["frequency_Hz"])
        w = 2.0 * np.pi * f
        res["dynamic_stiffness"][m] = {lev: {"frequency_Hz": f.tolist(),
                                             "stiffness_N_per_m": [k[0] for k in sn["K"][lev]],
                                             "damping_Ns_per_m": (np.array([k[1] for k in sn["K"][lev]]) / w).tolist(),
                                             "amplitude_m": sn["amplitude_m"], "dt_s": sn["dt_s"],
                                             "kb_stiffness_N_per_m": [kb[0] for kb in sn["kb"][lev]],
                                             "kb_damping_Ns_per_m": [kb[1] for kb in sn["kb"][lev]]}
                                       for lev in LEVELS}
        res["ramp_stiffness"][m] = {lev: {"duration_ms": rp["durations_ms"], "stiffness_N_per_m": rp["ramp"][lev]}
                                    for lev in LEVELS}
        opp = sn["operating_point"]
        res["operating_point"][m] = opp
        res["linearity_rel_change"][m] = sn["linearity_rel_change"]
        res["ce_excursion_max_m"][m] = float(max(sn["ce_excursion_m"]))
        p = params.get(m)
        if p is not None:
            fl, dfl = _fl(p, opp["l_ce_m"])
            res["fl_slope_stiffness_N_per_m"][m] = opp["activation"] * p["f_max"] * dfl
            if p["kind"] == "huxley":
                res["srs_limit_N_per_m"][m] = srs_limit(p, opp["activation"])
                res["srs_limit_at_operating_point_N_per_m"][m] = srs_limit(p, opp["activation"], fl)
            else:
                res["srs_limit_N_per_m"][m] = None
                res["srs_limit_at_operating_point_N_per_m"][m] = None
    if "huxley" in models and res["srs_limit_N_per_m"].get("huxley"):
        top = res["dynamic_stiffness"]["huxley"]["ce"]["stiffness_N_per_m"][-1]
        res["huxley_ce_top_frequency_vs_srs_limit"] = top / res["srs_limit_N_per_m"]["huxley"]
        srs_op = res["srs_limit_at_operating_point_N_per_m"]["huxley"]
        res["huxley_ce_top_frequency_vs_srs_at_operating_point"] = top / srs_op
        res["huxley_ce_top_frequency_vs_bound_bridges"] = top / res["operating_point"]["huxley"]["ce_stiffness_N_per_m"]
    for m in models:
        # (the plain Hill CEs only: huxley and hill_srs carry short-range stiffness beside the F_L slope)
        if m in res["fl_slope_stiffness_N_per_m"] and VARIANTS[m].kind not in ("huxley", "hill_srs"):
            ref = res["fl_slope_stiffness_N_per_m"][m]
            for key, col in (("hill_ce_vs_fl_slope_max_rel_dev", "stiffness_N_per_m"),
                             ("hill_ce_kb_vs_fl_slope_max_rel_dev", "kb_stiffness_N_per_m")):
                ks = np.array(res["dynamic_stiffness"][m]["ce"][col])
                res.setdefault(key, {})[m] = float(np.max(np.abs(ks - ref)) / abs(ref))
            # Re K of a CE whose force depends on the backward-difference velocity of its implicit
            # step: k + b (1 - cos(w h)) / h, not k -- predicted from the fitted k, b at the top frequency
            d = res["dynamic_stiffness"][m]["ce"]
            wt, ht = 2.0 * math.pi * d["frequency_Hz"][-1], d["dt_s"][-1]
            res.setdefault("hill_ce_re_k_top_frequency", {})[m] = {
                "measured_N_per_m": d["stiffness_N_per_m"][-1],
                "predicted_from_backward_difference_N_per_m":
                    d["kb_stiffness_N_per_m"][-1] + d["kb_damping_Ns_per_m"][-1] * (1.0 - math.cos(wt * ht)) / ht,
                "dt_s": ht}
    return res, []


# ---- figures and notes ----------------------------------------------------------------------------
def figures(folder: Path, summary: Mapping[str, Any], series: Mapping[str, Any]) -> list[str]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    res = summary["results"]
    models = summary["models"]
    fig, ax = plt.subplots(2, 3, figsize=(15, 8))
    for j, lev in enumerate(LEVELS):
        for m in models:
            d = res["dynamic_stiffness"][m][lev]
            c, lab = VARIANTS[m].color, VARIANTS[m].label
            ax[0, j].semilogx(d["frequency_Hz"], d["stiffness_N_per_m"], "o-", color=c, ms=3, label=f"{lab} Re K")
            ax[0, j].semilogx(d["frequency_Hz"], d["kb_stiffness_N_per_m"], "s--", color=c, ms=4, mfc="none",
                              label=f"{lab} k of F = k l + b v")
            ax[1, j].semilogx(d["frequency_Hz"], d["damping_Ns_per_m"], "o-", color=c, ms=3, label=lab)
            if lev == "ce" and res["fl_slope_stiffness_N_per_m"].get(m) is not None:
                ax[0, j].axhline(res["fl_slope_stiffness_N_per_m"][m], color=c, ls=":", lw=1)
        for m, v in res["srs_limit_N_per_m"].items():
            if v is not None:
                ax[0, j].axhline(v, color="k", ls="--", lw=1, label="2 a F_max / (lambda h)")
        name = {"ce": "CE: dF_CE / dl_CE", "mtc": "MTC: dF / dl_MTC"}[lev]
        ax[0, j].set(ylabel="stiffness (N/m)", title=f"{name}, stiffness (dotted: a F_max F_L')")
        ax[0, j].set_yscale("symlog", linthresh=10.0)
        ax[1, j].set(ylabel="Im K / w (N s/m)", xlabel="frequency (Hz)", title=f"{name}, damping")
        ax[1, j].set_yscale("symlog", linthresh=1e-3)
    for m in models:
        d = res["ramp_stiffness"][m]
        c, lab = VARIANTS[m].color, VARIANTS[m].label
        ax[0, 2].semilogx(d["mtc"]["duration_ms"], d["mtc"]["stiffness_N_per_m"], "o-", color=c, ms=3,
                          label=f"{lab} MTC")
        ax[0, 2].semilogx(d["ce"]["duration_ms"], d["ce"]["stiffness_N_per_m"], "s--", color=c, ms=3,
                          mfc="none", label=f"{lab} CE")
    for m, v in res["srs_limit_N_per_m"].items():
        if v is not None:
            ax[0, 2].axhline(v, color="k", ls="--", lw=1)
    ax[0, 2].set_yscale("symlog", linthresh=10.0)
    ax[0, 2].set(xlabel="ramp duration (ms)", ylabel="dF / dl at the end of the ramp (N/m)",
                 title=f"fast ramp of {1e3 * summary['parameters']['config']['fast_ramp']['length']:g} mm")
    ax[1, 2].axis("off")
    op = res["operating_point"]
    ax[1, 2].text(0.0, 1.0, "operating point (exp1b, onset of the small stretch):\n" + "\n".join(
        f"{m}: a = {o['activation']:.3f}, l_CE = {1e3 * o['l_ce_m']:.2f} mm, F = {o['force_N']:.3f} N, "
        f"CE out {o['ce_stiffness_N_per_m']:.3g} N/m" for m, o in op.items())
        + "\n\nCE out: Huxley a F_L C2 N0 / lambda (bound bridges),\nHill dF_CE/dl_CE at v = 0",
        va="top", fontsize=8, family="monospace", transform=ax[1, 2].transAxes)
    for a in ax.flat[:5]:
        a.grid(alpha=0.3, which="both")
    ax[0, 0].legend(fontsize=6)
    ax[0, 2].legend(fontsize=6, ncol=2)
    fig.suptitle("Dynamic stiffness K(jw) = dF/dl at the Exp 1b operating point (small sinusoids; "
                 "dashed: Huxley's isometric SRS limit)")
    return [save_figure(fig, folder, "exp1b_dynamic_stiffness.png")]


def notes(summary: Mapping[str, Any]) -> str:
    res = summary["results"]
    f = res["dynamic_stiffness"][summary["models"][0]]["ce"]["frequency_Hz"]
    head = "| model | level | " + " | ".join(f"{x:g} Hz" for x in f) + " |"
    lines = ["Elastic stiffness Re K (N/m) per frequency (damping Im K / w in summary.json):", "", head,
             "|---|---" + "|---" * len(f) + "|"]
    for m, lv in res["dynamic_stiffness"].items():
        for lev, d in lv.items():
            lines.append(f"| {m} | {lev} | " + " | ".join(f"{k:.4g}" for k in d["stiffness_N_per_m"]) + " |")
    lines.append("")
    srs = res["srs_limit_N_per_m"].get("huxley")
    if srs:
        srs_op = res["srs_limit_at_operating_point_N_per_m"]["huxley"]
        bound = res["operating_point"]["huxley"]["ce_stiffness_N_per_m"]
        lines.append(f"Huxley: isometric SRS limit 2 a F_max / (lambda h) = {srs:.4g} N/m "
                     f"(with F_L at the operating point {srs_op:.4g} N/m; "
                     f"the bound bridges' a F_L C2 N0 / lambda {bound:.4g} N/m); "
                     f"CE Re K at {f[-1]:g} Hz is {res['huxley_ce_top_frequency_vs_srs_limit']:.4f} x the isometric limit, "
                     f"{res['huxley_ce_top_frequency_vs_bound_bridges']:.4f} x the bound bridges'.")
        lines.append(f"The isometric limit assumes F_L = 1; at the Exp 1b operating point the CE sits at "
                     f"{1e3 * res['operating_point']['huxley']['l_ce_m']:.2f} mm (F_L = "
                     f"{res['srs_limit_at_operating_point_N_per_m']['huxley'] / srs:.4f}), so the limit there is "
                     f"{res['srs_limit_at_operating_point_N_per_m']['huxley']:.4g} N/m and Re K at {f[-1]:g} Hz is "
                     f"{res['huxley_ce_top_frequency_vs_srs_at_operating_point']:.4f} x it (the rest: attachment and "
                     f"detachment at rates of ~10^3 /s still act at {f[-1]:g} Hz).")
    for m, v in res.get("hill_ce_kb_vs_fl_slope_max_rel_dev", {}).items():
        a = res["hill_ce_re_k_top_frequency"][m]
        lines.append(f"{m}: the CE's k of F_CE = k l_CE + b v_CE (v_CE the velocity of its own implicit step) stays at "
                     f"a F_max F_L' = {res['fl_slope_stiffness_N_per_m'][m]:.4g} N/m to {100 * v:.2g} % at every "
                     f"frequency; Re K rises to {a['measured_N_per_m']:.4g} N/m at {f[-1]:g} Hz only through the "
                     f"backward-difference velocity of the time step (predicted k + b (1 - cos wh)/h = "
                     f"{a['predicted_from_backward_difference_N_per_m']:.4g} N/m at h = {1e6 * a['dt_s']:.3g} us): "
                     f"numerics, not stiffness.")
    lin = "; ".join(f"{m}: " + ", ".join(f"{fr} Hz {max(x.values()):.1e}" for fr, x in d.items())
                    for m, d in res["linearity_rel_change"].items())
    lines.append(f"Linearity: relative change of K at {summary['parameters']['config']['sine']['linearity_factor']:g}x "
                 f"the amplitude -- {lin}; largest CE excursion "
                 + ", ".join(f"{m} {1e6 * v:.3g} um" for m, v in res["ce_excursion_max_m"].items()) + ".")
    return "\n".join(lines)
