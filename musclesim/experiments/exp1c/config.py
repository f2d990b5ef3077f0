"""Experiment 1c (eccentric force): the tables of its scenario file (``SCHEMA``) and the published keys
it must give."""

from __future__ import annotations

from typing import Any

from ..hill_controls import SCHEMA as HILL_CONTROLS
from ..base import EXCITATION_SCHEMA, INITIAL_SCHEMA, MUSCLE_SCHEMA, OUTPUT_SCHEMA, SIM_SCHEMA
from ..config import Key, Table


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
