"""Experiment 1a (isometric force-length, ramps): the simulations of the scenario (``run``; the
:class:`~musclesim.experiments.protocol.Protocol` contract)."""

from __future__ import annotations

from typing import Any, Mapping

from ..base import RunSpec, detail_windows, grid, keep_mask, muscle_overrides, ramp_profile, step_excitation
from ..protocol import Outcome, RunOptions, run_planned
from .config import of


def plan(cfg: Mapping[str, Any], variants: list[str]) -> list[RunSpec]:
    """The :class:`~musclesim.experiments.base.RunSpec` of every run of this scenario for ``variants`` (used by :func:`~musclesim.experiments.protocol.run_planned`)."""
    c = of(cfg)  # the ramps it needs are there (REQUIRED_RAMPS)
    sim, ini = c.simulation, c.initial
    dt = sim.dt
    t = grid(sim.t_end, dt)
    # the shared input builders of .base take the config's tables
    l, v = ramp_profile(t.shape[0], dt, ini.l_mtc, cfg["ramps"])
    u = step_excitation(t, dt, cfg["excitation"])
    keep = keep_mask(t.shape[0], dt, c.output.stride, detail_windows(cfg))
    runs = []
    for name in variants:
        over = muscle_overrides(cfg, name, l_ce_opt=ini.l_ce_opt, l_mtc0=ini.l_mtc, l_ce0=ini.l_ce0)
        runs.append(RunSpec(id=name, variant=name, overrides=over, t=t, l_mtc=l, v_mtc=v, excitation=u,
                            keep=keep))
    return runs


def run(cfg: Mapping[str, Any], variants: list[str], opts: RunOptions) -> Outcome:
    """Every run of :func:`plan`, executed (:func:`musclesim.experiments.protocol.run_planned`)."""
    return run_planned(plan, cfg, variants, opts)
