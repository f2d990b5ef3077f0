"""The schema of ``scenarios/myoelbow_compare.toml`` (every number of the protocol is in the TOML) and
the typed, frozen view of a validated config (:class:`MyoelbowCompareConfig`, :func:`of`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

from ..base import N_BINS
from ..config import Key, Table, typed

__all__ = ["SCHEMA", "THESIS_KEYS", "CLAIM_KEYS", "TENDONS", "MODEL", "MUJOCO", "MyoelbowCompareConfig", "of"]

#: the MyoSuite model (``myo_sim.load_spec`` name): myoElbow, 1 DoF, 6 muscles
MODEL = "myoelbow"
#: the name of the original model (MuJoCo's own muscles) in series, results and figures
MUJOCO = "mujoco"
#: tendon variants of the stretch: the converter's compliant tendon as mapped, or rigid (as MuJoCo's)
TENDONS = {"converted": None, "rigid": {"tendon": "rigid"}}

_FRACTION = {"lo": 0.0, "hi": 1.0}
SCHEMA: dict[str, Any] = {
    "muscles": Table({
        "flexors": Key("strs", min_len=1, doc="actuators driven by the flexor excitation (stretched by the stretch)"),
        "extensors": Key("strs", min_len=1, doc="actuators driven by the extensor excitation"),
    }),
    "pattern": Table({
        "duration_s": Key("float", "s", lo=0.05, hi=30.0, doc="length of the free-elbow run"),
        "start_angle_rad": Key("float", "rad", lo=0.0, hi=2.26893, doc="elbow flexion at the start (at rest)"),
        "baseline": Key("float", "-", **_FRACTION, doc="excitation of every muscle outside the pulses"),
        "flexor_level": Key("float", "-", **_FRACTION, doc="flexor excitation during its pulse"),
        "flexor_on_s": Key("float", "s", lo=0.0, hi=30.0),
        "flexor_off_s": Key("float", "s", lo=0.0, hi=30.0),
        "extensor_level": Key("float", "-", **_FRACTION, doc="extensor excitation during its pulse"),
        "extensor_on_s": Key("float", "s", lo=0.0, hi=30.0),
        "extensor_off_s": Key("float", "s", lo=0.0, hi=30.0),
    }),
    "stretch": Table({
        "angle_rad": Key("float", "rad", lo=0.0, hi=2.26893, doc="elbow flexion held before the stretch"),
        "amplitude_rad": Key("float", "rad", lo=0.0, lo_open=True, hi=0.5,
                             doc="extension of the elbow (stretches the flexors)"),
        "ramp_s": Key("float", "s", lo=0.0, lo_open=True, hi=1.0, doc="duration of the constant-speed stretch"),
        "excitation": Key("float", "-", lo=0.0, lo_open=True, hi=1.0, doc="flexor excitation, held throughout"),
        "settle_s": Key("float", "s", lo=0.0, hi=10.0, doc="isometric before the stretch"),
        "hold_s": Key("float", "s", lo=0.0, lo_open=True, hi=10.0, doc="held at the stretched angle"),
        "probe_s": Key("float", "s", lo=0.0, hi=1.0, doc="after the ramp: where the held (short-range) stiffness is read"),
        "static_s": Key("float", "s", lo=0.0, hi=10.0, doc="after the ramp: where the relaxed stiffness is read"),
        "timestep_s": Key("float", "s", lo=1e-5, hi=0.002, doc="MuJoCo timestep of the stretch runs"),
        "tendons": Key("strs", choices=tuple(TENDONS), min_len=1,
                       doc="tendon variants of the converted muscles: 'converted' (compliant, mapped), 'rigid'"),
    }),
    "simulation": Table({"n_bins": N_BINS}),
    "criteria": Table({
        "angle_rms_max_rad": Key("float", "rad", lo=0.0, lo_open=True, hi=3.0,
                                 doc="RMS elbow-angle difference to MuJoCo's muscles a Hill conversion may have"),
        "srs_ratio_min": Key("float", "-", lo=1.0, hi=1000.0,
                             doc="held stiffness of Huxley over Hill_expanded's (same tendon), at least"),
        "transient_max": Key("float", "-", lo=0.0, lo_open=True, hi=1.0,
                             doc="relaxed over held stiffness of Huxley, at most"),
    }),
}
THESIS_KEYS: tuple[str, ...] = ()
CLAIM_KEYS: tuple[str, ...] = ("pattern_finite", "hill_tracks_mujoco", "huxley_srs", "srs_transient")


# ---- the typed view -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class Muscles:
    """``[muscles]``: the actuators of the flexor and of the extensor excitation."""

    flexors: tuple[str, ...]
    extensors: tuple[str, ...]


@dataclass(frozen=True)
class Pattern:
    """``[pattern]``: the free-elbow run: duration (s), start angle (rad), baseline and pulse excitations
    (-) with their on/off times (s)."""

    duration_s: float
    start_angle_rad: float
    baseline: float
    flexor_level: float
    flexor_on_s: float
    flexor_off_s: float
    extensor_level: float
    extensor_on_s: float
    extensor_off_s: float


@dataclass(frozen=True)
class Stretch:
    """``[stretch]``: the held-elbow stretch (angles in rad, times in s) and its tendon variants."""

    angle_rad: float
    amplitude_rad: float
    ramp_s: float
    excitation: float
    settle_s: float
    hold_s: float
    probe_s: float
    static_s: float
    timestep_s: float
    tendons: tuple[str, ...]


@dataclass(frozen=True)
class Simulation:
    """``[simulation]``: Huxley's bins."""

    n_bins: int


@dataclass(frozen=True)
class Criteria:
    """``[criteria]``: the checks' thresholds (rad, -)."""

    angle_rms_max_rad: float
    srs_ratio_min: float
    transient_max: float


@dataclass(frozen=True)
class MyoelbowCompareConfig:
    """A validated ``scenarios/myoelbow_compare.toml`` (its ``[quick]`` table and ``--set`` values
    applied), typed and frozen. ``file``: where it was read; ``seed``: the run's."""

    file: str
    models: tuple[str, ...]
    quick: bool
    full: bool
    muscles: Muscles
    pattern: Pattern
    stretch: Stretch
    simulation: Simulation
    criteria: Criteria
    seed: int = 0


def of(cfg: Mapping[str, Any]) -> MyoelbowCompareConfig:
    """The typed view of ``cfg`` (a config of :func:`musclesim.experiments.registry.load`; its keys'
    ranges are the schema's, and it has no rule between keys)."""
    return typed(MyoelbowCompareConfig, cfg)
