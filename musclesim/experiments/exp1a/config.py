"""Experiment 1a (isometric force-length, ramps): the tables of its scenario file (``SCHEMA``) and the
published keys it must give."""

from __future__ import annotations

from typing import Any

from ..base import EXCITATION_SCHEMA, INITIAL_SCHEMA, MUSCLE_SCHEMA, OUTPUT_SCHEMA, RAMP_ENTRY, SIM_SCHEMA
from ..config import ArrayOfTables, Key, Table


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
