"""wrist_validation (the wrist fit on another model's data): the tables of its scenario file
(``SCHEMA``), the published keys it must give, and the typed, frozen view of a validated config
(:class:`WristValidationConfig`, :func:`of`: the cross-key rules checked once, with the file's name in
every error)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

from musclesim.wrist.fitting import SOLVERS

from ..config import MAX_BINS, Key, ScenarioError, Table, typed
from ..wrist_common import SHARED_SCHEMA, Bins, Fit, ProtocolTable, Subject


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


#: s, the MuJoCo wrist model's step (models/wrist_perturbator.xml)
SIM_DT = 1e-4


# ---- the typed view -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class Generator:
    """``[generator]``: the muscle kind that makes the data, its bins and their seed, the moment-arm error."""

    kind: str
    n_bins: int
    seed: int
    moment_arm_factor: float


@dataclass(frozen=True)
class Sensor:
    """``[sensor]``: the torque sensor's low-pass (Hz, -), residual inertia (kg m^2), sample rate (Hz),
    quantisation (N m, rad) and noise colour (-)."""

    bandwidth_hz: float
    damping: float
    residual_inertia: float
    sample_rate: float
    torque_lsb: float
    angle_lsb: float
    noise_beta: float


@dataclass(frozen=True)
class Validation:
    """``[validation]``: subjects, noise levels, profiles, solver and what counts as reliable."""

    subjects: int
    noise_losses: tuple[float, ...]
    paper_loss: float
    profile: str
    profile_points: int
    solver: str
    max_error: float
    model_sensor: bool
    one_at_a_time: bool


@dataclass(frozen=True)
class WristValidationConfig:
    """A validated ``scenarios/wrist_validation.toml`` (its ``[quick]`` table and ``--set`` values
    applied), typed and frozen. ``file``: where it was read; ``seed``: the run's."""

    file: str
    models: tuple[str, ...]
    quick: bool
    full: bool
    protocol: ProtocolTable
    simulation: Bins
    subject: Subject
    fit: Fit
    generator: Generator
    sensor: Sensor
    validation: Validation
    seed: int = 0


def _check(c: WristValidationConfig) -> None:
    """The rules between keys (each key's own range is the schema's): a ``ValueError`` naming them."""
    s, v = c.sensor, c.validation
    every = SIM_DT * s.sample_rate
    k = int(round(1.0 / every))
    if abs(k * every - 1.0) > 1e-9:
        raise ValueError(f"[sensor] sample_rate = {s.sample_rate:g} Hz must divide the 10 kHz simulation rate "
                         f"(e.g. 1000, 2000, 2500, 5000)")
    if v.paper_loss not in v.noise_losses:
        raise ValueError(f"[validation] paper_loss = {v.paper_loss:g} must be one of noise_losses "
                         f"{list(v.noise_losses)}")


def of(cfg: Mapping[str, Any]) -> WristValidationConfig:
    """The typed view of ``cfg`` (a config of :func:`musclesim.experiments.registry.load`), its
    cross-key rules checked: a :class:`~musclesim.experiments.config.ScenarioError` naming the file."""
    c = typed(WristValidationConfig, cfg)
    try:
        _check(c)
    except ValueError as exc:
        raise ScenarioError(f"{c.file}: {exc}") from None
    return c
