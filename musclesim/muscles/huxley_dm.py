"""``huxley_dm``: Zahalak's distribution-moment (DM) approximation of the Huxley model (Zahalak 1981,
Math. Biosci. 55:89-114; [T] ref. 39).

The same cross-bridge model as ``huxley`` (rate functions f, g of [T] eq. 2.17-2.18, force-length,
activation, Thelen tendon and parallel element), with the bound distribution ``n(x, t)`` replaced by
its first three moments ``Q_k = int x^k n dx`` (k = 0, 1, 2). Multiplying ``dn/dt + u dn/dx = f -
(f + g) n`` by ``x^k`` and integrating over x gives, exactly,

    dQ_k/dt = beta_k - phi_k + k u Q_{k-1},   beta_k = int x^k f dx = f1 h^(k+1)/(k+2),
                                              phi_k = int x^k (f + g) n dx

(u = v_CE / lambda, the cross-bridge velocity). ``phi_k`` needs all of ``n``; the closure takes n
Gaussian with the state's moments (mass Q0, mean Q1/Q0, variance Q2/Q0 - (Q1/Q0)^2). As f + g is
linear on each of x < 0, [0, h], x > h, ``phi_k`` is a sum of truncated Gaussian moments of
order <= 3: two ``erfc`` and two ``exp`` per evaluation (:func:`dm_derivative`).

Outputs: ``F_CE = a F_L C2 Q1`` and the short-range stiffness ``a F_L C2 Q0 / lambda`` (both from
``musclesim.muscles.huxley.outputs``, as for ``huxley``), with ``C2 = F_max / Q1_iso``: the DM's
own isometric steady state gives exactly ``a F_L F_max`` -- the rule ``huxley`` applies to its grid.
That steady state is *not* the Huxley one (n = c on [0, h]): the Gaussian has tails where g is large,
so its fixed point of ``beta = phi`` has a smaller, narrower, right-shifted population (its numbers
are in docs/models.md, section 2.6). :func:`dm_steady_state` solves for it; ``pack`` stores it.

Numerics: per step, (1) the CE velocity from the derivative of the equilibrium F_SE = F_CE + F_PE
(``huxley``'s predictor, with the moments' reaction rate), held over the step; (2) the moment ODE
over the step by the explicit midpoint rule, in sub-steps when the fastest rate of the population
(g at mean + 3 sd) times the step exceeds 0.5 (at most 1000) -- the midpoint rule is exact for the transport terms,
so only the reaction part carries an O(dt^2) error, and it keeps every fixed point; (3)
``huxley``'s corrector: a rigid shift xi of the population (Q1 += Q0 xi, Q2 += 2 Q1 xi + Q0 xi^2)
that restores the equilibrium exactly. The Gaussian lives on the whole x axis (``huxley`` truncates n
to its window [-2h, 4h]).

State (slots ``D_*`` in :mod:`.layout`): ``a, l_ce, v_ce, Q0 (m), Q1 (m^2), Q2 (m^3)``. Parameters:
the ``huxley`` slots (grid slots unused) and the isometric moments ``P_DM_Q0..2``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .activation import activation_step
from .elements import force_length, parallel_element, series_element
from .huxley import _huxley_correct, outputs, predictor_velocity
from .jit import kernel
from .layout import (D_ACT, D_LCE, D_Q0, D_Q1, D_Q2, D_VCE, P_C2, P_DM_Q0, P_DM_Q1, P_DM_Q2, P_F1, P_G1,
                     P_G2, P_G3, P_H, P_LAM, P_LT, P_RIGID, P_SE_SLACK)

__all__ = ["dm_derivative", "dm_steady_state", "dm_init", "dm_step", "dm_evaluate", "DM_VAR_FLOOR", "DM_SUB_RATE", "DM_SUB_MAX"]

_SQRT1_2 = 0.7071067811865476
_INV_SQRT_2PI = 0.3989422804014327
#: floor on the variance, in units of h^2 (the closure needs a positive width)
DM_VAR_FLOOR = 1e-12
#: a step is split into sub-steps when (fastest rate) * dt exceeds this; at most DM_SUB_MAX of them
DM_SUB_RATE = 0.5
DM_SUB_MAX = 1000


@kernel
def dm_derivative(m0, m1, m2, w, f1, g1, g2, g3):
    """d/dt of the dimensionless moments ``m_k = Q_k / h^(k+1)`` (1/s) under the Gaussian closure,
    at dimensionless cross-bridge velocity ``w = u / h`` (1/s)."""
    mean = m1 / m0
    var = m2 / m0 - mean * mean
    if var < DM_VAR_FLOOR:
        var = DM_VAR_FLOOR
    sd = math.sqrt(var)
    # standard-normal partial moments below z0 (x < 0) and above z1 (x > h)
    z0 = -mean / sd
    z1 = (1.0 - mean) / sd
    e0 = _INV_SQRT_2PI * math.exp(-0.5 * z0 * z0)
    e1 = _INV_SQRT_2PI * math.exp(-0.5 * z1 * z1)
    l0 = 0.5 * math.erfc(-z0 * _SQRT1_2)
    l1 = -e0
    l2 = l0 - z0 * e0
    l3 = -(z0 * z0 + 2.0) * e0
    u0 = 0.5 * math.erfc(z1 * _SQRT1_2)
    u1 = e1
    u2 = u0 + z1 * e1
    u3 = (z1 * z1 + 2.0) * e1
    # moments of y = mean + sd z over each region (x = h y)
    mm = mean * mean
    lo0 = l0
    lo1 = mean * l0 + sd * l1
    lo2 = mm * l0 + 2.0 * mean * sd * l1 + var * l2
    lo3 = mm * mean * l0 + 3.0 * mm * sd * l1 + 3.0 * mean * var * l2 + sd * var * l3
    up0 = u0
    up1 = mean * u0 + sd * u1
    up2 = mm * u0 + 2.0 * mean * sd * u1 + var * u2
    up3 = mm * mean * u0 + 3.0 * mm * sd * u1 + 3.0 * mean * var * u2 + sd * var * u3
    mid1 = mean - lo1 - up1
    mid2 = mm + var - lo2 - up2
    mid3 = mm * mean + 3.0 * mean * var - lo3 - up3
    # f + g = g2 (x < 0), (f1 + g1) y (0 <= y <= 1), (g1 + g3) y - g3 (y > 1)
    a = f1 + g1
    b = g1 + g3
    psi0 = g2 * lo0 + a * mid1 + b * up1 - g3 * up0
    psi1 = g2 * lo1 + a * mid2 + b * up2 - g3 * up1
    psi2 = g2 * lo2 + a * mid3 + b * up3 - g3 * up2
    return (f1 / 2.0 - m0 * psi0,
            f1 / 3.0 - m0 * psi1 + w * m0,
            f1 / 4.0 - m0 * psi2 + 2.0 * w * m1)


@kernel
def _fastest_rate(m0, m1, m2, f1, g1, g2, g3):
    """f + g at mean + 3 sd (g rises with x for x > 0), or g2 if larger (1/s)."""
    mean = m1 / m0
    var = m2 / m0 - mean * mean
    y = mean + 3.0 * math.sqrt(var if var > DM_VAR_FLOOR else DM_VAR_FLOOR)
    if y > 1.0:
        r = (g1 + g3) * y - g3
    else:
        r = (f1 + g1) * y
    return r if r > g2 else g2


@njit(cache=True)  # scratch arrays: needs numba's reference counting (.jit)
def dm_steady_state(p, w, m_start):
    """The fixed point (m0, m1, m2) of the closed moment equations at constant ``w = u / h`` (1/s):
    Newton's method with a finite-difference Jacobian from ``m_start`` (3 values); NaNs if it fails."""
    f1, g1, g2, g3 = p[P_F1], p[P_G1], p[P_G2], p[P_G3]
    m = m_start.copy()
    J = np.empty((3, 3))
    r = np.empty(3)
    for _ in range(100):
        r[0], r[1], r[2] = dm_derivative(m[0], m[1], m[2], w, f1, g1, g2, g3)
        if np.max(np.abs(r)) <= 1e-13 * f1:
            return m
        for j in range(3):
            e = 1e-7 * max(abs(m[j]), 1e-3)
            mp = m.copy()
            mp[j] += e
            rp = dm_derivative(mp[0], mp[1], mp[2], w, f1, g1, g2, g3)
            for i in range(3):
                J[i, j] = (rp[i] - r[i]) / e
        d = np.linalg.solve(J, -r)
        lim = 1.0  # damped: the mass stays positive
        while m[0] + lim * d[0] <= 0.0 and lim > 1e-6:
            lim *= 0.5
        m += lim * d
    m[:] = math.nan
    return m


@kernel
def dm_evaluate(p, s, l_mtc, out):
    """Write the outputs of state ``s`` at MTC length ``l_mtc`` into ``out`` (no step)."""
    outputs(p, s[D_ACT], s[D_LCE], s[D_VCE], s[D_Q1], s[D_Q0], l_mtc, out)


@kernel
def dm_init(p, s, l_mtc, a):
    """The DM's isometric steady state at activation a; l_CE from the equilibrium, as huxley_init."""
    s[D_ACT] = a
    s[D_VCE] = 0.0
    s[D_Q0] = p[P_DM_Q0]
    s[D_Q1] = p[P_DM_Q1]
    s[D_Q2] = p[P_DM_Q2]
    if p[P_RIGID] != 0.0:
        s[D_LCE] = l_mtc - p[P_LT]
        return
    l_hi = l_mtc - p[P_SE_SLACK]
    s[D_LCE] = l_hi + _huxley_correct(p, a, l_hi, l_mtc, s[D_Q1], 0.0)


@kernel
def dm_step(p, s, l_mtc_next, v_mtc, u, u_is_act, dt, out):
    """Advance the DM state ``s`` by ``dt`` to MTC length ``l_mtc_next`` (explicit midpoint, sub-stepped); outputs into ``out``."""
    h = p[P_H]
    lam = p[P_LAM]
    c2 = p[P_C2]
    f1, g1, g2, g3 = p[P_F1], p[P_G1], p[P_G2], p[P_G3]
    a0 = s[D_ACT]
    a1 = u if u_is_act else activation_step(p, a0, u, dt)
    l0 = s[D_LCE]
    m0 = s[D_Q0] / h
    m1 = s[D_Q1] / (h * h)
    m2 = s[D_Q2] / (h * h * h)
    r0, r1, r2 = dm_derivative(m0, m1, m2, 0.0, f1, g1, g2, g3)  # reaction rates at the start

    # ---- predictor: CE velocity from d/dt (F_SE - F_CE - F_PE) = 0 (huxley_step's, with dQ1/dt)
    if p[P_RIGID] != 0.0:
        v = v_mtc
    else:
        fl, dfl = force_length(p, l0)
        X = s[D_Q1]
        _fse, kse = series_element(p, l_mtc_next - v_mtc * dt - l0)
        _fpe, kpe = parallel_element(p, l0)
        adot = (a1 - a0) / dt
        v = predictor_velocity(p, kse, kpe, fl, dfl, v_mtc, adot, a0, c2, lam, X, h * h * r1, s[D_Q0])
    w = v / (lam * h)

    # ---- the moments over the step: explicit midpoint rule, sub-steps for fast rates
    k_dt = _fastest_rate(m0, m1, m2, f1, g1, g2, g3) * dt
    n_sub = 1 if k_dt <= DM_SUB_RATE else int(math.ceil(min(k_dt, DM_SUB_MAX * DM_SUB_RATE) / DM_SUB_RATE))
    hs = dt / n_sub
    for i in range(n_sub):
        if i > 0:
            r0, r1, r2 = dm_derivative(m0, m1, m2, 0.0, f1, g1, g2, g3)
        k0 = r0
        k1 = r1 + w * m0
        k2 = r2 + 2.0 * w * m1
        d0, d1, d2 = dm_derivative(m0 + 0.5 * hs * k0, m1 + 0.5 * hs * k1, m2 + 0.5 * hs * k2, w, f1, g1, g2, g3)
        m0 += hs * d0
        m1 += hs * d1
        m2 += hs * d2
    N0 = h * m0
    X = h * h * m1
    Q2 = h * h * h * m2
    l_pred = l0 + v * dt
    s[D_ACT] = a1

    # ---- corrector: a rigid shift xi of the population restores F_SE = F_CE + F_PE exactly
    if p[P_RIGID] != 0.0:
        l_new = l_mtc_next - p[P_LT]
        xi = (l_new - l_pred) / lam
    else:
        d = _huxley_correct(p, a1, l_pred, l_mtc_next, X, N0)
        l_new = l_pred + d
        xi = d / lam
    Q2 += (2.0 * X + N0 * xi) * xi
    X += N0 * xi
    s[D_Q0] = N0
    s[D_Q1] = X
    s[D_Q2] = Q2
    s[D_LCE] = l_new
    s[D_VCE] = (l_new - l0) / dt
    dm_evaluate(p, s, l_mtc_next, out)
