"""exp1b_dynamic (dynamic stiffness K(jw)): the simulations of the scenario (``run``; the
:class:`~musclesim.experiments.protocol.Protocol` contract)."""

from __future__ import annotations

import math
import time
from typing import Any, Mapping

import numpy as np

from ..base import grid, ramp_profile, step_excitation
from ..config import ScenarioError
from ..protocol import Outcome, RunOptions, run_recorded
from ..overrides import DRAW
from ..variants import VARIANTS
from .config import of


LEVELS = ("ce", "mtc")


# ---- configuration -----------------------------------------------------------------------------
def _history(cfg: Mapping[str, Any], opts: RunOptions) -> dict[str, Any]:
    """The operating point's scenario config (same --quick as this one), read by ``opts.load`` (the
    registry's loader, handed down by the runner: this package imports no other experiment)."""
    if opts.load is None:
        raise ValueError("exp1b_dynamic needs RunOptions.load (musclesim.experiments.registry.load) to read "
                         "its operating point's scenario")
    c = of(cfg)
    name = c.operating_point.scenario  # the schema allows exp1b only
    op = opts.load(name, quick=c.quick)
    if cfg.get("muscle_spec"):  # --set spec.*.PARAM: the muscles are built from the operating point's config
        op["muscle_spec"] = cfg["muscle_spec"]
    if cfg.get(DRAW):  # --ensemble: the same for a variant's draw
        op[DRAW] = cfg[DRAW]
    return op


def task_args(cfg: Mapping[str, Any], op: Mapping[str, Any], variant: str, part: str) -> dict[str, Any]:
    """Arguments of :func:`task` (plain, picklable, JSON-able): one model, ``part`` = ``sine`` or ``ramp``."""
    from ..base import muscle_overrides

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
        op = _history(cfg, opts)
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
               "operating_point_scenario": of(cfg).operating_point.scenario}
    return Outcome(runs=[], series={}, muscles=muscles, context=context, record=record)
