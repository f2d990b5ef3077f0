"""The Hill-type model (Hill_expanded; Hill_simple is its rigid-tendon, no-PE configuration):
force-velocity hyperbolae (Winters & Stark 1985 / Stroeve 1998), the CE-length solve, and the
init / evaluate / step kernels. ``hill_srs`` is the same model with the short-range stiffness
element of :mod:`.srs` in parallel with the CE: it shares the solve and the kernels here.
"""

from __future__ import annotations

import math

import numpy as np

from .activation import activation_step
from .elements import force_length, mtc_outputs, mtc_write, parallel_element, series_element
from .jit import kernel
from .layout import (NEWTON_MAX, P_AMIN, P_FMAX, P_LOPT, P_LT, P_RIGID, P_SE_SLACK, P_USE_FV, P_VER, P_VML, P_VSH,
                     P_VSHL, P_VVM, S_ACT, S_LCE, S_SRS_X, S_VCE)
from .srs import NO_SRS, srs_force, srs_keep, srs_of_state, srs_strain


# ================================================================================================
# Hill force-velocity (Winters & Stark 1985 / Stroeve 1998 hyperbolae)
# ================================================================================================
@kernel
def hill_vmax(p, afl):
    return p[P_VVM] * (1.0 - p[P_VER] * (1.0 - afl))


@kernel
def hill_fv(p, v, vmax):
    """F_V(v) and dF_V/dv. v > 0 lengthening. Shortening: Vsh (vmax + v)/(Vsh vmax - v);
    lengthening: (Vsh Vshl vmax + Vml v)/(Vsh Vshl vmax + v); 0 below -vmax."""
    if p[P_USE_FV] == 0.0:
        return 1.0, 0.0
    vsh = p[P_VSH]
    if v <= -vmax:
        return 0.0, 0.0
    if v <= 0.0:
        den = vsh * vmax - v
        return vsh * (vmax + v) / den, vsh * vmax * (1.0 + vsh) / (den * den)
    k = vsh * p[P_VSHL] * vmax
    den = k + v
    return (k + p[P_VML] * v) / den, k * (p[P_VML] - 1.0) / (den * den)


@kernel
def hill_fv_inverse(p, f, vmax):
    """CE velocity (m/s) at which F_V = f; exact inverse of hill_fv for 0 <= f < V_ml."""
    vsh = p[P_VSH]
    if f <= 0.0:
        return -vmax
    if f <= 1.0:
        return vsh * vmax * (f - 1.0) / (f + vsh)
    vml = p[P_VML]
    if f >= vml:
        return math.inf
    return vsh * p[P_VSHL] * vmax * (f - 1.0) / (vml - f)


@kernel
def _hill_afl(p, a, l_ce):
    fl, dfl = force_length(p, l_ce)
    afl = a * fl
    if afl < p[P_AMIN]:
        return p[P_AMIN], 0.0
    return afl, a * dfl


@kernel(inline="always")
def _hill_fv_dvmax(p, v, vmax):
    """dF_V/dvmax (s/m) at CE velocity v, exact: shortening -Vsh (1 + Vsh) v / (Vsh vmax - v)^2,
    lengthening Vsh Vshl (1 - Vml) v / (Vsh Vshl vmax + v)^2; 0 at and below -vmax, and without F_V."""
    if p[P_USE_FV] == 0.0 or v <= -vmax:
        return 0.0
    vsh = p[P_VSH]
    if v <= 0.0:
        den = vsh * vmax - v
        return -vsh * (1.0 + vsh) * v / (den * den)
    den = vsh * p[P_VSHL] * vmax + v
    return vsh * p[P_VSHL] * (1.0 - p[P_VML]) * v / (den * den)


@kernel(inline="always")
def _hill_ce_newton(p, a, l_ce, v):
    """:func:`_hill_ce` for the CE-length solve's residual: the same force and dF/dv, with dF/dl from
    the exact dF_V/dvmax (:func:`_hill_fv_dvmax`, one F_V evaluation fewer). The solve's Jacobian only
    steers the Newton iterates; the reported stiffness stays :func:`_hill_ce`'s. Also returns
    (a F_L, its derivative, vmax, F_V), from which :func:`hill_step` writes the outputs at the root."""
    afl, dafl = _hill_afl(p, a, l_ce)
    vmax = hill_vmax(p, afl)
    fv, dfv = hill_fv(p, v, vmax)
    fmax = p[P_FMAX]
    dvmax = p[P_VVM] * p[P_VER] * dafl
    return (fmax * afl * fv, fmax * (dafl * fv + afl * _hill_fv_dvmax(p, v, vmax) * dvmax),
            fmax * afl * dfv, (afl, dafl, vmax, fv))


@kernel
def _hill_ce(p, a, l_ce, v):
    """CE force (N), dF/dl (N/m), dF/dv (N s/m) of the Hill CE."""
    afl, dafl = _hill_afl(p, a, l_ce)
    vmax = hill_vmax(p, afl)
    fv, dfv = hill_fv(p, v, vmax)
    fmax = p[P_FMAX]
    return fmax * afl * fv, _hill_ce_stiffness(p, afl, dafl, vmax, fv, v), fmax * afl * dfv


@kernel(inline="always")
def _hill_ce_stiffness(p, afl, dafl, vmax, fv, v):
    """dF_CE/dl (N/m), the reported stiffness, from a F_L (``afl``), its derivative, vmax and F_V at
    CE velocity ``v``: vmax depends on a F_L too, so dF/dl includes dF_V/dvmax dvmax/dl, with the
    partial dF_V/dvmax taken numerically (smooth away from v = -vmax)."""
    dvmax = p[P_VVM] * p[P_VER] * dafl
    dfv_dvmax = 0.0
    if p[P_USE_FV] != 0.0 and v > -vmax:
        hstep = 1e-7 * vmax + 1e-12
        fv2, _ = hill_fv(p, v, vmax + hstep)
        dfv_dvmax = (fv2 - fv) / hstep
    return p[P_FMAX] * (dafl * fv + afl * dfv_dvmax * dvmax)


# ================================================================================================
# Scalar root finding: safeguarded Newton on a bracket
# ================================================================================================
@kernel(inline="always")  # inlined into the solve: measured 9 % less per Hill_expanded muscle-step
def _hill_residual(p, a, l, l_mtc, l_old, dt, quasi_static, x_old, keep):
    """F_SE - F_PE - F_CE at CE length l and its derivative; with the SRS element (``keep`` >= 0,
    strain ``x_old`` at ``l_old``) F_CE includes F_SRS. Also returns ``ev`` = (F_SE, F_PE, a F_L,
    its derivative, vmax, F_V) at l (the CE's terms at the velocity (l - l_old)/dt)."""
    if quasi_static:
        v = 0.0
    else:
        v = (l - l_old) / dt
    fse, kse = series_element(p, l_mtc - l)
    fpe, kpe = parallel_element(p, l)
    fce, dfl, dfv, ce = _hill_ce_newton(p, a, l, v)
    r = fse - fpe - fce
    dr = -kse - kpe - dfl
    if not quasi_static:
        dr -= dfv / dt
    if keep >= 0.0:
        _r, x, dx = srs_strain(p, l, l_old, x_old, keep)
        fs, ks = srs_force(p, a, l, x, dx)
        r -= fs
        dr -= ks
    return r, dr, (fse, fpe, ce[0], ce[1], ce[2], ce[3])


@kernel
def _hill_solve(p, a, l_mtc, l_old, l_guess, dt, quasi_static, x_old, keep, step_tol):
    """CE length solving F_SE(l_mtc - l) = F_CE(l, (l - l_old)/dt) + F_PE(l) (backward Euler).
    Newton stops at a residual <= 1e-12 F_max or, with ``step_tol`` > 0 (m), takes a Newton step no
    longer than ``step_tol`` and stops without evaluating the residual again (its error is of the
    order of the step squared: quadratic convergence); 0 for the thesis's step."""
    return _hill_root(p, a, l_mtc, l_old, l_guess, dt, quasi_static, x_old, keep, step_tol)[0]


@kernel
def _hill_root(p, a, l_mtc, l_old, l_guess, dt, quasi_static, x_old, keep, step_tol):
    """:func:`_hill_solve`; returns (root, ``at``, ``ev``): ``at`` is True where the last residual
    evaluation was at the root itself, and ``ev`` is that evaluation's (F_SE, F_PE, a F_L, its
    derivative, vmax, F_V) (:func:`_hill_residual`), so that the outputs need no new evaluation."""
    tol = 1e-12 * p[P_FMAX]
    # plain Newton from the guess first; bracketing below if it does not converge monotonically
    x = l_guess
    r, dr, ev = _hill_residual(p, a, x, l_mtc, l_old, dt, quasi_static, x_old, keep)
    for _ in range(8):
        if abs(r) <= tol:
            return x, True, ev
        if dr >= 0.0:
            break
        if abs(r) <= -dr * step_tol:  # the Newton step is below step_tol: take it and stop
            return x - r / dr, False, ev
        if abs(r / dr) <= 1e-15 * abs(x):  # converged to rounding of the length itself
            return x, True, ev
        xn = x - r / dr
        rn, drn, evn = _hill_residual(p, a, xn, l_mtc, l_old, dt, quasi_static, x_old, keep)
        if not abs(rn) < abs(r):
            if abs(r) <= 1e-9 * p[P_FMAX]:  # stalled at rounding level: accept
                return x, True, ev
            break
        x, r, dr, ev = xn, rn, drn, evn
    r0, dr0, ev = _hill_residual(p, a, l_old, l_mtc, l_old, dt, quasi_static, x_old, keep)
    if r0 == 0.0:
        return l_old, True, ev
    step = 1e-7 * p[P_LOPT]
    lo = l_old
    hi = l_old
    rlo = r0
    rhi = r0
    if r0 > 0.0:  # root at longer CE
        for _ in range(200):
            hi = l_old + step
            rhi, _d, ev = _hill_residual(p, a, hi, l_mtc, l_old, dt, quasi_static, x_old, keep)
            if rhi <= 0.0:
                break
            lo = hi
            rlo = rhi
            step *= 2.0
    else:
        for _ in range(200):
            lo = l_old - step
            rlo, _d, ev = _hill_residual(p, a, lo, l_mtc, l_old, dt, quasi_static, x_old, keep)
            if rlo >= 0.0:
                break
            hi = lo
            rhi = rlo
            step *= 2.0
    if rlo == 0.0:
        return lo, False, ev
    if rhi == 0.0:
        return hi, False, ev
    x = 0.5 * (lo + hi)
    for _ in range(NEWTON_MAX):
        r, dr, ev = _hill_residual(p, a, x, l_mtc, l_old, dt, quasi_static, x_old, keep)
        if abs(r) <= tol or (dr != 0.0 and abs(r / dr) <= 1e-15 * abs(x)):
            return x, True, ev
        if r > 0.0:
            lo = x
        else:
            hi = x
        if hi - lo <= 1e-15 * (abs(x) + 1e-30):
            return x, True, ev
        xn = x - r / dr if dr != 0.0 else 0.5 * (lo + hi)
        if not (lo < xn < hi):
            xn = 0.5 * (lo + hi)
        x = xn
    return x, False, ev


# ================================================================================================
# Hill model (Hill_expanded; Hill_simple is the rigid-tendon, no-PE configuration)
# ================================================================================================
@kernel
def hill_evaluate(p, s, l_mtc, out):
    a = s[S_ACT]
    l_ce = s[S_LCE]
    v = s[S_VCE]
    fce, dfl, _dfv = _hill_ce(p, a, l_ce, v)
    mtc_outputs(p, a, l_ce, v, fce, dfl, l_mtc, out)


@kernel
def hill_init(p, s, l_mtc, a):
    s[S_ACT] = a
    s[S_VCE] = 0.0
    if p[P_RIGID] != 0.0:
        s[S_LCE] = l_mtc - p[P_LT]
        return
    s[S_LCE] = _hill_init_length(p, a, l_mtc)


@kernel
def _hill_init_length(p, a, l_mtc):
    l_start = l_mtc - p[P_SE_SLACK]
    return _hill_solve(p, a, l_mtc, l_start, l_start, 1.0, True, 0.0, NO_SRS, 0.0)


@kernel(inline="always")
def _hill_advance(p, s, l_mtc_next, v_mtc, u, u_is_act, dt, keep):
    """Activation and CE length (and velocity) over dt; ``keep`` as in :func:`_hill_residual`.
    Returns :func:`_hill_root`'s ``at`` and ``ev`` for the new CE length (``at`` False: rigid)."""
    a0 = s[S_ACT]
    a = u if u_is_act else activation_step(p, a0, u, dt)
    s[S_ACT] = a
    if p[P_RIGID] != 0.0:
        s[S_LCE] = l_mtc_next - p[P_LT]
        s[S_VCE] = v_mtc
        return False, (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    l_old = s[S_LCE]
    quasi = p[P_USE_FV] == 0.0
    x_old = s[S_SRS_X] if keep >= 0.0 else 0.0
    l_new, at, ev = _hill_root(p, a, l_mtc_next, l_old, l_old + s[S_VCE] * dt, dt, quasi, x_old, keep, 0.0)
    s[S_LCE] = l_new
    s[S_VCE] = (l_new - l_old) / dt
    return at, ev


@kernel
def hill_step(p, s, l_mtc_next, v_mtc, u, u_is_act, dt, out):
    at, ev = _hill_advance(p, s, l_mtc_next, v_mtc, u, u_is_act, dt, NO_SRS)
    if not at:
        hill_evaluate(p, s, l_mtc_next, out)
        return
    # the solve's last residual was at the new CE length (velocity (l_new - l_old)/dt, activation a):
    # hill_evaluate's numbers from its terms, without evaluating the elements again
    fse, fpe, afl, dafl, vmax, fv = ev
    a = s[S_ACT]
    v = s[S_VCE]
    mtc_write(p, a, s[S_LCE], v, p[P_FMAX] * afl * fv, _hill_ce_stiffness(p, afl, dafl, vmax, fv, v), fpe, fse,
              out)


# ================================================================================================
# hill_srs: the Hill model plus the short-range stiffness element of .srs (state s[S_SRS_X])
# ================================================================================================
@kernel
def hill_srs_evaluate(p, s, l_mtc, out):
    a = s[S_ACT]
    l_ce = s[S_LCE]
    fce, dfl, _dfv = _hill_ce(p, a, l_ce, s[S_VCE])
    fs, ks = srs_of_state(p, s, a)
    mtc_outputs(p, a, l_ce, s[S_VCE], fce + fs, dfl + ks, l_mtc, out)


@kernel
def hill_srs_init(p, s, l_mtc, a):
    hill_init(p, s, l_mtc, a)  # isometric equilibrium: the element is unstrained (the onset)
    s[S_SRS_X] = 0.0


@kernel
def hill_srs_step(p, s, l_mtc_next, v_mtc, u, u_is_act, dt, out):
    keep = srs_keep(p, dt)
    l_old = s[S_LCE]
    _hill_advance(p, s, l_mtc_next, v_mtc, u, u_is_act, dt, keep)
    s[S_SRS_X], _x, _dx = srs_strain(p, s[S_LCE], l_old, s[S_SRS_X], keep)
    hill_srs_evaluate(p, s, l_mtc_next, out)


# ================================================================================================
# TR-BDF2: a second-order, L-stable step of the Hill CE (the engine plugin's default integrator)
# ================================================================================================
# the TR-BDF2 stage point (Bank et al. 1985; Hosea & Shampine 1996): 2 - sqrt(2)
TRBDF2_GAMMA = 0.5857864376269049
_TB_C1 = 1.0 / (TRBDF2_GAMMA * (2.0 - TRBDF2_GAMMA))
_TB_C0 = (1.0 - TRBDF2_GAMMA) ** 2 / (TRBDF2_GAMMA * (2.0 - TRBDF2_GAMMA))
_TB_H = (1.0 - TRBDF2_GAMMA) / (2.0 - TRBDF2_GAMMA)
# its local error: (-3 g^2 + 4 g - 2) / (12 (2 - g)) h^3 times the third derivative (Hosea & Shampine 1996)
_TB_ERR = (-3.0 * TRBDF2_GAMMA ** 2 + 4.0 * TRBDF2_GAMMA - 2.0) / (12.0 * (2.0 - TRBDF2_GAMMA))
# a stage's Newton iteration stops at a step below this many optimal CE lengths (``_hill_solve``); its
# error is of the order of that step squared. 1e-9 until 2026-12-25: 2.8 residual evaluations per stage
# on myoLegs against 2.1 at 1e-7, for a change of at most 1.2e-8 l_opt per step (docs/coupling.md)
TRBDF2_STEP_TOL = 1e-7


@kernel
def hill_step_trbdf2(p, s, l_mtc_prev, l_mtc_next, v_mtc, u, dt, out):
    """Advance a Hill_expanded or Hill_simple muscle over ``dt`` by TR-BDF2 (the MTC length linear
    from ``l_mtc_prev`` to ``l_mtc_next``, excitation ``u`` held; the activation exact, as in
    :func:`hill_step`). The CE length solves force equilibrium at the stage point t + gamma dt with
    the trapezoidal rule (v = 2 (l - l_n) / (gamma dt) - v_n) and at t + dt with BDF2 over the
    points t, t + gamma dt, t + dt; the stored CE velocity is BDF2's. Second order and L-stable, at
    two equilibrium solves per step where :func:`hill_step` (backward Euler, the thesis's) takes
    one: on the sub-step protocol (``bench/bench_substeps.py``) its error at a 2 ms step is below
    backward Euler's at 0.25 ms. A rigid tendon, or no force-velocity relation, has no CE dynamics:
    both integrators are the same step there.

    Returns an estimate of the step's local error in the MTC force (N): the tendon stiffness (at
    least F_max / (0.05 l_se_slack)) times the local error of l_ce, C h^3 times its third
    derivative, which the divided difference of the three CE velocities (at t, t + gamma dt,
    t + dt) gives; 0 without CE dynamics."""
    if p[P_RIGID] != 0.0 or p[P_USE_FV] == 0.0:
        hill_step(p, s, l_mtc_next, v_mtc, u, np.bool_(False), dt, out)
        return 0.0
    g = TRBDF2_GAMMA
    a0 = s[S_ACT]
    l_n = s[S_LCE]
    v_n = s[S_VCE]
    # trapezoidal stage to t + g dt: v_g = 2 (l_g - l_n)/(g dt) - v_n is backward Euler's velocity
    # from the point l_n + v_n g dt / 2 over g dt / 2
    hg = 0.5 * g * dt
    a_g = activation_step(p, a0, u, g * dt)
    l_mg = l_mtc_prev + g * (l_mtc_next - l_mtc_prev)
    tol = TRBDF2_STEP_TOL * p[P_LOPT]
    l_g = _hill_solve(p, a_g, l_mg, l_n + v_n * hg, l_n + v_n * g * dt, hg, False, 0.0, NO_SRS, tol)
    # BDF2 stage to t + dt: l - (c1 l_g - c0 l_n) = h v, h = (1 - g)/(2 - g) dt
    a1 = activation_step(p, a0, u, dt)
    base = _TB_C1 * l_g - _TB_C0 * l_n
    h = _TB_H * dt
    l_1 = _hill_solve(p, a1, l_mtc_next, base, l_g + (l_g - l_n) * ((1.0 - g) / g), h, False, 0.0, NO_SRS, tol)
    v_g = 2.0 * (l_g - l_n) / (g * dt) - v_n
    v_1 = (l_1 - base) / h
    s[S_ACT] = a1
    s[S_LCE] = l_1
    s[S_VCE] = v_1
    # the outputs as hill_evaluate writes them (mtc_outputs' elements), keeping the tendon's stiffness
    fce, stiff, _dfv = _hill_ce(p, a1, l_1, v_1)
    fpe, _kpe = parallel_element(p, l_1)
    fse, kse = series_element(p, l_mtc_next - l_1)
    mtc_write(p, a1, l_1, v_1, fce, stiff, fpe, fse, out)
    # the CE length's error as a force: the tendon's stiffness, at least that of a tendon stretched 5 %
    # at F_max (so that a slack tendon, which carries nothing now, still counts the state's error)
    k = max(kse, p[P_FMAX] / (0.05 * p[P_SE_SLACK]))
    return k * abs(2.0 * _TB_ERR * dt * ((v_1 - v_g) / (1.0 - g) - (v_g - v_n) / g))
