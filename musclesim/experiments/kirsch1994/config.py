"""kirsch1994 (cat soleus impedance): the tables of its scenario file (``SCHEMA``), the published keys
it must give, and the typed, frozen view of a validated config (:class:`Kirsch1994Config`, :func:`of`:
the cross-key rules checked once, with the file's name in every error)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

from ..base import N_BINS, N_BINS_THESIS
from ..config import Key, ScenarioError, Table, typed


SCHEMA: dict[str, Any] = {
    "perturbation": Table({
        "amplitude_mm": Key("float", "mm", lo=0.0, lo_open=True, hi=5.0, doc="peak of the length perturbation"),
        "bandwidth_Hz": Key("float", "Hz", lo=0.0, lo_open=True, hi=500.0,
                            doc="corner of the 2nd-order Butterworth low-pass"),
        "record_s": Key("float", "s", lo=0.1, hi=60.0, doc="length of the perturbed record"),
        "settle_s": Key("float", "s", lo=0.0, hi=10.0, doc="held at the nominal force before the perturbation"),
        "lead_in_s": Key("float", "s", lo=0.0, hi=10.0,
                         doc="perturbed but not analysed: the mean force's transient to its perturbed level"),
    }),
    "operating": Table({
        "forces_N": Key("floats", "N", lo=0.0, lo_open=True, min_len=2, doc="nominal steady forces"),
    }),
    "figure3": Table({
        "amplitude_mm": Key("float", "mm", lo=0.0, lo_open=True, hi=5.0),
        "bandwidths_Hz": Key("floats", "Hz", lo=0.0, lo_open=True, hi=500.0, min_len=1,
                             doc="Fig. 3's curves: 90 and 15 Hz"),
        "force_N": Key("float", "N", lo=0.0, lo_open=True),
    }),
    "simulation": Table({
        "dt": Key("float", "s", lo=0.0, lo_open=True, hi=0.002, doc="time step = sampling interval"),
        "n_bins": N_BINS,
        "n_bins_thesis": N_BINS_THESIS,
    }),
    "identification": Table({
        "segment_s": Key("float", "s", lo=0.01, doc="Welch segment length (frequency resolution 1 / segment_s)"),
        "fit_low_Hz": Key("float", "Hz", lo=0.0, doc="spring-damper fit band: fit_low_Hz to the bandwidth"),
        "response_max_Hz": Key("float", "Hz", lo=1.0, doc="frequency response stored up to this frequency"),
    }),
    "criteria": Table({
        "r2_min": Key("float", "-", lo=0.0, hi=1.0, doc="K linear in force: R^2 of the fit at least this"),
        "slope_rel_tol": Key("float", "-", lo=0.0, doc="K/F and B/F slopes within this of Kirsch's"),
        "gain_rel_tol": Key("float", "-", lo=0.0, doc="RMS relative gain error against Fig. 3"),
        "phase_tol_deg": Key("float", "deg", lo=0.0, doc="RMS phase error against Fig. 3"),
    }),
}


THESIS_KEYS: tuple[str, ...] = ()


CLAIM_KEYS: tuple[str, ...] = ("k_linear_in_force", "k_slope", "b_slope", "phase_positive", "gain_fig3",
                               "phase_fig3")


# ---- the typed view -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class Perturbation:
    """``[perturbation]``: the band-limited length noise of the Fig. 12 conditions."""

    amplitude_mm: float
    bandwidth_Hz: float
    record_s: float
    settle_s: float
    lead_in_s: float


@dataclass(frozen=True)
class Operating:
    """``[operating]``: the nominal steady forces (N)."""

    forces_N: tuple[float, ...]


@dataclass(frozen=True)
class Figure3:
    """``[figure3]``: the Fig. 3 conditions (one force, two bandwidths)."""

    amplitude_mm: float
    bandwidths_Hz: tuple[float, ...]
    force_N: float


@dataclass(frozen=True)
class Simulation:
    """``[simulation]``: time step = sampling interval (s) and the Huxley bins."""

    dt: float
    n_bins: int
    n_bins_thesis: int | None = None


@dataclass(frozen=True)
class Identification:
    """``[identification]``: the Welch segment and the spring-damper fit band."""

    segment_s: float
    fit_low_Hz: float
    response_max_Hz: float


@dataclass(frozen=True)
class Criteria:
    """``[criteria]``: when a claim holds."""

    r2_min: float
    slope_rel_tol: float
    gain_rel_tol: float
    phase_tol_deg: float


@dataclass(frozen=True)
class Kirsch1994Config:
    """A validated ``scenarios/kirsch1994.toml`` (its ``[quick]`` table and ``--set`` values applied),
    typed and frozen. ``file``: where it was read; ``seed``: the run's."""

    file: str
    models: tuple[str, ...]
    quick: bool
    full: bool
    perturbation: Perturbation
    operating: Operating
    figure3: Figure3
    simulation: Simulation
    identification: Identification
    criteria: Criteria
    seed: int = 0


def conditions(c: Kirsch1994Config) -> list[tuple[str, float, float, float]]:
    """``(name, force N, amplitude mm, bandwidth Hz)`` of every condition: Fig. 12's, then Fig. 3's."""
    p, f3 = c.perturbation, c.figure3
    conds = [("fig12", F, p.amplitude_mm, p.bandwidth_Hz) for F in c.operating.forces_N]
    return conds + [(f"fig3_{bw:g}Hz", f3.force_N, f3.amplitude_mm, bw) for bw in f3.bandwidths_Hz]


def _check(c: Kirsch1994Config) -> None:
    """The rules between keys (each key's own range is the schema's): a ``ValueError`` naming them."""
    sim, idf, p = c.simulation, c.identification, c.perturbation
    for _, _, _, bw in conditions(c):
        if not bw < 0.5 / sim.dt:
            raise ValueError(f"bandwidth {bw:g} Hz must lie below the Nyquist frequency {0.5 / sim.dt:g} Hz of "
                             f"simulation.dt = {sim.dt:g} s")
        if idf.fit_low_Hz >= bw:
            raise ValueError(f"identification.fit_low_Hz = {idf.fit_low_Hz:g} Hz must lie below the bandwidth {bw:g} Hz")
        if (bw - idf.fit_low_Hz) * idf.segment_s < 2.0:
            raise ValueError(f"identification.segment_s = {idf.segment_s:g} s gives a {1 / idf.segment_s:g} Hz grid, "
                             f"fewer than 2 frequencies in the fit band {idf.fit_low_Hz:g}-{bw:g} Hz; lengthen it")
    if not 8 * sim.dt <= idf.segment_s <= p.record_s:
        raise ValueError(f"identification.segment_s = {idf.segment_s:g} s must lie between 8 time steps "
                         f"({8 * sim.dt:g} s) and perturbation.record_s = {p.record_s:g} s")


def of(cfg: Mapping[str, Any]) -> Kirsch1994Config:
    """The typed view of ``cfg`` (a config of :func:`musclesim.experiments.registry.load`), its
    cross-key rules checked: a :class:`~musclesim.experiments.config.ScenarioError` naming the file."""
    c = typed(Kirsch1994Config, cfg)
    try:
        _check(c)
    except ValueError as exc:
        raise ScenarioError(f"{c.file}: {exc}") from None
    return c
