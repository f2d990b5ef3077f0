"""wrist_validation (the wrist fit on another model's data): the tables of its scenario file
(``SCHEMA``) and the published keys it must give."""

from __future__ import annotations

from typing import Any

from musclesim.wrist.fitting import SOLVERS

from ..config import MAX_BINS, Key, Table
from ..wrist_common import SHARED_SCHEMA


SCHEMA: dict[str, Any] = {
    "protocol": SHARED_SCHEMA["protocol"],
    "simulation": SHARED_SCHEMA["simulation"],
    "subject": SHARED_SCHEMA["subject"],
    "fit": SHARED_SCHEMA["fit"],
    "generator": Table({
        "kind": Key("str", choices=("huxley", "huxley_thesis"), doc="muscle kind that makes the data"),
        "n_bins": Key("int", "-", lo=60, hi=5 * MAX_BINS, doc="its bins (random positions for huxley_thesis)"),
        "seed": Key("int", "-", lo=0, doc="seed of huxley_thesis's bin positions"),
        "moment_arm_factor": Key("float", "-", lo=0.5, hi=2.0, doc="generating / fitted moment arm"),
    }),
    "sensor": Table({
        "bandwidth_hz": Key("float", "Hz", lo=0.0, lo_open=True, doc="torque sensor, 2nd-order low-pass"),
        "damping": Key("float", "-", lo=0.0, lo_open=True),
        "residual_inertia": Key("float", "kg m^2", lo=0.0, doc="handle inertia not removed"),
        "sample_rate": Key("float", "Hz", lo=100.0, hi=10000.0, doc="acquisition rate (divides 10 kHz)"),
        "torque_lsb": Key("float", "N m", lo=0.0),
        "angle_lsb": Key("float", "rad", lo=0.0),
        "noise_beta": Key("float", "-", lo=0.0, hi=3.0, doc="noise PSD ~ 1/f^beta"),
    }),
    "validation": Table({
        "subjects": Key("int", "-", lo=1),
        "noise_losses": Key("floats", "-", lo=0.0, hi=0.5, min_len=1, doc="noise variance / torque variance"),
        "paper_loss": Key("float", "-", lo=0.0, hi=0.5, doc="the level of [V]'s VAF; one of noise_losses"),
        "profile": Key("str", choices=("none", "corners", "all"), doc="conditions profiled at paper_loss"),
        "profile_points": Key("int", "-", lo=2, hi=40, doc="profile points per direction at most"),
        "solver": Key("str", choices=SOLVERS),
        "max_error": Key("float", "-", lo=0.0, lo_open=True, doc="'reliable': median |error| at most this"),
        "model_sensor": Key("bool", doc="the fit applies the sensor's (known) low-pass to its model torque"),
        "one_at_a_time": Key("bool", doc="noise-free fits with each model difference alone, corner conditions"),
    }),
}


THESIS_KEYS = ("vaf_pct",)


CLAIM_KEYS = ("vaf_above_95", "reliable_estimates")
