"""wrist (Vardy et al.: perturbations and the Huxley fit): the tables of its scenario file (``SCHEMA``),
the published keys it must give, and the typed, frozen view of a validated config
(:class:`WristConfig`, :func:`of`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

from ..config import Key, Table, typed
from ..wrist_common import SHARED_SCHEMA, Bins, Fit, ProtocolTable, Subject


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


# ---- the typed view -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class Noise:
    """``[noise]``: the default torque noise (N m) and the angle noise per torque noise (rad/(N m))."""

    torque: float
    angle_per_torque: float


@dataclass(frozen=True)
class Demo:
    """``[demo]``: the synthetic subjects and repetitions the demo fit runs on, and their noise (N m)."""

    subjects: int
    repetitions: int
    noise: float


@dataclass(frozen=True)
class WristConfig:
    """A validated ``scenarios/wrist.toml`` (its ``[quick]`` table and ``--set`` values applied), typed
    and frozen. ``file``: where it was read; ``seed``: the run's."""

    file: str
    models: tuple[str, ...]
    quick: bool
    full: bool
    protocol: ProtocolTable
    simulation: Bins
    subject: Subject
    noise: Noise
    fit: Fit
    demo: Demo
    seed: int = 0


def of(cfg: Mapping[str, Any]) -> WristConfig:
    """The typed view of ``cfg`` (a config of :func:`musclesim.experiments.registry.load`; its keys'
    ranges are the schema's, and it has no rule between keys)."""
    return typed(WristConfig, cfg)
