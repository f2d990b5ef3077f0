"""The wrist experiments' shared building blocks (``wrist`` and ``wrist_validation`` both use them;
neither experiment package imports the other): the scenario tables they share, the synthetic
recording set of a scenario, the recovery of the true parameters by a fit, and the typed, frozen
views of the shared tables (:class:`ProtocolTable`, :class:`Bins`, :class:`Subject`, :class:`Fit`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from musclesim.wrist.synth import SyntheticSpec

from .base import N_BINS
from .config import Key, Table

__all__ = ["PARAMS", "HUXLEY_PARAMS", "SHARED_SCHEMA", "ProtocolTable", "Bins", "SubjectValues", "Trend", "Subject",
           "Fit", "synthetic_spec", "recovery"]

#: the subject's parameters (the Huxley rates and the hand's)
PARAMS = ("h", "f1", "g1", "g3", "m_hand", "k_hand", "b_hand")
#: the Huxley parameters among them
HUXLEY_PARAMS = ("h", "f1", "g1", "g3")


#: the tables of the wrist scenario files that both experiments read the same way
SHARED_SCHEMA: dict[str, Any] = {
    "protocol": Table({
        "amplitude": Key("float", "rad", lo=0.0, lo_open=True, hi=1.0, doc="ramp-and-hold amplitude"),
        "velocities": Key("floats", "rad/s", lo=0.0, lo_open=True, min_len=1),
        "initial_torques": Key("floats", "N m", lo=0.0, lo_open=True, min_len=1),
        "onset": Key("float", "s", lo=0.0, lo_open=True, doc="rest before the ramp"),
        "duration": Key("float", "s", lo=0.0, lo_open=True, doc="simulated time"),
        "sample_rate": Key("float", "Hz", lo=0.0, lo_open=True, doc="of the written recordings"),
    }),
    "simulation": Table({"n_bins": N_BINS}),
    "subject": Table({
        "nominal": Table({p: Key("float", "SI", lo=0.0, lo_open=True) for p in PARAMS}),
        "spread": Table({p: Key("float", "-", lo=0.0) for p in PARAMS}),
        "trend": Table({p: Key("float", "1/(N m)", required=False) for p in HUXLEY_PARAMS}),
    }),
    "fit": Table({
        "window": Key("float", "s", lo=0.0, lo_open=True, hi=1.0),
        "savgol_window": Key("float", "s", lo=0.0),
        "savgol_order": Key("int", "-", lo=1, hi=6),
        "n_starts": Key("int", "-", lo=1),
        "probe_nfev": Key("int", "-", lo=1),
        "max_nfev": Key("int", "-", lo=1),
        "start_spread": Key("float", "-", lo=0.0),
        "bound_factor": Key("float", "-", lo=1.0, lo_open=True),
    }),
}


# ---- typed, frozen views of SHARED_SCHEMA's tables (config.typed fills them) ------------------------
@dataclass(frozen=True)
class ProtocolTable:
    """``[protocol]``: ramp amplitude (rad), velocities (rad/s), initial torques (N m), onset and
    simulated time (s), the recordings' sample rate (Hz)."""

    amplitude: float
    velocities: tuple[float, ...]
    initial_torques: tuple[float, ...]
    onset: float
    duration: float
    sample_rate: float


@dataclass(frozen=True)
class Bins:
    """``[simulation]``: the Huxley bins of the MuJoCo wrist muscle."""

    n_bins: int


@dataclass(frozen=True)
class SubjectValues:
    """One value per subject parameter (:data:`PARAMS`): the nominal subject (SI) or the spread (-)."""

    h: float
    f1: float
    g1: float
    g3: float
    m_hand: float
    k_hand: float
    b_hand: float


@dataclass(frozen=True)
class Trend:
    """``[subject.trend]``: change of a Huxley parameter with the initial torque (1/(N m)); ``None``: none."""

    h: float | None = None
    f1: float | None = None
    g1: float | None = None
    g3: float | None = None


@dataclass(frozen=True)
class Subject:
    """``[subject]``: the nominal subject, the spread over subjects and the torque trend."""

    nominal: SubjectValues
    spread: SubjectValues
    trend: Trend


@dataclass(frozen=True)
class Fit:
    """``[fit]``: the fit window (s), the Savitzky-Golay smoothing, the multi-start least squares."""

    window: float
    savgol_window: float
    savgol_order: int
    n_starts: int
    probe_nfev: int
    max_nfev: int
    start_spread: float
    bound_factor: float


def synthetic_spec(cfg: Mapping[str, Any], *, noise: float, seed: int):
    """The :class:`~musclesim.wrist.synth.SyntheticSpec` of the scenario."""
    p = cfg["protocol"]
    every = max(1, int(round(1.0 / (p["sample_rate"] * 1e-4))))
    return SyntheticSpec(velocities=tuple(p["velocities"]), initial_torques=tuple(p["initial_torques"]),
                         amplitude=p["amplitude"], onset=p["onset"], duration=p["duration"], sample_every=every,
                         nominal=dict(cfg["subject"]["nominal"]), spread=dict(cfg["subject"]["spread"]),
                         trend=dict(cfg["subject"].get("trend", {})), trend_reference=float(np.mean(p["initial_torques"])),
                         noise=float(noise), angle_per_torque=cfg["noise"]["angle_per_torque"],
                         n_bins=cfg["simulation"]["n_bins"], seed=int(seed))


def recovery(fit: Mapping[str, Any], truth: list[Mapping[str, Any]]) -> dict[str, Any]:
    """Relative errors of the condition means and of the hand parameters against the truth, and the
    coverage of the per-trial +-2 stderr intervals."""
    tr = {t["subject"]: t for t in truth}
    errs: dict[str, list[float]] = {p: [] for p in HUXLEY_PARAMS}
    hand: dict[str, list[float]] = {p: [] for p in ("m_hand", "k_hand", "b_hand")}
    cover: dict[str, list[bool]] = {p: [] for p in HUXLEY_PARAMS}
    for s, r in fit["subjects"].items():
        t = tr[s]
        for p in hand:
            hand[p].append(r["hand"][p] / t["hand"][p] - 1.0)
        for c in r["conditions"]:
            for p in HUXLEY_PARAMS:
                errs[p].append(c[p] / t["conditions"][c["condition"]][p] - 1.0)
        for x in r["trials"]:
            for p in HUXLEY_PARAMS:
                cover[p].append(abs(x[p] - t["conditions"][x["condition"]][p]) <= 2.0 * x["stderr"][p])
    return {
        "max_abs_rel_error": {p: float(np.max(np.abs(v))) for p, v in {**errs, **hand}.items()},
        "median_abs_rel_error": {p: float(np.median(np.abs(v))) for p, v in {**errs, **hand}.items()},
        "coverage_2se": {p: float(np.mean(v)) for p, v in cover.items()},
        "coverage_2se_all": float(np.mean([b for v in cover.values() for b in v])),
    }
