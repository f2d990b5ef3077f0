"""herzog_leonard2002 (cat soleus force enhancement): the tables of its scenario file (``SCHEMA``) and
the published keys it must give."""

from __future__ import annotations

from typing import Any

from ..base import N_BINS, N_BINS_THESIS
from ..config import Key, Table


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
