"""Experiment 1a (isometric force-length, ramps): the tables of its scenario file (``SCHEMA``), the
published keys it must give, and the typed, frozen view of a validated config (:class:`Exp1aConfig`,
:func:`of`: the cross-key rules checked once, with the file's name in every error)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

from ..base import (EXCITATION_SCHEMA, INITIAL_SCHEMA, MUSCLE_SCHEMA, OUTPUT_SCHEMA, RAMP_ENTRY, SIM_SCHEMA, Excitation,
                    Initial, Muscle, Output, Ramp, Simulation)
from ..config import ArrayOfTables, Key, ScenarioError, Table, typed


REQUIRED_RAMPS = ("stretch", "small_stretch", "shorten")


SCHEMA: dict[str, Any] = {
    "simulation": SIM_SCHEMA,
    "muscle": MUSCLE_SCHEMA,
    "initial": INITIAL_SCHEMA,
    "excitation": EXCITATION_SCHEMA,
    "ramps": ArrayOfTables(RAMP_ENTRY, min_len=len(REQUIRED_RAMPS)),
    "analysis": Table({
        "compare_above_l_mtc": Key("float", "m", lo=0.0, lo_open=True,
                                   doc="contraction forces are compared where l_mtc is above this"),
        "positive_response": Key("float", "N", lo=0.0,
                                 doc="a force rise during the small stretch above this counts as positive"),
        "similar_force": Key("float", "N", lo=0.0, doc="stretch forces within this of Huxley's are 'similar'"),
    }),
    "output": OUTPUT_SCHEMA,
}


THESIS_KEYS = ("l_ce0_mm",)


CLAIM_KEYS = ("small_stretch_in_negative_flank", "only_huxley_without_fv", "hill_fv_positive",
              "huxley_higher_contraction_force", "stretch_forces_similar", "hill_expanded_lce_higher")


# ---- the typed view -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class Analysis:
    """``[analysis]``: where contraction forces are compared (m) and the force thresholds (N)."""

    compare_above_l_mtc: float
    positive_response: float
    similar_force: float


@dataclass(frozen=True)
class Exp1aConfig:
    """A validated ``scenarios/exp1a.toml`` (its ``[quick]`` table and ``--set`` values applied), typed
    and frozen. ``file``: where it was read; ``seed``: the run's."""

    file: str
    models: tuple[str, ...]
    quick: bool
    full: bool
    simulation: Simulation
    muscle: Muscle
    initial: Initial
    excitation: Excitation
    ramps: tuple[Ramp, ...]
    analysis: Analysis
    output: Output
    seed: int = 0


def ramp(c: Exp1aConfig, label: str) -> Ramp:
    """The ``[[ramps]]`` entry ``label`` (a :class:`ScenarioError` naming the file where there is none)."""
    for r in c.ramps:
        if r.label == label:
            return r
    raise ScenarioError(f"{c.file}: key 'ramps' needs an entry with label = {label!r} "
                        f"(has {', '.join(r.label for r in c.ramps)})")


def of(cfg: Mapping[str, Any]) -> Exp1aConfig:
    """The typed view of ``cfg`` (a config of :func:`musclesim.experiments.registry.load`), its
    cross-key rules checked (a ramp of each :data:`REQUIRED_RAMPS` label): a
    :class:`~musclesim.experiments.config.ScenarioError` naming the file."""
    c = typed(Exp1aConfig, cfg)
    for label in REQUIRED_RAMPS:
        ramp(c, label)
    return c
