"""Closed-form results of the Huxley (1957) model used as references by tests and benchmarks.

At a constant cross-bridge velocity ``u = v_ce / lambda`` the steady state of
``dn/dt = f(x) - (f(x) + g(x)) n`` along ``dx/dt = u`` is, piecewise (c = f1 / (f1 + g1)):

lengthening (u > 0), upstream n(x < 0) = 0::

    0 <= x <= h :  n = c (1 - exp(-(f1 + g1) x^2 / (2 h u)))
    x > h       :  n = n(h) exp(-[g1 (x^2 - h^2) / (2h) + g3 (x - h)^2 / (2h)] / u)

shortening (u < 0), upstream n(x > h) = 0, w = -u::

    0 <= x <= h :  n = c (1 - exp(-(f1 + g1) (h^2 - x^2) / (2 h w)))
    x < 0       :  n = n(0) exp(g2 x / w)

The force is ``a F_L C2 * integral(x n dx)`` with ``C2 = F_max / integral(x n_iso dx)`` and
``integral(x n_iso dx) = c h^2 / 2``. Integrals are done with scipy's adaptive quadrature on the
model's window [-2h, 4h].
"""

from __future__ import annotations

import math

import numpy as np
from scipy import integrate

from .params import HuxleyParams

__all__ = ["huxley_steady_state", "huxley_force_velocity", "huxley_isometric_stiffness"]


def huxley_steady_state(params: HuxleyParams, v_ce: float):
    """Steady-state distribution ``n(x)`` (a vectorised function) at constant CE velocity (m/s)."""
    f1, g1, g2, g3, h = params.f1, params.g1, params.g2, params.g3, params.h
    c = f1 / (f1 + g1)
    u = v_ce / params.lam

    if u == 0.0:
        return lambda x: np.where((np.asarray(x) >= 0) & (np.asarray(x) <= h), c, 0.0)

    if u > 0.0:
        nh = c * (1.0 - math.exp(-(f1 + g1) * h / (2.0 * u)))

        def n(x):
            x = np.asarray(x, dtype=float)
            with np.errstate(over="ignore"):
                mid = c * (1.0 - np.exp(-(f1 + g1) * x * x / (2.0 * h * u)))
                far = nh * np.exp(-(g1 * (x * x - h * h) / (2.0 * h) + g3 * (x - h) ** 2 / (2.0 * h)) / u)
            return np.where(x < 0, 0.0, np.where(x <= h, mid, far))
        return n

    w = -u
    n0 = c * (1.0 - math.exp(-(f1 + g1) * h / (2.0 * w)))

    def n(x):
        x = np.asarray(x, dtype=float)
        with np.errstate(over="ignore"):
            mid = c * (1.0 - np.exp(-(f1 + g1) * (h * h - x * x) / (2.0 * h * w)))
        near = n0 * np.exp(g2 * np.minimum(x, 0.0) / w)
        return np.where(x > h, 0.0, np.where(x >= 0, mid, near))
    return n


def _moments(params: HuxleyParams, v_ce: float) -> tuple[float, float]:
    n = huxley_steady_state(params, v_ce)
    h = params.h
    pts = [-2.0 * h, 0.0, h, 4.0 * h]
    X = 0.0
    N0 = 0.0
    for a, b in zip(pts[:-1], pts[1:]):
        X += integrate.quad(lambda x: x * float(n(x)), a, b, epsabs=0.0, epsrel=1e-13, limit=400)[0]
        N0 += integrate.quad(lambda x: float(n(x)), a, b, epsabs=0.0, epsrel=1e-13, limit=400)[0]
    return X, N0


def huxley_force_velocity(params: HuxleyParams, v_ce: float) -> float:
    """Steady-state CE force at constant CE velocity, relative to the isometric force (-)."""
    c = params.f1 / (params.f1 + params.g1)
    X, _ = _moments(params, v_ce)
    return X / (0.5 * c * params.h ** 2)


def huxley_isometric_stiffness(params: HuxleyParams, activation: float = 1.0) -> float:
    """Isometric short-range stiffness of the CE (N/m): a F_max int(n0) / (lambda int(x n0)) = 2 a F_max / (lambda h)."""
    return 2.0 * activation * params.f_max / (params.lam * params.h)
