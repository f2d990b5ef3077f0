"""numba kernels of the muscle models (the fast path).

Every kernel works on two flat float64 arrays: ``p`` (packed parameters, see :mod:`.packing`) and
``s`` (the state, advanced in place). Outputs go into ``out`` (length :data:`N_OUT`).

State layout (all models)::

    s[0] activation a (-)      s[1] l_ce (m)      s[2] v_ce (m/s, last step, + = lengthening)

Huxley adds::

    s[3] x0: position of bin 0's centre (m)       s[4] lo, s[5] hi: active bin index range
    s[6] X = sum x n dx   s[7] N0 = sum n dx   s[8] I_f = sum x f dx   s[9] I_H = -sum x (f+g) n dx
    s[10] dt of the cached power tables
    s[11 + 4j : 15 + 4j] for breakpoint j (x = 0, x = h): index of the cell that the breakpoint
          splits (-1: none), width of its left part (m), mean n of its left and right parts
    s[19:27] scratch
    s[27:27+N] n (mean bound fraction in each bin); s[27+N:27+3N] power tables (cache)

The Huxley grid moves rigidly with the cross-bridge velocity; bins leaving one edge of the window
re-enter at the other with n = 0 (the upstream value at both edges). Along each bin's
characteristic the rate equation dn/dt = f - (f+g) n is integrated exactly for constant velocity
over the step, splitting the step where the characteristic crosses x = 0 or x = h. See
docs/models.md for the derivation.
"""

from __future__ import annotations

import math

from numba import njit

# ---- output slots ----------------------------------------------------------------------------
OUT_FORCE, OUT_F_CE, OUT_F_PE, OUT_F_SE, OUT_L_CE, OUT_V_CE, OUT_ACT, OUT_STIFF = range(8)
N_OUT = 8
#: the one set of output names: per slot (in slot order) its name -- the attribute of
#: ``SimResult`` and of ``sim.Recording``, the key of ``Simulation.output`` -- and its series column
OUTPUTS = (("force", "force_N"), ("f_ce", "f_ce_N"), ("f_pe", "f_pe_N"), ("f_se", "f_se_N"), ("l_ce", "l_ce_m"),
           ("v_ce", "v_ce_m_per_s"), ("activation", "activation"), ("stiffness", "stiffness_N_per_m"))
OUTPUT_NAMES = tuple(name for name, _ in OUTPUTS)

# ---- packed parameter slots (shared) ----------------------------------------------------------
P_FMAX, P_LOPT, P_FLW, P_USE_FL, P_RIGID, P_LT, P_SE_EXP, P_SE_SLACK = range(8)
P_SE_SH, P_SE_XM, P_SE_FTOE, P_SE_EPS_TOE, P_SE_KLIN, P_USE_PE, P_PE_SLACK, P_PE_SH = range(8, 16)
P_PE_XM, P_TACT, P_TDEACT = range(16, 19)
N_SHARED = 20
# Huxley
P_F1, P_G1, P_G2, P_G3, P_H, P_LAM, P_NB, P_DX, P_C2, P_C = range(20, 30)
N_P_HUXLEY = 30
# Hill
P_USE_FV, P_VVM, P_VER, P_VML, P_VSH, P_VSHL, P_AMIN = range(20, 27)
N_P_HILL = 27

S_ACT, S_LCE, S_VCE = 0, 1, 2
S_X0, S_LO, S_HI, S_X, S_N0, S_IF, S_IH = 3, 4, 5, 6, 7, 8, 9
S_DT = 10
# per breakpoint j (0: x = 0, 1: x = h): the cell holding a split, the split's material offset
# from the cell's left edge (m), and the mean n left and right of the split
S_SPLIT = 11
S_OLD = 19   # scratch: copy of the 8 split slots at the start of a step
S_N = 27

KIND_HUXLEY = 0
KIND_HILL = 1

_NEWTON_MAX = 60


# ================================================================================================
# Shared elements
# ================================================================================================
@njit(cache=True)
def force_length(p, l_ce):
    """Gaussian force-length factor and its derivative (1/m)."""
    if p[P_USE_FL] == 0.0:
        return 1.0, 0.0
    w = p[P_FLW]
    d = (l_ce - p[P_LOPT]) / w
    fl = math.exp(-d * d)
    return fl, -2.0 * d / w * fl


@njit(cache=True)
def series_element(p, l_se):
    """Tendon force (N) and stiffness (N/m) at tendon length l_se."""
    slack = p[P_SE_SLACK]
    eps = (l_se - slack) / slack
    if eps <= 0.0:
        return 0.0, 0.0
    fmax = p[P_FMAX]
    k = p[P_SE_SH]
    if p[P_SE_EXP] != 0.0:
        e0 = p[P_SE_XM]
        den = math.exp(k) - 1.0
        ex = math.exp(k * eps / e0)
        return fmax * (ex - 1.0) / den, fmax * k / e0 * ex / (den * slack)
    eps_toe = p[P_SE_EPS_TOE]
    if eps <= eps_toe:
        den = math.exp(k) - 1.0
        ex = math.exp(k * eps / eps_toe)
        ftoe = p[P_SE_FTOE]
        return fmax * ftoe * (ex - 1.0) / den, fmax * ftoe * k / eps_toe * ex / (den * slack)
    klin = p[P_SE_KLIN]
    return fmax * (p[P_SE_FTOE] + klin * (eps - eps_toe)), fmax * klin / slack


@njit(cache=True)
def parallel_element(p, l_ce):
    """Passive force (N) and stiffness (N/m) at CE length l_ce (l_PE = l_CE)."""
    if p[P_USE_PE] == 0.0:
        return 0.0, 0.0
    slack = p[P_PE_SLACK]
    eps = (l_ce - slack) / slack
    if eps <= 0.0:
        return 0.0, 0.0
    k = p[P_PE_SH]
    e0 = p[P_PE_XM]
    den = math.exp(k) - 1.0
    ex = math.exp(k * eps / e0)
    return p[P_FMAX] * (ex - 1.0) / den, p[P_FMAX] * k / e0 * ex / (den * slack)


@njit(cache=True)
def activation_step(p, a, u, dt):
    """Exact update of da/dt = (u - a)/tau over dt, tau = t_act if u > a else t_deact."""
    if u < 0.0:
        u = 0.0
    elif u > 1.0:
        u = 1.0
    tau = p[P_TACT] if u > a else p[P_TDEACT]
    return u + (a - u) * math.exp(-dt / tau)


# ================================================================================================
# Hill force-velocity (Winters & Stark 1985 / Stroeve 1998 hyperbolae)
# ================================================================================================
@njit(cache=True)
def hill_vmax(p, afl):
    return p[P_VVM] * (1.0 - p[P_VER] * (1.0 - afl))


@njit(cache=True)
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


@njit(cache=True)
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


@njit(cache=True)
def _hill_afl(p, a, l_ce):
    fl, dfl = force_length(p, l_ce)
    afl = a * fl
    if afl < p[P_AMIN]:
        return p[P_AMIN], 0.0
    return afl, a * dfl


@njit(cache=True)
def _hill_ce(p, a, l_ce, v):
    """CE force (N), dF/dl (N/m), dF/dv (N s/m) of the Hill CE."""
    afl, dafl = _hill_afl(p, a, l_ce)
    vmax = hill_vmax(p, afl)
    fv, dfv = hill_fv(p, v, vmax)
    fmax = p[P_FMAX]
    # vmax depends on afl too; its effect on dF/dl is included through dvmax/dl
    dvmax = p[P_VVM] * p[P_VER] * dafl
    dfv_dvmax = 0.0
    if p[P_USE_FV] != 0.0 and v > -vmax:
        # numerical partial of F_V with respect to vmax (smooth away from v = -vmax)
        hstep = 1e-7 * vmax + 1e-12
        fv2, _ = hill_fv(p, v, vmax + hstep)
        dfv_dvmax = (fv2 - fv) / hstep
    return fmax * afl * fv, fmax * (dafl * fv + afl * dfv_dvmax * dvmax), fmax * afl * dfv


# ================================================================================================
# Scalar root finding: safeguarded Newton on a bracket
# ================================================================================================
@njit(cache=True)
def _hill_residual(p, a, l, l_mtc, l_old, dt, quasi_static):
    if quasi_static:
        v = 0.0
    else:
        v = (l - l_old) / dt
    fse, kse = series_element(p, l_mtc - l)
    fpe, kpe = parallel_element(p, l)
    fce, dfl, dfv = _hill_ce(p, a, l, v)
    r = fse - fpe - fce
    dr = -kse - kpe - dfl
    if not quasi_static:
        dr -= dfv / dt
    return r, dr


@njit(cache=True)
def _hill_solve(p, a, l_mtc, l_old, l_guess, dt, quasi_static):
    """CE length solving F_SE(l_mtc - l) = F_CE(l, (l - l_old)/dt) + F_PE(l) (backward Euler)."""
    tol = 1e-12 * p[P_FMAX]
    # plain Newton from the guess first; bracketing below if it does not converge monotonically
    x = l_guess
    r, dr = _hill_residual(p, a, x, l_mtc, l_old, dt, quasi_static)
    for _ in range(8):
        if abs(r) <= tol:
            return x
        if dr >= 0.0:
            break
        if abs(r / dr) <= 1e-15 * abs(x):  # converged to rounding of the length itself
            return x
        xn = x - r / dr
        rn, drn = _hill_residual(p, a, xn, l_mtc, l_old, dt, quasi_static)
        if not abs(rn) < abs(r):
            if abs(r) <= 1e-9 * p[P_FMAX]:  # stalled at rounding level: accept
                return x
            break
        x, r, dr = xn, rn, drn
    r0, dr0 = _hill_residual(p, a, l_old, l_mtc, l_old, dt, quasi_static)
    if r0 == 0.0:
        return l_old
    step = 1e-7 * p[P_LOPT]
    lo = l_old
    hi = l_old
    rlo = r0
    rhi = r0
    if r0 > 0.0:  # root at longer CE
        for _ in range(200):
            hi = l_old + step
            rhi, _d = _hill_residual(p, a, hi, l_mtc, l_old, dt, quasi_static)
            if rhi <= 0.0:
                break
            lo = hi
            rlo = rhi
            step *= 2.0
    else:
        for _ in range(200):
            lo = l_old - step
            rlo, _d = _hill_residual(p, a, lo, l_mtc, l_old, dt, quasi_static)
            if rlo >= 0.0:
                break
            hi = lo
            rhi = rlo
            step *= 2.0
    if rlo == 0.0:
        return lo
    if rhi == 0.0:
        return hi
    x = 0.5 * (lo + hi)
    for _ in range(_NEWTON_MAX):
        r, dr = _hill_residual(p, a, x, l_mtc, l_old, dt, quasi_static)
        if abs(r) <= tol or (dr != 0.0 and abs(r / dr) <= 1e-15 * abs(x)):
            return x
        if r > 0.0:
            lo = x
        else:
            hi = x
        if hi - lo <= 1e-15 * (abs(x) + 1e-30):
            return x
        xn = x - r / dr if dr != 0.0 else 0.5 * (lo + hi)
        if not (lo < xn < hi):
            xn = 0.5 * (lo + hi)
        x = xn
    return x


# ================================================================================================
# Hill model (Hill_expanded; Hill_simple is the rigid-tendon, no-PE configuration)
# ================================================================================================
@njit(cache=True)
def hill_evaluate(p, s, l_mtc, out):
    a = s[S_ACT]
    l_ce = s[S_LCE]
    v = s[S_VCE]
    fce, dfl, _dfv = _hill_ce(p, a, l_ce, v)
    fpe, _k = parallel_element(p, l_ce)
    if p[P_RIGID] != 0.0:
        fse = fce + fpe
    else:
        fse, _k = series_element(p, l_mtc - l_ce)
    out[OUT_FORCE] = fse
    out[OUT_F_CE] = fce
    out[OUT_F_PE] = fpe
    out[OUT_F_SE] = fse
    out[OUT_L_CE] = l_ce
    out[OUT_V_CE] = v
    out[OUT_ACT] = a
    out[OUT_STIFF] = dfl


@njit(cache=True)
def hill_init(p, s, l_mtc, a):
    s[S_ACT] = a
    s[S_VCE] = 0.0
    if p[P_RIGID] != 0.0:
        s[S_LCE] = l_mtc - p[P_LT]
        return
    s[S_LCE] = _hill_init_length(p, a, l_mtc)


@njit(cache=True)
def _hill_init_length(p, a, l_mtc):
    l_start = l_mtc - p[P_SE_SLACK]
    return _hill_solve(p, a, l_mtc, l_start, l_start, 1.0, True)


@njit(cache=True)
def hill_step(p, s, l_mtc_next, v_mtc, u, u_is_act, dt, out):
    a0 = s[S_ACT]
    a = u if u_is_act else activation_step(p, a0, u, dt)
    s[S_ACT] = a
    if p[P_RIGID] != 0.0:
        s[S_LCE] = l_mtc_next - p[P_LT]
        s[S_VCE] = v_mtc
    else:
        l_old = s[S_LCE]
        quasi = p[P_USE_FV] == 0.0
        l_new = _hill_solve(p, a, l_mtc_next, l_old, l_old + s[S_VCE] * dt, dt, quasi)
        s[S_LCE] = l_new
        s[S_VCE] = (l_new - l_old) / dt
    hill_evaluate(p, s, l_mtc_next, out)


# ================================================================================================
# Huxley model
# ================================================================================================
@njit(cache=True)
def _region_rate(p, x):
    """(alpha, beta, n_ss) with total rate f+g = alpha + beta x in the region of x."""
    h = p[P_H]
    if x < 0.0:
        return p[P_G2], 0.0, 0.0
    if x <= h:
        return 0.0, (p[P_F1] + p[P_G1]) / h, p[P_C]
    return -p[P_G3], (p[P_G1] + p[P_G3]) / h, 0.0


@njit(cache=True)
def _advance_bin(p, n, xa, delta, dt):
    """Exact solution of dn/dt = f - (f+g) n along x(t) = xa + delta t/dt, splitting at 0 and h."""
    h = p[P_H]
    if delta == 0.0:
        al, be, ss = _region_rate(p, xa)
        return ss + (n - ss) * math.exp(-dt * (al + be * xa))
    xb = xa + delta
    x = xa
    t_left = dt
    for _ in range(4):
        # next breakpoint in the direction of motion
        if delta > 0.0:
            if x < 0.0:
                bp = 0.0
            elif x < h:
                bp = h
            else:
                bp = math.inf
            x_end = xb if xb <= bp else bp
        else:
            if x > h:
                bp = h
            elif x > 0.0:
                bp = 0.0
            else:
                bp = -math.inf
            x_end = xb if xb >= bp else bp
        xm = 0.5 * (x + x_end)
        al, be, ss = _region_rate(p, xm)
        tau = (x_end - x) / delta * dt
        if tau > t_left:
            tau = t_left
        n = ss + (n - ss) * math.exp(-tau * (al + be * xm))
        t_left -= tau
        x = x_end
        if x == xb or t_left <= 0.0:
            break
    return n


@njit(cache=True)
def _huxley_roll(p, s):
    """Keep bin 0's centre within half a bin of the window edge by shifting whole bins.

    Only the active range moves (every bin outside it is zero), so a shift costs O(active bins)."""
    nb = int(p[P_NB])
    dx = p[P_DX]
    ref = -2.0 * p[P_H] + 0.5 * dx
    k = int(math.floor((s[S_X0] - ref) / dx + 0.5))
    if k == 0:
        return
    n = s[S_N:S_N + nb]
    lo = int(s[S_LO])
    hi = int(s[S_HI])
    if hi <= lo:
        lo = 0
        hi = 0
    if k > 0:  # grid moved right: bins past the right edge leave, empty bins enter at the left
        new_lo = lo + k if lo + k < nb else nb
        new_hi = hi + k if hi + k < nb else nb
        for i in range(new_hi - 1, new_lo - 1, -1):  # descending: source i - k is not yet overwritten
            n[i] = n[i - k]
        for i in range(lo, new_lo if new_lo < hi else hi):
            n[i] = 0.0
    else:
        m = -k
        new_lo = lo - m if lo - m > 0 else 0
        new_hi = hi - m if hi - m > 0 else 0
        for i in range(new_lo, new_hi):
            n[i] = n[i + m]
        for i in range(new_hi if new_hi > lo else lo, hi):
            n[i] = 0.0
    s[S_X0] -= k * dx
    for j in range(2):
        kb = int(s[S_SPLIT + 4 * j])
        if kb >= 0:
            kb += k
            s[S_SPLIT + 4 * j] = kb if 0 <= kb < nb else -1
    s[S_LO] = new_lo
    s[S_HI] = new_hi


@njit(cache=True)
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
            al, be, _ss = _region_rate(p, x)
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


@njit(cache=True)
def huxley_evaluate(p, s, l_mtc, out):
    a = s[S_ACT]
    l_ce = s[S_LCE]
    fl, _dfl = force_length(p, l_ce)
    A = a * fl * p[P_C2]
    fce = A * s[S_X]
    fpe, _k = parallel_element(p, l_ce)
    if p[P_RIGID] != 0.0:
        fse = fce + fpe
    else:
        fse, _k = series_element(p, l_mtc - l_ce)
    out[OUT_FORCE] = fse
    out[OUT_F_CE] = fce
    out[OUT_F_PE] = fpe
    out[OUT_F_SE] = fse
    out[OUT_L_CE] = l_ce
    out[OUT_V_CE] = s[S_VCE]
    out[OUT_ACT] = a
    out[OUT_STIFF] = A * s[S_N0] / p[P_LAM]


@njit(cache=True)
def _huxley_residual(p, a, l, l_mtc, X, N0, xi_per_m):
    """Equilibrium residual after shifting the CE by (l - l_ref); X, N0 at the reference."""
    fl, dfl = force_length(p, l)
    c2 = p[P_C2]
    fce = a * fl * c2 * X
    fse, kse = series_element(p, l_mtc - l)
    fpe, kpe = parallel_element(p, l)
    r = fse - fce - fpe
    dr = -kse - kpe - a * dfl * c2 * X - a * fl * c2 * N0 * xi_per_m
    return r, dr


@njit(cache=True)
def _huxley_correct(p, a, l_pred, l_mtc, X, N0):
    """Length correction delta (m) so that F_SE = F_CE + F_PE exactly after the step.

    Shifting every bin by delta/lambda changes X by N0*delta/lambda exactly (n unchanged)."""
    lam = p[P_LAM]
    tol = 1e-12 * p[P_FMAX]
    inv_lam = 1.0 / lam
    r, dr = _huxley_residual(p, a, l_pred, l_mtc, X, N0, inv_lam)
    if abs(r) <= tol:
        return 0.0  # in equilibrium (this includes the degenerate case of nothing loaded)
    # plain Newton first (the residual after the predictor is small); bracketing if it fails
    d = -r / dr if dr < 0.0 else 0.0
    r_prev = abs(r)
    for _ in range(8 if dr < 0.0 else 0):
        rr, drr = _huxley_residual(p, a, l_pred + d, l_mtc, X + N0 * d * inv_lam, N0, inv_lam)
        if abs(rr) <= tol:
            return d
        if abs(rr / drr) <= 1e-15 * abs(l_pred):  # converged to rounding of the length itself
            return d
        if not (abs(rr) < r_prev) or drr >= 0.0:
            if abs(rr) <= 1e-9 * p[P_FMAX]:  # stalled at rounding level: accept
                return d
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
            rr, _d = _huxley_residual(p, a, l_pred + hi, l_mtc, X + N0 * hi * inv_lam, N0, inv_lam)
            if rr <= 0.0:
                break
            lo = hi
            hi *= 2.0
    else:
        lo, hi = -step, 0.0
        for _ in range(200):
            rr, _d = _huxley_residual(p, a, l_pred + lo, l_mtc, X + N0 * lo * inv_lam, N0, inv_lam)
            if rr >= 0.0:
                break
            hi = lo
            lo *= 2.0
    d = min(max(-r / dr, lo), hi) if dr < 0.0 else 0.5 * (lo + hi)
    for _ in range(_NEWTON_MAX):
        rr, drr = _huxley_residual(p, a, l_pred + d, l_mtc, X + N0 * d * inv_lam, N0, inv_lam)
        if abs(rr) <= tol or (drr != 0.0 and abs(rr / drr) <= 1e-15 * abs(l_pred)):
            return d
        if rr > 0.0:
            lo = d
        else:
            hi = d
        if hi - lo <= 1e-16 * (abs(l_pred) + 1.0):
            return d
        dn = d - rr / drr if drr != 0.0 else 0.5 * (lo + hi)
        if not (lo < dn < hi):
            dn = 0.5 * (lo + hi)
        d = dn
    return d


@njit(cache=True)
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


_FM = {"reassoc", "contract", "nsz", "arcp"}


@njit(cache=True, fastmath=_FM)
def _sum_region(n, pw, i0, i1, x0, dx, delta, ss, fac0, cut):
    """Bins i0..i1-1 that stay in one region all step: n <- ss + (n - ss) fac0 pw[i - i0].

    pw[j] = q^j is the cached power table of the region (fac0 q^j = exp(-integral of the rate)).
    Returns sum(n), sum(x n), sum(x^2 n) at the end-of-step positions x = x0 + i dx + delta."""
    S0 = 0.0
    S1 = 0.0
    S2 = 0.0
    nn = n[i0:i1]
    # the position runs as a float induction variable (an int-to-float conversion per bin
    # would keep LLVM from vectorising the loop on AVX2); its rounding drift is ~1e-13 relative
    x = x0 + delta + i0 * dx
    for j in range(i1 - i0):
        v = ss + (nn[j] - ss) * (fac0 * pw[j])
        v = v if v >= cut else 0.0
        nn[j] = v
        S0 += v
        S1 += x * v
        S2 += x * x * v
        x += dx
    return S0, S1, S2


@njit(cache=True)
def _huxley_tables(p, s, dt):
    """(Re)build the power tables q^j of regions [0, h] and x > h for time step dt."""
    nb = int(p[P_NB])
    dx = p[P_DX]
    h = p[P_H]
    q1 = math.exp(-dt * (p[P_F1] + p[P_G1]) / h * dx)
    q2 = math.exp(-dt * (p[P_G1] + p[P_G3]) / h * dx)
    t1 = s[S_N + nb:S_N + 2 * nb]
    t2 = s[S_N + 2 * nb:S_N + 3 * nb]
    for j in range(nb):
        t1[j] = q1 ** j
        t2[j] = q2 ** j
    s[S_DT] = dt


@njit(cache=True)
def _special_range(x0, dx, delta, b, nb):
    """Cells [s, e) whose material touches breakpoint b during the step: the union of the
    cell's span at the start and at the end of the step contains b strictly inside."""
    dmax = delta if delta > 0.0 else 0.0
    dmin = delta if delta < 0.0 else 0.0
    i = int(math.floor((b - x0 - dmax) / dx - 0.5))
    if i < 0:
        i = 0
    while i > 0 and x0 + ((i - 1) + 0.5) * dx + dmax > b:
        i -= 1
    while i < nb and not (x0 + (i + 0.5) * dx + dmax > b):
        i += 1
    e = int(math.floor((b - x0 - dmin) / dx + 0.5))
    if e < i:
        e = i
    while e > i and x0 + ((e - 1) - 0.5) * dx + dmin >= b:
        e -= 1
    while e < nb and not (x0 + (e - 0.5) * dx + dmin >= b):
        e += 1
    return i, e


@njit(cache=True)
def _piece_sums(p, v, a, b):
    """(mass, int x n, -int x (f+g) n) of a piece [a, b) of constant n = v in one region."""
    al, be, _ss = _region_rate(p, 0.5 * (a + b))
    m = v * (b - a)
    x1 = v * (b * b - a * a) * 0.5
    ih = -v * (al * (b * b - a * a) * 0.5 + be * (b * b * b - a * a * a) / 3.0)
    return m, x1, ih


@njit(cache=True)
def _special_cell(p, s, n, k, x0, dx, delta, dt, old):
    """Advance one cell that a breakpoint splits or that crosses one during the step.

    The cell's material is cut into pieces whose points share their region history (cuts at
    x = b and x = b - delta for b in {0, h}); each piece is advanced exactly along the
    characteristic of its midpoint; the cell is then re-assembled: if a breakpoint lies inside
    it at the end of the step it keeps the mean n left and right of the breakpoint, else one
    mean. Returns the cell's (N0, X, I_H) contributions (not yet times anything)."""
    h = p[P_H]
    L = x0 + (k - 0.5) * dx
    R = L + dx
    # which breakpoint (if any) splits the cell at the start (held split) and at the end
    j0 = -1
    for j in range(2):
        if int(old[4 * j]) == k:
            j0 = j
    je = -1
    tiny = 1e-9 * dx  # a split closer than this to a cell edge is no split (rounding of edges)
    for j in range(2):
        bj = 0.0 if j == 0 else h
        if L + delta + tiny < bj < R + delta - tiny:
            je = j
    b_end = 0.0 if je == 0 else h
    # sorted cut candidates
    if delta >= 0.0:
        c0, c1, c2, c3 = -delta, 0.0, h - delta, h
    else:
        c0, c1, c2, c3 = 0.0, -delta, h, h - delta
    m_left = 0.0
    m_right = 0.0
    m_all = 0.0
    for piece in range(2 if j0 >= 0 else 1):
        if j0 >= 0:
            w_l = old[4 * j0 + 1]
            if piece == 0:
                pa, pb, v = L, L + w_l, old[4 * j0 + 2]
            else:
                pa, pb, v = L + w_l, R, old[4 * j0 + 3]
        else:
            pa, pb, v = L, R, n[k]
        if pb <= pa:
            continue
        a = pa
        for ci in range(5):
            if ci == 0:
                cut = c0
            elif ci == 1:
                cut = c1
            elif ci == 2:
                cut = c2
            elif ci == 3:
                cut = c3
            else:
                cut = pb
            if cut <= a:
                continue
            if cut > pb:
                cut = pb
            vm = _advance_bin(p, v, 0.5 * (a + cut), delta, dt)
            mass = vm * (cut - a)
            m_all += mass
            if je >= 0:
                if 0.5 * (a + cut) + delta < b_end:
                    m_left += mass
                else:
                    m_right += mass
            a = cut
            if a >= pb:
                break
    Le = L + delta
    Re = R + delta
    if je >= 0:
        w_l = b_end - Le
        nl = m_left / w_l
        nr = m_right / (Re - b_end)
        s[S_SPLIT + 4 * je] = k
        s[S_SPLIT + 4 * je + 1] = w_l
        s[S_SPLIT + 4 * je + 2] = nl
        s[S_SPLIT + 4 * je + 3] = nr
        n[k] = m_all / dx
        m1, x1, ih1 = _piece_sums(p, nl, Le, b_end)
        m2, x2, ih2 = _piece_sums(p, nr, b_end, Re)
        return m1 + m2, x1 + x2, ih1 + ih2
    v = m_all / dx
    n[k] = v
    return _piece_sums(p, v, Le, Re)


@njit(cache=True)
def _huxley_transport(p, s, delta, dt):
    """Move the grid by delta and integrate the binding/unbinding exactly over dt.

    Returns (X, N0) at the end of the step and stores I_H and the active range."""
    nb = int(p[P_NB])
    dx = p[P_DX]
    h = p[P_H]
    if abs(s[S_DT] - dt) > 1e-9 * dt:  # tables depend on dt only; tolerate rounding of t
        _huxley_tables(p, s, dt)
    n = s[S_N:S_N + nb]
    pw1 = s[S_N + nb:S_N + 2 * nb]
    pw2 = s[S_N + 2 * nb:S_N + 3 * nb]
    x0 = s[S_X0]
    # cells touching a breakpoint during the step (and cells holding a split from before)
    s0, e0 = _special_range(x0, dx, delta, 0.0, nb)
    sh, eh = _special_range(x0, dx, delta, h, nb)
    old = s[S_OLD:S_OLD + 8]  # the splits at the start of the step (scratch slots, no allocation)
    old[:] = s[S_SPLIT:S_SPLIT + 8]
    for j in range(2):
        kb = int(old[4 * j])
        if kb >= 0:
            if j == 0:
                if kb < s0:
                    s0 = kb
                if kb >= e0:
                    e0 = kb + 1
            else:
                if kb < sh:
                    sh = kb
                if kb >= eh:
                    eh = kb + 1
        s[S_SPLIT + 4 * j] = -1.0  # re-established by _special_cell where a split remains
    # active range: bins with n != 0 plus everything from the 0-breakpoint cells to the h ones
    lo = int(s[S_LO])
    if s0 < lo:
        lo = s0
    hi = int(s[S_HI])
    if eh > hi:
        hi = eh
    c = p[P_C]
    be1 = (p[P_F1] + p[P_G1]) / h
    be2 = (p[P_G1] + p[P_G3]) / h
    g2 = p[P_G2]
    g3 = p[P_G3]
    cut = 1e-16 * c
    xs = x0 + delta
    # region x < 0 for the whole step: cells [lo, s0)
    e0f = math.exp(-dt * g2)
    N_0 = 0.0
    X_0 = 0.0
    x = xs + lo * dx
    for i in range(lo, s0):
        v = n[i] * e0f
        v = v if v >= cut else 0.0
        n[i] = v
        N_0 += v
        X_0 += x * v
        x += dx
    # region [0, h]: cells [e0, sh); region x > h: cells [eh, hi)
    xm = x0 + e0 * dx + 0.5 * delta
    N_1, X_1, XX_1 = _sum_region(n, pw1, e0, sh, x0, dx, delta, c, math.exp(-dt * be1 * xm), -1.0)
    xm = x0 + eh * dx + 0.5 * delta
    N_2, X_2, XX_2 = _sum_region(n, pw2, eh, hi, x0, dx, delta, 0.0, math.exp(-dt * (be2 * xm - g3)), cut)
    d12 = dx * dx / 12.0  # int x^2 over a cell = (x_c^2 + dx^2/12) dx
    X = (X_0 + X_1 + X_2) * dx
    N0 = (N_0 + N_1 + N_2) * dx
    IH = -(g2 * X_0 + be1 * (XX_1 + d12 * N_1) + be2 * (XX_2 + d12 * N_2) - g3 * X_2) * dx
    # the cells at the breakpoints
    for rng in range(2):
        i_start = s0 if rng == 0 else sh
        i_stop = e0 if rng == 0 else eh
        for i in range(i_start, i_stop):
            m, x1, ih = _special_cell(p, s, n, i, x0, dx, delta, dt, old)
            X += x1
            N0 += m
            IH += ih
    # new active range
    new_lo = lo
    while new_lo < hi and n[new_lo] == 0.0:
        new_lo += 1
    new_hi = hi
    while new_hi > new_lo and n[new_hi - 1] == 0.0:
        new_hi -= 1
    s[S_X0] = xs
    s[S_LO] = new_lo if new_lo < new_hi else 0
    s[S_HI] = new_hi
    s[S_IH] = IH
    return X, N0


@njit(cache=True)
def huxley_step(p, s, l_mtc_next, v_mtc, u, u_is_act, dt, out):
    h = p[P_H]
    lam = p[P_LAM]
    c2 = p[P_C2]
    a0 = s[S_ACT]
    a1 = u if u_is_act else activation_step(p, a0, u, dt)
    l0 = s[S_LCE]
    rigid = p[P_RIGID] != 0.0

    # ---- predictor: CE velocity from d/dt (F_SE - F_CE - F_PE) = 0 at the start of the step
    if rigid:
        v = v_mtc
    else:
        fl, dfl = force_length(p, l0)
        X = s[S_X]
        N0 = s[S_N0]
        _fse, kse = series_element(p, l_mtc_next - v_mtc * dt - l0)
        _fpe, kpe = parallel_element(p, l0)
        adot = (a1 - a0) / dt
        num = kse * v_mtc - adot * fl * c2 * X - a0 * fl * c2 * (s[S_IF] + s[S_IH])
        den = kse + kpe + a0 * fl * c2 * N0 / lam + a0 * dfl * c2 * X
        if den > 1e-12 * p[P_FMAX] / p[P_LOPT]:
            v = num / den
        else:
            v = v_mtc
    delta = v * dt / lam  # cross-bridge displacement over the step

    # ---- transport and exact reaction over the step (active bins only)
    # the piece bookkeeping at the breakpoints assumes |delta| < h/2; a faster step is split into
    # equal sub-steps (exact as well: the velocity is constant over the step)
    m_sub = int(math.ceil(abs(delta) / (0.45 * h))) if abs(delta) > 0.45 * h else 1
    for _ in range(m_sub):
        X, N0 = _huxley_transport(p, s, delta / m_sub, dt / m_sub)
        if m_sub > 1:
            _huxley_roll(p, s)
    l_pred = l0 + v * dt
    s[S_ACT] = a1

    # ---- corrector: restore F_SE = F_CE + F_PE exactly by a rigid shift of the population
    if rigid:
        l_new = l_mtc_next - p[P_LT]
        xi = (l_new - l_pred) / lam
    else:
        d = _huxley_correct(p, a1, l_pred, l_mtc_next, X, N0)
        l_new = l_pred + d
        xi = d / lam
    X += N0 * xi
    s[S_X0] += xi
    s[S_X] = X
    s[S_N0] = N0
    s[S_LCE] = l_new
    s[S_VCE] = (l_new - l0) / dt
    _huxley_roll(p, s)
    huxley_evaluate(p, s, l_mtc_next, out)


# ================================================================================================
# Dispatch over kinds and over sets of muscles (for the MuJoCo callback)
# ================================================================================================
@njit(cache=True)
def init_any(kind, p, s, l_mtc, a):
    if kind == KIND_HUXLEY:
        huxley_init(p, s, l_mtc, a)
    else:
        hill_init(p, s, l_mtc, a)


@njit(cache=True)
def step_any(kind, p, s, l_mtc_next, v_mtc, u, u_is_act, dt, out):
    if kind == KIND_HUXLEY:
        huxley_step(p, s, l_mtc_next, v_mtc, u, u_is_act, dt, out)
    else:
        hill_step(p, s, l_mtc_next, v_mtc, u, u_is_act, dt, out)


@njit(cache=True)
def evaluate_any(kind, p, s, l_mtc, out):
    if kind == KIND_HUXLEY:
        huxley_evaluate(p, s, l_mtc, out)
    else:
        hill_evaluate(p, s, l_mtc, out)


@njit(cache=True)
def step_set(kind_ids, p_flat, p_off, s_flat, s_off, l_next, v_mtc, u, u_is_act, dt, out):
    """Advance muscles m = 0..M-1 by dt. p_off/s_off have M+1 entries (slices of p_flat/s_flat)."""
    for m in range(kind_ids.shape[0]):
        step_any(kind_ids[m], p_flat[p_off[m]:p_off[m + 1]], s_flat[s_off[m]:s_off[m + 1]],
                 l_next[m], v_mtc[m], u[m], u_is_act, dt, out[m])


@njit(cache=True)
def evaluate_set(kind_ids, p_flat, p_off, s_flat, s_off, l_mtc, out):
    for m in range(kind_ids.shape[0]):
        evaluate_any(kind_ids[m], p_flat[p_off[m]:p_off[m + 1]], s_flat[s_off[m]:s_off[m + 1]],
                     l_mtc[m], out[m])


@njit(cache=True)
def run(kind, p, s, t, l_mtc, u, u_is_act, out):
    """Prescribed-kinematics rollout: out[k] are the outputs at t[k]; s starts at t[0]."""
    evaluate_any(kind, p, s, l_mtc[0], out[0])
    for k in range(t.shape[0] - 1):
        dt = t[k + 1] - t[k]
        v = (l_mtc[k + 1] - l_mtc[k]) / dt
        # excitation is held over [t_k, t_k+1) (zero-order hold); a prescribed activation is the
        # value at the end of the step
        uk = u[k + 1] if u_is_act else u[k]
        step_any(kind, p, s, l_mtc[k + 1], v, uk, u_is_act, dt, out[k + 1])
        if not math.isfinite(out[k + 1, OUT_FORCE]):
            return k + 1
    return -1


def state_size(kind: int, n_bins: int) -> int:
    return S_N + 3 * n_bins if kind == KIND_HUXLEY else 3


