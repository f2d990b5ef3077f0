"""Experiment 1c (eccentric force): the tables of its scenario file (``SCHEMA``), the published keys it
must give, and the typed, frozen view of a validated config (:class:`Exp1cConfig`, :func:`of`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

from ..hill_controls import SCHEMA as HILL_CONTROLS, HillControls
from ..base import (EXCITATION_SCHEMA, INITIAL_SCHEMA, MUSCLE_SCHEMA, OUTPUT_SCHEMA, SIM_SCHEMA, Excitation, Initial,
                    Muscle, Output, Simulation)
from ..config import Key, Table, typed


SCHEMA: dict[str, Any] = {
    "simulation": SIM_SCHEMA,
    "muscle": MUSCLE_SCHEMA,
    "initial": INITIAL_SCHEMA,
    "excitation": EXCITATION_SCHEMA,
    "cycle": Table({
        "t_start": Key("float", "s", lo=0.0, doc="start of the first stretch"),
        "stretch_up": Key("float", "m", lo=0.0, lo_open=True, doc="first stretch above the start length"),
        "shorten_below": Key("float", "m", lo=0.0, lo_open=True, doc="shortening below the start length"),
        "speeds": Key("floats", "m/s", lo=0.0, lo_open=True, min_len=1),
        "tail": Key("float", "s", lo=0.0),
    }),
    "analysis": Table({
        "early_fraction": Key("float", "-", lo=0.0, lo_open=True, hi=1.0,
                              doc="part of the first stretch in which the onset force peak is measured"),
        "top_fraction": Key("float", "-", lo=0.0, lo_open=True, hi=1.0,
                            doc="last part of the first stretch (the longest lengths) where the top force is taken"),
    }),
    "output": OUTPUT_SCHEMA,
    "hill_controls": HILL_CONTROLS,
}


THESIS_KEYS: tuple[str, ...] = ()


CLAIM_KEYS = ("huxley_higher_concentric_force", "huxley_excess_grows_with_speed", "hill_force_drops_with_speed",
              "huxley_eccentric_onset_peak_grows", "huxley_top_peak_higher")


# ---- the typed view -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class Cycle:
    """``[cycle]``: start (s), stretch above and shortening below the start length (m), speeds (m/s),
    the simulated tail (s)."""

    t_start: float
    stretch_up: float
    shorten_below: float
    speeds: tuple[float, ...]
    tail: float


@dataclass(frozen=True)
class Analysis:
    """``[analysis]``: the parts (-) of the first stretch where the onset peak and the top force are taken."""

    early_fraction: float
    top_fraction: float


@dataclass(frozen=True)
class Exp1cConfig:
    """A validated ``scenarios/exp1c.toml`` (its ``[quick]`` table and ``--set`` values applied), typed
    and frozen. ``file``: where it was read; ``seed``: the run's; ``hill_controls``: ``None`` where the
    file has no such table."""

    file: str
    models: tuple[str, ...]
    quick: bool
    full: bool
    simulation: Simulation
    muscle: Muscle
    initial: Initial
    excitation: Excitation
    cycle: Cycle
    analysis: Analysis
    output: Output
    hill_controls: HillControls | None = None
    seed: int = 0


def of(cfg: Mapping[str, Any]) -> Exp1cConfig:
    """The typed view of ``cfg`` (a config of :func:`musclesim.experiments.registry.load`; its keys'
    ranges are the schema's, and it has no rule between keys)."""
    return typed(Exp1cConfig, cfg)
