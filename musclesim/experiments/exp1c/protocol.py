"""Experiment 1c (eccentric force): the simulations of the scenario (``run``; the
:class:`~musclesim.experiments.protocol.Protocol` contract)."""

from __future__ import annotations

from typing import Any, Mapping

from ..base import RunSpec, detail_windows, grid, keep_mask, muscle_overrides, ramp_profile, steps, step_excitation
from ..protocol import Outcome, RunOptions, run_planned
from .config import Exp1cConfig, of


def _run_id(model: str, v: float) -> str:
    return f"{model}_v{1e3 * v:.0f}mm_s"


def _phases(cf: Exp1cConfig, v: float) -> list[dict[str, Any]]:
    c = cf.cycle
    dt = cf.simulation.dt
    t = c.t_start
    out = []
    for label, sign, length in (("stretch", 1.0, c.stretch_up), ("shorten", -1.0, c.stretch_up + c.shorten_below),
                                ("stretch_back", 1.0, c.shorten_below)):
        d = steps(length / v, dt) * dt
        out.append({"label": label, "t_start": t, "velocity": sign * v, "duration": d})
        t += d
    return out


def plan(cfg: Mapping[str, Any], variants: list[str]) -> list[RunSpec]:
    """The :class:`~musclesim.experiments.base.RunSpec` of every run of this scenario for ``variants`` (used by :func:`~musclesim.experiments.protocol.run_planned`)."""
    cf = of(cfg)
    sim, ini, c = cf.simulation, cf.initial, cf.cycle
    dt = sim.dt
    runs = []
    for v in c.speeds:
        ph = _phases(cf, v)
        t_end = ph[-1]["t_start"] + ph[-1]["duration"] + c.tail
        t = grid(t_end, dt)
        # the shared input builders of .base take the config's tables
        l, vel = ramp_profile(t.shape[0], dt, ini.l_mtc, ph)
        u = step_excitation(t, dt, cfg["excitation"])
        keep = keep_mask(t.shape[0], dt, cf.output.stride, detail_windows(cfg))
        for name in variants:
            over = muscle_overrides(cfg, name, l_ce_opt=ini.l_ce_opt, l_mtc0=ini.l_mtc, l_ce0=ini.l_ce0)
            runs.append(RunSpec(id=_run_id(name, v), variant=name, overrides=over, t=t, l_mtc=l, v_mtc=vel,
                                excitation=u, keep=keep, meta={"speed_m_per_s": v, "phases": ph}))
    return runs


def run(cfg: Mapping[str, Any], variants: list[str], opts: RunOptions) -> Outcome:
    """Every run of :func:`plan`, executed (:func:`musclesim.experiments.protocol.run_planned`)."""
    return run_planned(plan, cfg, variants, opts)
