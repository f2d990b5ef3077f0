"""exp1b_dynamic (dynamic stiffness K(jw)): the tables of its scenario file (``SCHEMA``), the
published keys it must give, and the typed, frozen view of a validated config
(:class:`Exp1bDynamicConfig`, :func:`of`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

from ..config import Key, Table, typed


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


# ---- the typed view -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class OperatingPoint:
    """``[operating_point]``: the scenario whose history up to its small stretch sets the operating point."""

    scenario: str


@dataclass(frozen=True)
class Sine:
    """``[sine]``: frequencies (Hz), MTC length amplitude (m), samples per period, settling (s, cycles),
    measured cycles, the velocity cap (m/s) and the linearity factor (-)."""

    frequencies: tuple[float, ...]
    amplitude: float
    samples_per_period: int
    settle_s: float
    settle_cycles: int
    measure_cycles: int
    max_velocity: float
    linearity_factor: float


@dataclass(frozen=True)
class FastRamp:
    """``[fast_ramp]``: stretch (m), ramp durations (ms), samples per ramp."""

    length: float
    durations_ms: tuple[float, ...]
    samples: int


@dataclass(frozen=True)
class Exp1bDynamicConfig:
    """A validated ``scenarios/exp1b_dynamic.toml`` (its ``[quick]`` table and ``--set`` values applied),
    typed and frozen. ``file``: where it was read; ``seed``: the run's."""

    file: str
    models: tuple[str, ...]
    quick: bool
    full: bool
    operating_point: OperatingPoint
    sine: Sine
    fast_ramp: FastRamp
    seed: int = 0


def of(cfg: Mapping[str, Any]) -> Exp1bDynamicConfig:
    """The typed view of ``cfg`` (a config of :func:`musclesim.experiments.registry.load`; its keys'
    ranges are the schema's, and it has no rule between keys)."""
    return typed(Exp1bDynamicConfig, cfg)
