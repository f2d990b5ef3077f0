"""wrist (Vardy et al.: perturbations and the Huxley fit): the tables of its scenario file (``SCHEMA``)
and the published keys it must give."""

from __future__ import annotations

from typing import Any

from ..config import Key, Table
from ..wrist_common import SHARED_SCHEMA


SCHEMA: dict[str, Any] = {
    "protocol": SHARED_SCHEMA["protocol"],
    "simulation": SHARED_SCHEMA["simulation"],
    "subject": SHARED_SCHEMA["subject"],
    "noise": Table({
        "torque": Key("float", "N m", lo=0.0, doc="default --noise"),
        "angle_per_torque": Key("float", "rad/(N m)", lo=0.0),
    }),
    "fit": SHARED_SCHEMA["fit"],
    "demo": Table({
        "subjects": Key("int", "-", lo=0),
        "repetitions": Key("int", "-", lo=1),
        "noise": Key("float", "N m", lo=0.0),
    }),
}


THESIS_KEYS = ("vaf_pct",)


CLAIM_KEYS = ("vaf_above_95", "initial_torque_held")
