"""Experiment 1b (short-range stiffness): the tables of its scenario file (``SCHEMA``), the published
keys it must give, and the typed, frozen view of a validated config (:class:`Exp1bConfig`, :func:`of`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

from ..hill_controls import SCHEMA as HILL_CONTROLS, HillControls
from ..base import (EXCITATION_SCHEMA, INITIAL_SCHEMA, MUSCLE_SCHEMA, OUTPUT_SCHEMA, RAMP_ENTRY, SIM_SCHEMA, Excitation,
                    Initial, Muscle, Output, Ramp, Simulation)
from ..config import ArrayOfTables, Key, Table, typed


SCHEMA: dict[str, Any] = {
    "simulation": SIM_SCHEMA,
    "muscle": MUSCLE_SCHEMA,
    "initial": INITIAL_SCHEMA,
    "excitation": EXCITATION_SCHEMA,
    "ramps": ArrayOfTables(RAMP_ENTRY, min_len=1),
    "small_stretch": Table({
        "t_start": Key("float", "s", lo=0.0, doc="onset of the small stretch"),
        "length": Key("float", "m", lo=0.0, lo_open=True, doc="length change of every small stretch"),
        "velocities": Key("floats", "m/s", lo=0.0, lo_open=True, min_len=2),
        "tail": Key("float", "s", lo=0.0, doc="simulated time after the slowest stretch ends"),
    }),
    "analysis": Table({
        "n_segments": Key("int", "-", lo=1),
        "edge_frames": Key("int", "-", lo=0, doc="samples left out at the start and end of the movement"),
        "example_velocity": Key("float", "m/s", lo=0.0, lo_open=True, doc="run shown in panel A"),
        "srs_experimental_ms": Key("floats", "ms", lo=0.0, min_len=2,
                                   doc="[low, high] experimental SRS duration the thesis compares with"),
    }),
    "output": OUTPUT_SCHEMA,
    "hill_controls": HILL_CONTROLS,
}


THESIS_KEYS = ("peak_stiffness_huxley", "peak_stiffness_hill_expanded", "stiffness_ratio", "peak_damping_huxley",
               "peak_damping_hill_expanded", "damping_ratio", "srs_segments", "srs_duration_ms")


CLAIM_KEYS = ("huxley_peak_stiffness_higher", "hill_expanded_peak_delayed", "hill_simple_negative_stiffness",
              "hill_simple_negative_damping", "huxley_first_segment_damping_higher", "huxley_damping_drops",
              "srs_is_stiffness", "srs_duration_consistent")


# ---- the typed view -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class SmallStretch:
    """``[small_stretch]``: onset (s), length change (m), velocities (m/s) and the simulated tail (s)."""

    t_start: float
    length: float
    velocities: tuple[float, ...]
    tail: float


@dataclass(frozen=True)
class Analysis:
    """``[analysis]``: the segments of the fit, the run shown in panel A (m/s), the experimental SRS
    duration (ms)."""

    n_segments: int
    edge_frames: int
    example_velocity: float
    srs_experimental_ms: tuple[float, ...]


@dataclass(frozen=True)
class Exp1bConfig:
    """A validated ``scenarios/exp1b.toml`` (its ``[quick]`` table and ``--set`` values applied), typed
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
    ramps: tuple[Ramp, ...]
    small_stretch: SmallStretch
    analysis: Analysis
    output: Output
    hill_controls: HillControls | None = None
    seed: int = 0


def of(cfg: Mapping[str, Any]) -> Exp1bConfig:
    """The typed view of ``cfg`` (a config of :func:`musclesim.experiments.registry.load`; its keys'
    ranges are the schema's, and it has no rule between keys)."""
    return typed(Exp1bConfig, cfg)
