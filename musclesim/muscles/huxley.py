"""The Huxley cross-bridge muscle-tendon model (Vardy et al.'s state-space form): init, evaluate
and step kernels, the CE-length correction; the transport of the distribution is in
:mod:`.huxley_transport`. State layout: :mod:`.layout`.
"""

from __future__ import annotations

import math

from .activation import activation_decays, activation_step, activation_step_with
from .elements import force_length, mtc_outputs, mtc_write, parallel_element_inline, series_element_inline
from .huxley_transport import own_tables, rebase_splits, region_rate, transport
from .jit import kernel
from .memops import move, zero
from .layout import (NEWTON_MAX, P_C, P_C2, P_DX, P_F1, P_FMAX, P_H, P_LAM, P_LOPT, P_LT, P_NB, P_RIGID, P_SE_SLACK,
                     S_ACT, S_ADT, S_DT, S_EACT, S_EDEACT, S_GDT, S_HI, S_IF, S_IH, S_LCE, S_LO, S_N, S_N0,
                     S_PDFL, S_PFL, S_PKPE, S_PL, S_SPLIT, S_VCE, S_X, S_X0)


@kernel(inline="always")
def _huxley_roll(p, s):
    """Keep bin 0's centre within half a bin of the window edge by shifting whole bins.

    Only the active range moves (every bin outside it is zero), so a shift costs O(active bins)."""
    nb = int(p[P_NB])
    dx = p[P_DX]
    ref = -2.0 * p[P_H] + 0.5 * dx
    k = int(math.floor((s[S_X0] - ref) / dx + 0.5))
    if k == 0:
        return
    lo = int(s[S_LO])
    hi = int(s[S_HI])
    if hi <= lo:
        lo = 0
        hi = 0
    # the bins are s[S_N:S_N + nb]; a block move (memops: memmove, not an element loop) of the active range
    if k > 0:  # grid moved right: bins past the right edge leave, empty bins enter at the left
        new_lo = lo + k if lo + k < nb else nb
        new_hi = hi + k if hi + k < nb else nb
        move(s, S_N + new_lo, S_N + new_lo - k, new_hi - new_lo)  # bin i <- bin i - k
        zero(s, S_N + lo, (new_lo if new_lo < hi else hi) - lo)
    else:
        m = -k
        new_lo = lo - m if lo - m > 0 else 0
        new_hi = hi - m if hi - m > 0 else 0
        move(s, S_N + new_lo, S_N + new_lo + m, new_hi - new_lo)  # bin i <- bin i + m
        z = new_hi if new_hi > lo else lo
        zero(s, S_N + z, hi - z)
    s[S_X0] -= k * dx
    for j in range(2):
        kb = int(s[S_SPLIT + 4 * j])
        if kb >= 0:
            kb += k
            s[S_SPLIT + 4 * j] = kb if 0 <= kb < nb else -1
    s[S_LO] = new_lo
    s[S_HI] = new_hi


@kernel
def _huxley_sums(p, s):
    """X, N0, I_H and the active range of a state without split cells (initialisation)."""
    nb = int(p[P_NB])
    dx = p[P_DX]
    x0 = s[S_X0]
    X = 0.0
    N0 = 0.0
    i_h = 0.0
    lo = nb
    hi = 0
    for i in range(nb):
        x = x0 + i * dx
        n = s[S_N + i]
        if n != 0.0:
            al, be, _ss = region_rate(p, x)
            X += x * n
            N0 += n
            i_h -= (al * x + be * (x * x + dx * dx / 12.0)) * n  # exact over the cell
            if i < lo:
                lo = i
            hi = i + 1
    s[S_X] = X * dx
    s[S_N0] = N0 * dx
    s[S_IH] = i_h * dx
    s[S_LO] = lo if lo < hi else 0
    s[S_HI] = hi


@kernel
def outputs(p, a, l_ce, v_ce, X, N0, l_mtc, out):
    """The outputs of a Huxley CE with bound-population moments ``X = int x n dx`` and
    ``N0 = int n dx`` (shared by ``huxley`` and ``huxley_thesis``): F_CE = a F_L C2 X, the
    short-range stiffness a F_L C2 N0 / lambda, and the tendon force at ``l_mtc``."""
    fl, _dfl = force_length(p, l_ce)
    A = a * fl * p[P_C2]
    mtc_outputs(p, a, l_ce, v_ce, A * X, A * N0 / p[P_LAM], l_mtc, out)


@kernel
def outputs_at(p, a, l_ce, v_ce, X, N0, fl, fpe, fse, out):
    """:func:`outputs` given F_L, F_PE at ``l_ce`` and F_SE at ``l_mtc - l_ce`` (the corrector's last
    residual evaluation has them at the step's final length: same numbers, not recomputed)."""
    A = a * fl * p[P_C2]
    mtc_write(p, a, l_ce, v_ce, A * X, A * N0 / p[P_LAM], fpe, fse, out)


@kernel
def huxley_evaluate(p, s, l_mtc, out):
    outputs(p, s[S_ACT], s[S_LCE], s[S_VCE], s[S_X], s[S_N0], l_mtc, out)


@kernel(inline="always")
def _huxley_residual(p, a, l, l_mtc, X, N0, xi_per_m):
    """Equilibrium residual after shifting the CE by (l - l_ref); X, N0 at the reference. Also
    returns ``ev`` = (F_L, F_SE, F_PE, dF_L/dl, dF_PE/dl) at l."""
    fl, dfl = force_length(p, l)
    c2 = p[P_C2]
    fce = a * fl * c2 * X
    fse, kse = series_element_inline(p, l_mtc - l)
    fpe, kpe = parallel_element_inline(p, l)
    r = fse - fce - fpe
    dr = -kse - kpe - a * dfl * c2 * X - a * fl * c2 * N0 * xi_per_m
    return r, dr, (fl, fse, fpe, dfl, kpe)


@kernel
def _huxley_correct(p, a, l_pred, l_mtc, X, N0):
    """Length correction delta (m) so that F_SE = F_CE + F_PE exactly after the step.

    Shifting every bin by delta/lambda changes X by N0*delta/lambda exactly (n unchanged)."""
    return _correct(p, a, l_pred, l_mtc, X, N0)[0]


@kernel
def _correct(p, a, l_pred, l_mtc, X, N0):
    """:func:`_huxley_correct`; returns (delta, delta of the last residual evaluation, and its
    ``ev``: F_L, F_SE, F_PE, dF_L/dl, dF_PE/dl there): where the two deltas are equal the outputs
    need no new evaluation, and the next step's predictor has its F_L and parallel-element terms."""
    lam = p[P_LAM]
    tol = 1e-12 * p[P_FMAX]
    inv_lam = 1.0 / lam
    r, dr, ev = _huxley_residual(p, a, l_pred, l_mtc, X, N0, inv_lam)
    d_e = 0.0
    if abs(r) <= tol:
        return 0.0, d_e, ev  # in equilibrium (includes the degenerate case of nothing loaded)
    # plain Newton first (the residual after the predictor is small); bracketing if it fails
    d = -r / dr if dr < 0.0 else 0.0
    r_prev = abs(r)
    for _ in range(8 if dr < 0.0 else 0):
        rr, drr, ev = _huxley_residual(p, a, l_pred + d, l_mtc, X + N0 * d * inv_lam, N0, inv_lam)
        d_e = d
        if abs(rr) <= tol:
            return d, d_e, ev
        if abs(rr / drr) <= 1e-15 * abs(l_pred):  # converged to rounding of the length itself
            return d, d_e, ev
        if not (abs(rr) < r_prev) or drr >= 0.0:
            if abs(rr) <= 1e-9 * p[P_FMAX]:  # stalled at rounding level: accept
                return d, d_e, ev
            break
        r_prev = abs(rr)
        d -= rr / drr
    # bracket (the residual falls with the length wherever the tendon is taut)
    step = abs(r / dr) if dr < 0.0 else 1e-9 * p[P_LOPT]
    if step == 0.0 or not math.isfinite(step) or step > 0.1 * p[P_LOPT]:
        step = 1e-9 * p[P_LOPT]
    if r > 0.0:
        lo, hi = 0.0, step
        for _ in range(200):
            rr, _d, ev = _huxley_residual(p, a, l_pred + hi, l_mtc, X + N0 * hi * inv_lam, N0, inv_lam)
            d_e = hi
            if rr <= 0.0:
                break
            lo = hi
            hi *= 2.0
    else:
        lo, hi = -step, 0.0
        for _ in range(200):
            rr, _d, ev = _huxley_residual(p, a, l_pred + lo, l_mtc, X + N0 * lo * inv_lam, N0, inv_lam)
            d_e = lo
            if rr >= 0.0:
                break
            hi = lo
            lo *= 2.0
    d = min(max(-r / dr, lo), hi) if dr < 0.0 else 0.5 * (lo + hi)
    for _ in range(NEWTON_MAX):
        rr, drr, ev = _huxley_residual(p, a, l_pred + d, l_mtc, X + N0 * d * inv_lam, N0, inv_lam)
        d_e = d
        if abs(rr) <= tol or (drr != 0.0 and abs(rr / drr) <= 1e-15 * abs(l_pred)):
            return d, d_e, ev
        if rr > 0.0:
            lo = d
        else:
            hi = d
        if hi - lo <= 1e-16 * (abs(l_pred) + 1.0):
            return d, d_e, ev
        dn = d - rr / drr if drr != 0.0 else 0.5 * (lo + hi)
        if not (lo < dn < hi):
            dn = 0.5 * (lo + hi)
        d = dn
    return d, d_e, ev


@kernel
def huxley_init(p, s, l_mtc, a):
    nb = int(p[P_NB])
    dx = p[P_DX]
    h = p[P_H]
    s[S_ACT] = a
    s[S_VCE] = 0.0
    s[S_X0] = -2.0 * h + 0.5 * dx
    c = p[P_C]
    for i in range(nb):
        x = s[S_X0] + i * dx
        s[S_N + i] = c if 0.0 <= x <= h else 0.0
    _huxley_sums(p, s)
    s[S_IF] = p[P_F1] * h * h / 3.0
    s[S_DT] = 0.0
    s[S_ADT] = 0.0
    s[S_GDT] = 0.0
    s[S_PL] = math.nan
    for j in range(2):  # the aligned grid has cell edges at x = 0 and x = h: no split cells
        s[S_SPLIT + 4 * j] = -1.0
        s[S_SPLIT + 4 * j + 1] = 0.0
        s[S_SPLIT + 4 * j + 2] = 0.0
        s[S_SPLIT + 4 * j + 3] = 0.0
    if p[P_RIGID] != 0.0:
        s[S_LCE] = l_mtc - p[P_LT]
        return
    # isometric equilibrium: F_SE(l_mtc - l) = a F_L(l) C2 X + F_PE(l); start at the slack tendon
    l_hi = l_mtc - p[P_SE_SLACK]
    d = _huxley_correct(p, a, l_hi, l_mtc, s[S_X], 0.0)
    s[S_LCE] = l_hi + d


@kernel(inline="always")
def predictor_velocity(p, kse, kpe, fl, dfl, v_mtc, adot, a0, c2, lam, X, dX, N):
    """CE velocity from d/dt (F_SE - F_CE - F_PE) = 0 at the start of a step (seed notes' derivation
    of [T] eq. 2.26), for any cross-bridge state summarised by ``X`` (first moment), ``dX`` (its rate
    from binding and detachment) and ``N`` (bound mass, the stiffness term): the one predictor of
    ``huxley``, ``huxley_thesis`` and ``huxley_dm``. Falls back to ``v_mtc`` when the system's
    stiffness vanishes."""
    num = kse * v_mtc - adot * fl * c2 * X - a0 * fl * c2 * dX
    den = kse + kpe + a0 * fl * c2 * N / lam + a0 * dfl * c2 * X
    return num / den if den > 1e-12 * p[P_FMAX] / p[P_LOPT] else v_mtc


@kernel(inline="always")
def _predict(p, s, l_mtc_next, v_mtc, a0, a1, dt):
    """:func:`predictor_velocity` at the start of a step of ``dt`` from state ``s`` (activation ``a0``
    to ``a1``, compliant tendon), with the last step's F_L and F_PE terms where it ended at this CE
    length (the same numbers as computing them again)."""
    l0 = s[S_LCE]
    if s[S_PL] == l0:  # the last step's final residual evaluation was at l0: its F_L, F_PE terms
        fl, dfl, kpe = s[S_PFL], s[S_PDFL], s[S_PKPE]
    else:
        fl, dfl = force_length(p, l0)
        _fpe, kpe = parallel_element_inline(p, l0)
    _fse, kse = series_element_inline(p, l_mtc_next - v_mtc * dt - l0)
    return predictor_velocity(p, kse, kpe, fl, dfl, v_mtc, (a1 - a0) / dt, a0, p[P_C2], p[P_LAM], s[S_X],
                              s[S_IF] + s[S_IH], s[S_N0])


@kernel(inline="always")
def _huxley_activation(p, s, u, u_is_act, dt):
    """The activation at the end of a step of ``dt`` (``u`` itself where ``u_is_act``), with the
    activation's decays over dt cached in the state (the same numbers as ``activation_step``)."""
    if u_is_act:
        return u
    if s[S_ADT] != dt:
        s[S_EACT], s[S_EDEACT] = activation_decays(p, dt)
        s[S_ADT] = dt
    return activation_step_with(s[S_ACT], u, s[S_EACT], s[S_EDEACT])


@kernel
def huxley_step(p, s, l_mtc_next, v_mtc, u, u_is_act, dt, out):
    key, tab = own_tables(p, s)
    huxley_step_with(p, s, key, tab, l_mtc_next, v_mtc, u, u_is_act, dt, out)


@kernel
def huxley_step_with(p, s, key, tab, l_mtc_next, v_mtc, u, u_is_act, dt, out):
    """:func:`huxley_step` with the transport's power tables ``key``, ``tab`` given
    (:func:`.huxley_transport.transport`; the engine plugin shares them between muscles): the same
    numbers."""
    a1 = _huxley_activation(p, s, u, u_is_act, dt)
    # ---- predictor: CE velocity from d/dt (F_SE - F_CE - F_PE) = 0 at the start of the step
    v = v_mtc if p[P_RIGID] != 0.0 else _predict(p, s, l_mtc_next, v_mtc, s[S_ACT], a1, dt)
    _huxley_advance(p, s, key, tab, l_mtc_next, a1, v, dt, out)


@kernel
def huxley_speed(p, s, l_mtc_next, v_mtc, u, dt):
    """The CE velocity (m/s) that :func:`huxley_step` predicts at the start of a step of ``dt`` to MTC
    length ``l_mtc_next`` under excitation ``u`` (its :func:`_predict`; the state is not changed).
    The engine plugin's ``substeps = auto`` sizes its sub-steps by it (``musclesim.sim.plugin_step``)
    and, where it takes one sub-step, hands it to :func:`huxley_step_at` instead of predicting again."""
    if p[P_RIGID] != 0.0:
        return v_mtc
    a0 = s[S_ACT]
    # the step's cached decays where they are for this dt (one sub-step); else computed, the cache
    # left to the sub-steps' own dt
    a1 = activation_step_with(a0, u, s[S_EACT], s[S_EDEACT]) if s[S_ADT] == dt else activation_step(p, a0, u, dt)
    return _predict(p, s, l_mtc_next, v_mtc, a0, a1, dt)


@kernel
def huxley_step_at(p, s, key, tab, l_mtc_next, u, dt, v, out):
    """:func:`huxley_step_with` (excitation ``u``) given its predicted CE velocity ``v``, which
    :func:`huxley_speed` returned for the same state and arguments: the same numbers."""
    _huxley_advance(p, s, key, tab, l_mtc_next, _huxley_activation(p, s, u, False, dt), v, dt, out)


@kernel
def _huxley_advance(p, s, key, tab, l_mtc_next, a1, v, dt, out):
    """The step of :func:`huxley_step` after its predictor: activation ``a1`` at the end, CE velocity
    ``v`` over the step."""
    h = p[P_H]
    lam = p[P_LAM]
    l0 = s[S_LCE]
    rigid = p[P_RIGID] != 0.0
    delta = v * dt / lam  # cross-bridge displacement over the step

    # ---- transport and exact reaction over the step (active bins only)
    # the piece bookkeeping at the breakpoints assumes |delta| < h/2; a faster step is split into
    # equal sub-steps (exact as well: the velocity is constant over the step)
    m_sub = int(math.ceil(abs(delta) / (0.45 * h))) if abs(delta) > 0.45 * h else 1
    for _ in range(m_sub):
        X, N0 = transport(p, s, key, tab, delta / m_sub, dt / m_sub)
        if m_sub > 1:
            _huxley_roll(p, s)
    l_pred = l0 + v * dt
    s[S_ACT] = a1

    # ---- corrector: restore F_SE = F_CE + F_PE exactly by a rigid shift of the population
    reuse = False
    fl_e = fse_e = fpe_e = 0.0
    s[S_PL] = math.nan
    if rigid:
        l_new = l_mtc_next - p[P_LT]
        xi = (l_new - l_pred) / lam
    else:
        d, d_e, ev = _correct(p, a1, l_pred, l_mtc_next, X, N0)
        fl_e, fse_e, fpe_e, dfl_e, kpe_e = ev
        reuse = d == d_e  # the last residual was evaluated at the final length
        l_new = l_pred + d
        xi = d / lam
        if reuse:  # the next step's predictor starts from l_new
            s[S_PL], s[S_PFL], s[S_PDFL], s[S_PKPE] = l_new, fl_e, dfl_e, kpe_e
    X += N0 * xi
    s[S_X0] += xi
    if xi != 0.0:
        rebase_splits(p, s)
    s[S_X] = X
    s[S_N0] = N0
    s[S_LCE] = l_new
    s[S_VCE] = (l_new - l0) / dt
    _huxley_roll(p, s)
    if reuse:
        outputs_at(p, s[S_ACT], s[S_LCE], s[S_VCE], s[S_X], s[S_N0], fl_e, fpe_e, fse_e, out)
    else:
        huxley_evaluate(p, s, l_mtc_next, out)
