"""Experiment 1b (short-range stiffness): the simulations of the scenario (``run``; the
:class:`~musclesim.experiments.protocol.Protocol` contract)."""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from ..base import RunSpec, detail_windows, grid, keep_mask, muscle_overrides, ramp_profile, steps, step_excitation
from ..protocol import Outcome, RunOptions, run_planned
from .config import Exp1bConfig, of


def _run_id(model: str, v: float) -> str:
    return f"{model}_v{1e3 * v:.2f}mm_s".replace(".", "p")


def _stretch_steps(c: Exp1bConfig, v: float) -> int:
    return steps(c.small_stretch.length / v, c.simulation.dt)


def plan(cfg: Mapping[str, Any], variants: list[str]) -> list[RunSpec]:
    """The :class:`~musclesim.experiments.base.RunSpec` of every run of this scenario for ``variants`` (used by :func:`~musclesim.experiments.protocol.run_planned`)."""
    c = of(cfg)
    sim, ini, ss = c.simulation, c.initial, c.small_stretch
    dt = sim.dt
    v_min = min(ss.velocities)
    t_end = ss.t_start + ss.length / v_min + ss.tail
    t = grid(t_end, dt)
    # the shared input builders of .base take the config's tables
    u = step_excitation(t, dt, cfg["excitation"])
    windows = detail_windows(cfg) + [[ss.t_start - 0.01, t_end]]
    keep = keep_mask(t.shape[0], dt, c.output.stride, windows)
    runs = []
    for name in variants:
        over = muscle_overrides(cfg, name, l_ce_opt=ini.l_ce_opt, l_mtc0=ini.l_mtc, l_ce0=ini.l_ce0)
        for v in ss.velocities:
            n = _stretch_steps(c, v)
            ramps = list(cfg["ramps"]) + [{"label": "small_stretch", "t_start": ss.t_start, "velocity": v,
                                           "duration": n * dt}]
            l, vel = ramp_profile(t.shape[0], dt, ini.l_mtc, ramps)
            runs.append(RunSpec(id=_run_id(name, v), variant=name, overrides=over, t=t, l_mtc=l, v_mtc=vel,
                                excitation=u, keep=keep, srs_onset=_srs_onset(c),
                                meta={"velocity_m_per_s": v, "stretch_steps": n,
                                      "stretch_length_m": v * n * dt}))
    return runs


def _srs_onset(c: Exp1bConfig) -> float:
    """Stretch onset (s) of a hill_srs element (De Groote's fixed reference, docs/models.md "hill_srs"):
    the protocol's first stretch out of the activated isometric state (the 80 mm/s ramp), else the small
    stretch. Marking the small stretch instead would release an element held at its plateau since that
    ramp -- a force step of ~1.6 a F_L F_max the model has no physics for."""
    first = [r.t_start for r in c.ramps if r.velocity > 0]
    return float(min(first)) if first else float(c.small_stretch.t_start)


def _stretch(c: Exp1bConfig, run: Mapping[str, Any], s: Mapping[str, np.ndarray]
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Time from onset (s), l_mtc (m) and force (N) at the samples 0..n of the small stretch, and the
    velocity step (m/s) it applied."""
    dt = c.simulation.dt
    t = s["t_s"]
    t0 = round(c.small_stretch.t_start / dt) * dt
    i0 = int(np.argmin(np.abs(t - t0)))
    n = int(run["stretch_steps"])
    if abs(t[i0] - t0) > 0.5 * dt or i0 + n >= t.shape[0] or abs((t[i0 + n] - t[i0]) - n * dt) > 0.5 * dt:
        raise ValueError("the small stretch is not saved at every sample")
    sl = slice(i0, i0 + n + 1)
    # v_mtc holds the velocity over [t_i, t_i+1): the stretch's is at i0, the hold's before it at i0 - 1
    dv = float(s["v_mtc_m_per_s"][i0] - s["v_mtc_m_per_s"][i0 - 1])
    return t[sl] - t[i0], s["l_mtc_m"][sl], s["force_N"][sl], dv


def run(cfg: Mapping[str, Any], variants: list[str], opts: RunOptions) -> Outcome:
    """Every run of :func:`plan`, executed (:func:`musclesim.experiments.protocol.run_planned`)."""
    return run_planned(plan, cfg, variants, opts)
