"""Smoothing and perturbation-onset detection for wrist recordings.

* :func:`smooth` -- Savitzky-Golay filter ([V] III: "data were smoothed using a Savitzky-Golay filter
  prior to parameter estimation"; window and order are not printed -- gap, defaults in
  :class:`musclesim.wrist.fitting.FitOptions`).
* :func:`derivative` -- fourth-order central differences, used for the handle velocity. Applied to
  the *smoothed* angle it keeps the model input consistent: the Savitzky-Golay filter is linear and
  time-invariant, so a (nearly linear) system driven by the smoothed angle and its exact derivative
  answers with the smoothed torque. The filter's own derivative (``deriv=1``) is not the derivative
  of its smoothed output and breaks that (docs/models.md, "Wrist", smoothing).
* :func:`detect_onset` -- the time the handle leaves its resting angle: the ramp part of the angle
  (between ``lo`` and ``hi`` times the detection threshold) is fitted by a straight line and
  intersected with the baseline, so an ideal ramp gives its onset exactly, independent of the
  threshold; a servo's tracking lag shows up as a later onset (about kv/kp, < 1 ms here).
"""

from __future__ import annotations

import numpy as np
from scipy.signal import savgol_filter

__all__ = ["smooth", "savgol_samples", "derivative", "detect_onset", "OnsetError"]


class OnsetError(ValueError):
    """No perturbation onset could be found in a trial."""


def savgol_samples(window_s: float, dt: float, order: int) -> int:
    """Odd window length in samples for a window of ``window_s`` seconds at step ``dt``; 0 = off."""
    if window_s <= 0:
        return 0
    n = int(round(window_s / dt))
    n += 1 - n % 2
    return max(n, order + 2 + (order % 2 == 0))


def smooth(x: np.ndarray, *, window: int, order: int, deriv: int = 0, dt: float = 1.0) -> np.ndarray:
    """Savitzky-Golay smoothing of ``x`` (shape ``(n,)``) with an odd ``window`` in samples (0: copy);
    ``deriv=1`` gives the smoothed derivative (per unit of ``dt``)."""
    x = np.asarray(x, dtype=float)
    if window <= 0:
        return x.copy() if deriv == 0 else np.gradient(x, dt)
    if window > x.shape[0]:
        raise ValueError(f"Savitzky-Golay window of {window} samples is longer than the trial ({x.shape[0]})")
    return savgol_filter(x, window, order, deriv=deriv, delta=dt, mode="interp")


def derivative(x: np.ndarray, dt: float) -> np.ndarray:
    """``dx/dt`` of uniformly sampled ``x`` (shape ``(n,)``, step ``dt``): fourth-order central
    differences ``(x[i-2] - 8 x[i-1] + 8 x[i+1] - x[i+2]) / (12 dt)`` inside, second-order one-sided
    differences (``numpy.gradient``, ``edge_order=2``) at the two samples at each end."""
    x = np.asarray(x, dtype=float)
    if x.ndim != 1 or x.shape[0] < 3:
        raise ValueError(f"derivative needs a 1-D series of at least 3 samples, got shape {x.shape}")
    v = np.gradient(x, dt, edge_order=2)
    if x.shape[0] >= 5:
        v[2:-2] = (x[:-4] - 8.0 * x[1:-3] + 8.0 * x[3:-1] - x[4:]) / (12.0 * dt)
    return v


def detect_onset(t: np.ndarray, angle: np.ndarray, *, baseline_s: float = 0.01, k_sigma: float = 6.0,
                 min_deviation: float = 2e-3, lo: float = 1.0, hi: float = 4.0) -> float:
    """Perturbation onset (s) of a ramp-and-hold angle trace.

    Args:
        t, angle: time (s) and handle angle (rad), shape ``(n,)``; the trial starts at rest.
        baseline_s: length of the resting part at the start used for the baseline and its noise.
        k_sigma, min_deviation: threshold = max(k_sigma * noise sd, min_deviation) rad.
        lo, hi: the ramp line is fitted where the deviation lies in [lo, hi] x threshold.

    Raises :class:`OnsetError` when the angle never leaves the baseline or the baseline is too short."""
    t = np.asarray(t, dtype=float)
    q = np.asarray(angle, dtype=float)
    nb = int(np.searchsorted(t, t[0] + baseline_s))
    if nb < 5:
        raise OnsetError(f"the resting baseline before the perturbation needs {baseline_s * 1e3:g} ms "
                         f"(at least 5 samples); the trial has {nb}")
    base = float(np.mean(q[:nb]))
    sd = float(np.std(q[:nb]))
    thr = max(k_sigma * sd, min_deviation)
    dev = np.abs(q - base)
    above = np.flatnonzero(dev[nb:] > thr)
    if above.size == 0:
        raise OnsetError(f"the handle angle never leaves its baseline by more than {thr:.3g} rad "
                         f"(baseline sd {sd:.3g} rad): no perturbation found")
    i1 = nb + int(above[0])
    seg = np.arange(i1, dev.shape[0])
    seg = seg[(dev[seg] >= lo * thr) & (dev[seg] <= hi * thr)]
    # keep the contiguous part right after the crossing
    if seg.size:
        brk = np.flatnonzero(np.diff(seg) > 1)
        if brk.size:
            seg = seg[:brk[0] + 1]
    if seg.size < 2:
        # too few samples on the ramp (very fast ramp / coarse sampling): previous sample + crossing
        seg = np.array([i1 - 1, i1])
    slope, icpt = np.polyfit(t[seg], dev[seg], 1)
    if slope <= 0:
        return float(t[i1 - 1])
    t_on = -icpt / slope
    # the line meets the baseline between the last resting sample and the crossing
    return float(min(max(t_on, t[0]), t[i1]))
