"""The static force of ``huxley_thesis`` is a sawtooth in length: the mechanism behind its Exp 2
"stabilisation" where the continuum bound says no model can (measured, not asserted).

With random, fixed bin positions and no drift correction ([T] 2.1.2), a quasi-static stretch moves
every bond with the filaments until it leaves its bin's support; the steady force after a small
length step therefore does not follow the continuum's F_L slope but rises with the short-range
stiffness of the attached bridges (in series with the tendon), then drops when bonds cross a bin
edge. Between drops the muscle is a stiff spring: a ball displaced by less than a tooth is held.

:func:`measure` drives one muscle of an Exp 2 arm (its MuscleSet parameters at the region's
operating point) through a staircase of ``n_steps`` MTC length steps of ``step`` (lengthening, each
held ``hold`` s at constant activation) and reads the steady MTC force at the end of each hold.
Per (bin count, seed): the fraction of steps with a force *rise* (a positive local stiffness), the
median local stiffness dF/dl over those steps (N/m), the mean tooth width (staircase length / number
of drops, m), the net slope over the whole staircase (N/m; the continuum's is the F_L slope in series
with the tendon) and the mean length of the runs of rising steps (m, and rad at the muscle's moment
arm): the offset over which the force keeps restoring, the "trapped" range.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np

__all__ = ["measure", "staircase", "describe"]


def staircase(muscle: Any, l0: float, activation: float, *, step: float, n_steps: int, hold: float,
              settle: float, dt: float) -> np.ndarray:
    """Steady MTC force (N) at ``l0 + k step`` for k = 0..n_steps (each read at the end of its hold)."""
    from musclesim.muscles import simulate

    per = int(round(hold / dt))
    n0 = int(round(settle / dt))
    n = n0 + per * n_steps + 1
    t = np.arange(n) * dt
    k = np.clip((np.arange(n) - n0) // per + 1, 0, n_steps)
    k[:n0 + 1] = 0
    l = l0 + step * k.astype(float)
    # each step is taken over one time step (a ramp of one dt), then held
    r = simulate(muscle, t, l, activation=np.full(n, float(activation)))
    idx = [n0] + [n0 + per * j for j in range(1, n_steps + 1)]
    return np.asarray(r.force, dtype=float)[idx]


def _teeth(f: np.ndarray, step: float) -> dict[str, Any]:
    df = np.diff(f)
    rise = df > 0
    runs, cur = [], 0
    for r in rise:
        if r:
            cur += 1
        elif cur:
            runs.append(cur)
            cur = 0
    if cur:
        runs.append(cur)
    mono = float(np.mean(runs)) if runs else 0.0
    drops = int(np.sum(~rise))
    return {"rise_fraction": float(np.mean(rise)),
            "median_local_stiffness_N_per_m": float(np.median(df[rise]) / step) if rise.any() else None,
            "tooth_width_m": float(step * df.size / drops) if drops else None,
            "net_slope_N_per_m": float((f[-1] - f[0]) / (step * df.size)),
            "trapped_offset_m": float(step * mono)}


def measure(model: str, overrides: Mapping[str, Mapping[str, Any]], activation: float, *, muscle_index: int = 0,
            bins: Sequence[int] = (3000, 6000, 15000), seeds: Sequence[int] = (0, 1), step: float = 2.5e-6,
            n_steps: int = 24, hold: float = 0.06, settle: float = 0.3, dt: float = 2.5e-4,
            continuum_kind: str = "huxley") -> dict[str, Any]:
    """The sawtooth of muscle ``muscle_index`` of ``model`` (``huxley_thesis`` with the per-muscle
    ``overrides`` of :func:`musclesim.experiments.exp2.region_overrides`, bins and seed replaced) at ``activation``, beside
    the same staircase of the continuum ``huxley`` (JSON-able; see the module docstring)."""
    from .stability_bound import _load

    name = None
    per_bins: dict[str, Any] = {}
    arm = None
    for nb in bins:
        rows = []
        for sd in seeds:
            ov = {k: {**v, "n_bins": int(nb), "seed": int(sd)} for k, v in overrides.items()}
            m, d, ms = _load(model, "huxley_thesis", ov)
            import mujoco

            mujoco.mj_kinematics(m, d)
            mujoco.mj_tendon(m, d)
            b = ms.muscles[muscle_index]
            name = b.name
            arm = max((abs(v) for v in b.moment_arms.values()), default=None)
            l0 = float(ms.l_mtc(d)[muscle_index])
            f = staircase(b.muscle, l0, activation, step=step, n_steps=n_steps, hold=hold, settle=settle, dt=dt)
            rows.append({"seed": int(sd), **_teeth(f, step), "force_N": f.tolist()})
        per_bins[str(nb)] = rows
    # the continuum reference (the scenario's huxley, its own bins, drift-corrected)
    cont_ov = {k: {kk: vv for kk, vv in v.items() if kk not in ("n_bins", "seed")} for k, v in overrides.items()}
    m, d, ms = _load(model, continuum_kind, cont_ov)
    import mujoco

    mujoco.mj_kinematics(m, d)
    mujoco.mj_tendon(m, d)
    b = ms.muscles[muscle_index]
    fc = staircase(b.muscle, float(ms.l_mtc(d)[muscle_index]), activation, step=step, n_steps=n_steps, hold=hold,
                   settle=settle, dt=dt)
    cont = _teeth(fc, step)
    out = {"muscle": name, "activation": float(activation), "step_m": step, "n_steps": n_steps, "hold_s": hold,
           "moment_arm_m": arm, "by_bins": per_bins, "continuum": cont}
    summ = {}
    for nb, rows in per_bins.items():
        k = [r["median_local_stiffness_N_per_m"] for r in rows if r["median_local_stiffness_N_per_m"] is not None]
        w = [r["tooth_width_m"] for r in rows if r["tooth_width_m"] is not None]
        summ[nb] = {"rise_fraction": float(np.mean([r["rise_fraction"] for r in rows])),
                    "median_local_stiffness_N_per_m": float(np.median(k)) if k else None,
                    "tooth_width_m": float(np.mean(w)) if w else None,
                    "trapped_offset_m": float(np.mean([r["trapped_offset_m"] for r in rows])),
                    "net_slope_N_per_m": float(np.mean([r["net_slope_N_per_m"] for r in rows]))}
        if arm:
            summ[nb]["trapped_offset_rad"] = summ[nb]["trapped_offset_m"] / arm
    out["summary"] = summ
    return out


def describe(st: Mapping[str, Any]) -> str:
    """The sentence the report and the cause give, from :func:`measure`'s numbers only."""
    summ, cont = st["summary"], st["continuum"]
    first = next(iter(summ))
    s0 = summ[first]
    k = s0["median_local_stiffness_N_per_m"]
    parts = [f"at its operating point ({st.get('region', '?')}, u = {st['activation']:.3g}, muscle {st['muscle']}) "
             f"huxley_thesis's steady MTC force is a sawtooth in length: with {first} random bins it rises in "
             f"{100 * s0['rise_fraction']:.0f} % of {1e6 * st['step_m']:g} um steps"
             + (f" with a local stiffness of {k / 1e3:.3g} kN/m (the short-range stiffness of the attached bridges "
                f"in series with the tendon)" if k is not None else "")
             + (f", drops every {1e6 * s0['tooth_width_m']:.3g} um on average" if s0["tooth_width_m"] else "")
             + f", and restores over runs of {1e6 * s0['trapped_offset_m']:.3g} um"
             + (f" ({1e3 * s0['trapped_offset_rad']:.3g} mrad at its moment arm)" if s0.get("trapped_offset_rad") else "")
             + f"; its net slope over {1e6 * st['step_m'] * st['n_steps']:.3g} um is {s0['net_slope_N_per_m']:+.3g} N/m "
             f"where the continuum huxley's is {cont['net_slope_N_per_m']:+.3g} N/m (it rises in "
             f"{100 * cont['rise_fraction']:.0f} % of the steps)"]
    rest = [f"{nb} bins: rises in {100 * v['rise_fraction']:.0f} %, net slope {v['net_slope_N_per_m']:+.3g} N/m"
            for nb, v in list(summ.items())[1:]]
    if rest:
        parts.append("with more bins: " + "; ".join(rest))
    n_seeds = len(next(iter(st["by_bins"].values())))
    parts.append(f"(means over {n_seeds} seed(s) of the bin positions)")
    return "; ".join(parts[:-1]) + " " + parts[-1]
