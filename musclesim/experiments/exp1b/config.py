"""Experiment 1b (short-range stiffness): the tables of its scenario file (``SCHEMA``) and the
published keys it must give."""

from __future__ import annotations

from typing import Any

from ..hill_controls import SCHEMA as HILL_CONTROLS
from ..base import EXCITATION_SCHEMA, INITIAL_SCHEMA, MUSCLE_SCHEMA, OUTPUT_SCHEMA, RAMP_ENTRY, SIM_SCHEMA
from ..config import ArrayOfTables, Key, Table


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
