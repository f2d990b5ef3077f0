"""exp1b_dynamic (dynamic stiffness K(jw)): the tables of its scenario file (``SCHEMA``) and the
published keys it must give."""

from __future__ import annotations

from typing import Any

from ..config import Key, Table


SCHEMA: dict[str, Any] = {
    "operating_point": Table({
        "scenario": Key("str", choices=("exp1b",), doc="scenario whose history up to small_stretch.t_start "
                                                      "sets the operating point"),
    }),
    "sine": Table({
        "frequencies": Key("floats", "Hz", lo=0.0, lo_open=True, min_len=1),
        "amplitude": Key("float", "m", lo=0.0, lo_open=True, doc="MTC length amplitude"),
        "samples_per_period": Key("int", "-", lo=8),
        "settle_s": Key("float", "s", lo=0.0),
        "settle_cycles": Key("int", "-", lo=0),
        "measure_cycles": Key("int", "-", lo=1),
        "max_velocity": Key("float", "m/s", lo=0.0, lo_open=True,
                            doc="the amplitude at f is min(amplitude, max_velocity / (2 pi f))"),
        "linearity_factor": Key("float", "-", lo=1.0, lo_open=True),
    }),
    "fast_ramp": Table({
        "length": Key("float", "m", lo=0.0, lo_open=True),
        "durations_ms": Key("floats", "ms", lo=0.0, lo_open=True, min_len=1),
        "samples": Key("int", "-", lo=2),
    }),
}


THESIS_KEYS: tuple[str, ...] = ()


CLAIM_KEYS: tuple[str, ...] = ()
