"""kirsch1994 (cat soleus impedance): the tables of its scenario file (``SCHEMA``) and the published
keys it must give."""

from __future__ import annotations

from typing import Any

from ..base import N_BINS, N_BINS_THESIS
from ..config import Key, Table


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
