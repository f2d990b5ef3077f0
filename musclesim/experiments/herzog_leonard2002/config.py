"""herzog_leonard2002 (cat soleus force enhancement): the tables of its scenario file (``SCHEMA``) and
the published keys it must give."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

from ..base import N_BINS, N_BINS_THESIS
from ..config import Key, Table, typed


SCHEMA: dict[str, Any] = {
    "trials": Table({
        "speeds_mm_per_s": Key("floats", "mm/s", lo=0.0, lo_open=True, min_len=1,
                               doc="stretch speeds (files) to run: 3, 9, 27"),
        "exclude": Key("strs", required=False, doc="trial ids left out (reason in the scenario file)"),
    }),
    "timing": Table({
        "smooth_s": Key("float", "s", lo=0.0, lo_open=True, hi=1.0, doc="moving average of the force before its slope"),
        "onset_fraction": Key("float", "-", lo=0.0, lo_open=True, hi=1.0, hi_open=True,
                              doc="onset: where the slope last exceeded this fraction of its extreme"),
    }),
    "length": Table({
        "cutoff_Hz": Key("float", "Hz", lo=0.1, hi=49.0, doc="zero-phase 4th-order Butterworth low-pass of the length"),
    }),
    "windows": Table({
        "before_off_s": Key("floats", "s", min_len=2, doc="[from, to] relative to deactivation: the active force"),
        "after_off_s": Key("floats", "s", min_len=2, doc="[from, to] relative to deactivation: the passive force"),
    }),
    "simulation": Table({
        "dt": Key("float", "s", lo=0.0, lo_open=True, hi=0.005),
        "n_bins": N_BINS,
        "n_bins_thesis": N_BINS_THESIS,
    }),
    "criteria": Table({
        "rms_max_N": Key("float", "N", lo=0.0, doc="RMS force error of every trial at most this"),
        "isometric_rel_tol": Key("float", "-", lo=0.0),
        "enhancement_fraction": Key("float", "-", lo=0.0,
                                    doc="an enhancement 'is there' when it is at least this fraction of the measured"),
    }),
}


THESIS_KEYS: tuple[str, ...] = ()


CLAIM_KEYS: tuple[str, ...] = ("rms_error", "isometric_force", "rfe_9mm", "rfe_grows_with_stretch", "pfe_9mm")


# ---- the typed view -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class Trials:
    """``[trials]``: the stretch speeds (mm/s) whose files run, the trial ids left out."""

    speeds_mm_per_s: tuple[float, ...]
    exclude: tuple[str, ...] = ()


@dataclass(frozen=True)
class Timing:
    """``[timing]``: how the stimulation's onset and end are read from the measured force."""

    smooth_s: float
    onset_fraction: float


@dataclass(frozen=True)
class Length:
    """``[length]``: the low-pass of the measured length (Hz)."""

    cutoff_Hz: float


@dataclass(frozen=True)
class Windows:
    """``[windows]``: ``[from, to]`` (s) relative to deactivation, of the active and the passive force."""

    before_off_s: tuple[float, ...]
    after_off_s: tuple[float, ...]


@dataclass(frozen=True)
class Simulation:
    """``[simulation]``: the time step (s) and the Huxley bins."""

    dt: float
    n_bins: int
    n_bins_thesis: int | None = None


@dataclass(frozen=True)
class Criteria:
    """``[criteria]``: when a claim holds."""

    rms_max_N: float
    isometric_rel_tol: float
    enhancement_fraction: float


@dataclass(frozen=True)
class HerzogLeonard2002Config:
    """A validated ``scenarios/herzog_leonard2002.toml`` (its ``[quick]`` table and ``--set`` values
    applied), typed and frozen. ``file``: where it was read; ``seed``: the run's."""

    file: str
    models: tuple[str, ...]
    quick: bool
    full: bool
    trials: Trials
    timing: Timing
    length: Length
    windows: Windows
    simulation: Simulation
    criteria: Criteria
    seed: int = 0


def of(cfg: Mapping[str, Any]) -> HerzogLeonard2002Config:
    """The typed view of ``cfg`` (a config of :func:`musclesim.experiments.registry.load`); the rules
    that need the data (trial ids, speeds with a file) are :func:`musclesim.experiments.herzog_leonard2002.protocol.trials`'."""
    return typed(HerzogLeonard2002Config, cfg)
