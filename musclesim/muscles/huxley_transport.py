"""Transport of the Huxley bound-fraction distribution over one step (:mod:`.huxley`).

The Huxley grid moves rigidly with the cross-bridge velocity; bins leaving one edge of the window
re-enter at the other with n = 0 (the upstream value at both edges). Along each bin's
characteristic the rate equation dn/dt = f - (f+g) n is integrated exactly for constant velocity
over the step, splitting the step where the characteristic crosses x = 0 or x = h. See
docs/models.md for the derivation.

The small helpers are inlined into their callers by numba (``inline="always"``); ``transport``
and the breakpoint cells (``_special_cell``, ``_split_cell``) are functions of their own,
which LLVM may still inline. Inlined by numba into ``huxley_step`` they cost numba's inlining pass
~100 s of a cold compile (nested inlining grows faster than the code; cold compile of the Huxley
step 114 s -> 17 s, ``bench/bench_compile.py``), with no measurable change of the cost per step
(``bench/bench_coupling.py``: Huxley arm x1.147 -> x1.149 of MuJoCo's ``<muscle>``, within the noise).
"""

from __future__ import annotations

import math

from .jit import kernel
from .layout import (P_C, P_DX, P_F1, P_G1, P_G2, P_G3, P_H, P_NB, S_DT, S_E1H, S_E2H, S_EG2, S_EG2H, S_GDT,
                     S_HI, S_IH, S_LO, S_N, S_OLD, S_SPLIT, S_X0)


@kernel(inline="always")
def rates(p):
    """The rate constants of the three regions, computed once for a whole cell or step:
    (h, g2, (f1+g1)/h, C, g3, (g1+g3)/h)."""
    h = p[P_H]
    return h, p[P_G2], (p[P_F1] + p[P_G1]) / h, p[P_C], p[P_G3], (p[P_G1] + p[P_G3]) / h


@kernel(inline="always")
def _region(r, x):
    if x < 0.0:
        return r[1], 0.0, 0.0
    if x <= r[0]:
        return 0.0, r[2], r[3]
    return -r[4], r[5], 0.0


@kernel(inline="always")
def region_rate(p, x):
    """(alpha, beta, n_ss) with total rate f+g = alpha + beta x in the region of x."""
    return _region(rates(p), x)


# the widest sliver (in bins) that rebase_splits moves to the other side of a breakpoint
REBASE_MAX = 1e-3
# a split closer than this (in bins) to a cell edge is no split (rounding of the edges)
SPLIT_TINY = 1e-9

_FM = {"reassoc", "contract", "nsz", "arcp"}


@kernel(fastmath=_FM)
def _sum_region(nn, pw, i0, x0, dx, delta, ss, fac0, cut):
    """Bins nn (a view of the bins i0..i1-1) that stay in one region all step:
    n <- ss + (n - ss) fac0 pw[i - i0]; bin i's centre is at x0 + i dx at the start of the step.

    pw[j] = q^j is the cached power table of the region (fac0 q^j = exp(-integral of the rate)).
    Returns sum(n), sum(x n), sum(x^2 n) at the end-of-step positions x = x0 + i dx + delta.
    (Separate views of the bins and the table let LLVM vectorise the loop; indexing one array
    ``s`` for both does not.)"""
    S0 = 0.0
    S1 = 0.0
    S2 = 0.0
    # the position runs as a float induction variable (an int-to-float conversion per bin
    # would keep LLVM from vectorising the loop on AVX2); its rounding drift is ~1e-13 relative
    x = x0 + delta + i0 * dx
    for j in range(nn.shape[0]):
        v = ss + (nn[j] - ss) * (fac0 * pw[j])
        v = v if v >= cut else 0.0
        nn[j] = v
        S0 += v
        S1 += x * v
        S2 += x * x * v
        x += dx
    return S0, S1, S2


@kernel
def _huxley_tables(p, key, tab, dt):
    """(Re)build the power tables q^j of regions [0, h] and x > h for time step dt: ``tab[:nb]``
    and ``tab[nb:2 nb]``, with ``key[0] = dt`` (:func:`transport`). They read the parameter slots
    ``layout.P_TABLES`` only."""
    nb = int(p[P_NB])
    dx = p[P_DX]
    h = p[P_H]
    q1 = math.exp(-dt * (p[P_F1] + p[P_G1]) / h * dx)
    q2 = math.exp(-dt * (p[P_G1] + p[P_G3]) / h * dx)
    t1 = tab[0:nb]
    t2 = tab[nb:2 * nb]
    for j in range(nb):
        t1[j] = q1 ** j
        t2[j] = q2 ** j
    key[0] = dt


@kernel(inline="always")
def tables_fit(built, dt):
    """Whether power tables built for step ``built`` serve a step of ``dt`` (they depend on dt only;
    the rounding of t is tolerated): :func:`transport` rebuilds them where not."""
    return not abs(built - dt) > 1e-9 * dt


@kernel(inline="always")
def own_tables(p, s):
    """The tables a state vector carries itself: (key, tab) for :func:`transport`, the views
    ``s[S_DT:S_DT + 1]`` and ``s[S_N + nb:S_N + 3 nb]`` (layout: :mod:`.layout`)."""
    nb = int(p[P_NB])
    return s[S_DT:S_DT + 1], s[S_N + nb:S_N + 3 * nb]


@kernel(inline="always")
def _special_range(x0, dx, inv_dx, delta, b, nb):
    """Cells [s, e) whose material touches breakpoint b during the step: the union of the
    cell's span at the start and at the end of the step contains b strictly inside.

    The first guesses of s and e (``inv_dx`` = 1/dx: a product, not a division) only start the
    searches; the loops end at the one boundary of each exact test, monotone in the index, so the
    range is the same whatever the guess."""
    dmax = delta if delta > 0.0 else 0.0
    dmin = delta if delta < 0.0 else 0.0
    i = int(math.floor((b - x0 - dmax) * inv_dx - 0.5))
    if i < 0:
        i = 0
    if i > nb:
        i = nb
    while i > 0 and x0 + ((i - 1) + 0.5) * dx + dmax > b:
        i -= 1
    while i < nb and not (x0 + (i + 0.5) * dx + dmax > b):
        i += 1
    e = int(math.floor((b - x0 - dmin) * inv_dx + 0.5))
    if e < i:
        e = i
    if e > nb:
        e = nb
    while e > i and x0 + ((e - 1) - 0.5) * dx + dmin >= b:
        e -= 1
    while e < nb and not (x0 + (e - 0.5) * dx + dmin >= b):
        e += 1
    return i, e


@kernel(inline="always")
def _piece_sums(r, v, a, b):
    """(mass, int x n, -int x (f+g) n) of a piece [a, b) of constant n = v in one region."""
    al, be, _ss = _region(r, 0.5 * (a + b))
    m = v * (b - a)
    x1 = v * (b * b - a * a) * 0.5
    ih = -v * (al * (b * b - a * a) * 0.5 + be * (b * b * b - a * a * a) * (1.0 / 3.0))
    return m, x1, ih


@kernel(inline="always")
def exp_near(e_ref, y, arg):
    """exp(arg) given e_ref = exp(arg - y) (0: unknown): where |y| < 1e-2 e_ref times a Taylor
    polynomial of exp(y) (truncation < y^8/8! < 3e-21 relative, below the rounding of the libm
    exp), the libm exp of arg elsewhere."""
    if e_ref > 0.0 and abs(y) < 1e-2:
        return e_ref * (1.0 + y * (1.0 + y * (0.5 + y * (1.0 / 6.0 + y * (1.0 / 24.0 + y * (
            1.0 / 120.0 + y * (1.0 / 720.0 + y * (1.0 / 5040.0))))))))
    return math.exp(arg)


@kernel(inline="always")
def cell_rates(p, s, tab, delta, dt, e0, sh, eh):
    """:func:`rates` plus the decays over dt that the breakpoint cells reuse, for a step whose
    cells [e0, sh) stay in [0, h] and [eh, ...) stay in x > h: exp(-dt g2), and for the first and
    the last cell of [0, h] and the first of x > h the midpoint of its path x_r and its decay
    exp(-dt (alpha + beta x_r)) (the last one from the power table ``tab``, built for dt). A path near one of them
    decays by that times exp of a small rest (:func:`exp_near`)."""
    h, g2, be1, c, g3, be2 = rates(p)
    nb = int(p[P_NB])
    dx = p[P_DX]
    x1a = s[S_X0] + e0 * dx + 0.5 * delta
    e1a = math.exp(-dt * be1 * x1a)
    j = sh - 1 - e0
    if 0 <= j < nb:
        x1b = x1a + j * dx
        e1b = e1a * tab[j]
    else:
        x1b = h
        e1b = 0.0
    x2 = s[S_X0] + eh * dx + 0.5 * delta
    e2 = math.exp(-dt * (be2 * x2 - g3))
    if s[S_GDT] != dt:  # constants of the step length, cached for it: exp(-dt g2), and the
        # decays over dt/2 at the breakpoints that a crossing sliver of a split cell takes
        s[S_EG2] = math.exp(-dt * g2)
        s[S_EG2H] = math.exp(-0.5 * dt * g2)
        s[S_E1H] = math.exp(-0.5 * dt * be1 * h)
        s[S_E2H] = math.exp(-0.5 * dt * (be2 * h - g3))
        s[S_GDT] = dt
    return (h, g2, be1, c, g3, be2, s[S_EG2], x1a, e1a, x1b, e1b, x2, e2)


@kernel(inline="always")
def _decay(q, xm, dt, jb):
    """(exp(-dt (f+g)(xm)), n_ss) for a path that stays in the region of its midpoint xm all step,
    within h/2 of breakpoint ``jb`` (0: x = 0, 1: x = h); ``q``: :func:`cell_rates`."""
    h, g2, be1, c, g3, be2, e0f, x1a, e1a, x1b, e1b, x2, e2 = q
    if jb == 0:
        if xm < 0.0:
            return e0f, 0.0
        return exp_near(e1a, -dt * be1 * (xm - x1a), -dt * be1 * xm), c
    if xm <= h:
        return exp_near(e1b, -dt * be1 * (xm - x1b), -dt * be1 * xm), c
    return exp_near(e2, -dt * be2 * (xm - x2), -dt * (be2 * xm - g3)), 0.0


@kernel(inline="always")
def _advance_piece(q, n, xa, delta, dt, b, jb):
    """Exact solution of dn/dt = f - (f+g) n along x(t) = xa + delta t/dt, split where the path
    crosses breakpoint b (``jb`` 0: x = 0, 1: x = h), the only one it can cross: the cells of one
    breakpoint lie within |delta| + dx < h/2 of it (the caller sub-steps to |delta| <= 0.45 h);
    ``q``: :func:`cell_rates`."""
    xb = xa + delta
    lo = xa if delta >= 0.0 else xb
    hi = xb if delta >= 0.0 else xa
    if not (lo < b < hi):
        e, ss = _decay(q, 0.5 * (xa + xb), dt, jb)
        return ss + (n - ss) * e
    tau = (b - xa) / delta * dt
    if tau > dt:
        tau = dt
    xm = 0.5 * (xa + b)
    al, be, ss = _region(q, xm)
    arg = -tau * (al + be * xm)
    n = ss + (n - ss) * exp_near(1.0, arg, arg)
    xm = 0.5 * (b + xb)
    al, be, ss = _region(q, xm)
    arg = -(dt - tau) * (al + be * xm)
    return ss + (n - ss) * exp_near(1.0, arg, arg)


@kernel
def _special_cell(r, s, k, x0, dx, delta, dt, jb, b):
    """Advance one cell that breakpoint b (``jb`` 0: x = 0, 1: x = h) splits or that crosses it
    during the step.

    The cell's material is cut into pieces whose points share their region history (cuts at
    x = b and x = b - delta; the other breakpoint's cuts lie more than h/2 away); each piece is
    advanced exactly along the characteristic of its midpoint; the cell is then re-assembled: if
    b lies inside it at the end of the step it keeps the mean n left and right of b, else one
    mean. Returns the cell's (N0, X, I_H) contributions (not yet times anything). ``r``:
    :func:`cell_rates` (``|delta| <= 0.45 h``: the caller sub-steps faster steps); the splits
    held at the start of the step are in the scratch slots s[S_OLD:S_OLD + 8]."""
    L = x0 + (k - 0.5) * dx
    R = L + dx
    # does b split the cell at the start (held split) and at the end
    held = int(s[S_OLD + 4 * jb]) == k
    tiny = SPLIT_TINY * dx
    split = L + delta + tiny < b < R + delta - tiny
    # the two cuts in order (b - delta written as the negation where b = 0: the same number)
    cb = -delta if jb == 0 else b - delta
    if delta >= 0.0:
        ca, cc = cb, b
    else:
        ca, cc = b, cb
    m_left = 0.0
    m_right = 0.0
    m_all = 0.0
    for piece in range(2 if held else 1):
        if held:
            w_l = s[S_OLD + 4 * jb + 1]
            if piece == 0:
                pa, pb, v = L, L + w_l, s[S_OLD + 4 * jb + 2]
            else:
                pa, pb, v = L + w_l, R, s[S_OLD + 4 * jb + 3]
        else:
            pa, pb, v = L, R, s[S_N + k]
        if pb <= pa:
            continue
        a = pa
        for ci in range(3):
            cut = ca if ci == 0 else (cc if ci == 1 else pb)
            if cut <= a:
                continue
            if cut > pb:
                cut = pb
            vm = _advance_piece(r, v, 0.5 * (a + cut), delta, dt, b, jb)
            mass = vm * (cut - a)
            m_all += mass
            if split:
                if 0.5 * (a + cut) + delta < b:
                    m_left += mass
                else:
                    m_right += mass
            a = cut
            if a >= pb:
                break
    Le = L + delta
    Re = R + delta
    if split:
        w_l = b - Le
        nl = m_left / w_l
        nr = m_right / (Re - b)
        s[S_SPLIT + 4 * jb] = k
        s[S_SPLIT + 4 * jb + 1] = w_l
        s[S_SPLIT + 4 * jb + 2] = nl
        s[S_SPLIT + 4 * jb + 3] = nr
        s[S_N + k] = m_all / dx
        m1, x1, ih1 = _piece_sums(r, nl, Le, b)
        m2, x2, ih2 = _piece_sums(r, nr, b, Re)
        return m1 + m2, x1 + x2, ih1 + ih2
    v = m_all / dx
    s[S_N + k] = v
    return _piece_sums(r, v, Le, Re)


@kernel
def _split_cell(r, s, k, x0, dx, delta, dt, jb, b):
    """:func:`_special_cell` for the usual case: cell k holds a split exactly on breakpoint b at the
    start of the step (:func:`rebase_splits` keeps it there) and b is still inside the cell at the
    end. The cell's material is then three pieces: the side that moves away from b, the sliver
    between b and b - delta that crosses b at t = dt/2, and the other side. Same rule as the general
    cell (each piece along the characteristic of its midpoint), the sliver's two halves with the
    cached half-step decays at the breakpoints. Returns the cell's (N0, X, I_H) contributions."""
    L = x0 + (k - 0.5) * dx
    R = L + dx
    nl = s[S_OLD + 4 * jb + 2]
    nr = s[S_OLD + 4 * jb + 3]
    hd = 0.5 * delta
    if delta >= 0.0:  # [L, b - delta) stays left, [b - delta, b) crosses, [b, R) stays right
        e, ss = _decay(r, 0.5 * (L + b - delta) + hd, dt, jb)
        m_left = (ss + (nl - ss) * e) * (b - delta - L)
        e, ss = _decay(r, 0.5 * (b + R) + hd, dt, jb)
        m_right = (ss + (nr - ss) * e) * (R - b)
        v = nl
    else:  # [L, b) stays left, [b, b - delta) crosses, [b - delta, R) stays right
        e, ss = _decay(r, 0.5 * (L + b) + hd, dt, jb)
        m_left = (ss + (nl - ss) * e) * (b - L)
        e, ss = _decay(r, 0.5 * (b - delta + R) + hd, dt, jb)
        m_right = (ss + (nr - ss) * e) * (R - b + delta)
        v = nr
    # the sliver: dt/2 on each side of b, at the midpoints x = b -+ |delta|/4 of its two halves
    q4 = 0.25 * abs(delta)
    h, be1, c, g3, be2 = r[0], r[2], r[3], r[4], r[5]
    if jb == 0:
        e_l, ss_l = s[S_EG2H], 0.0
        arg = -0.5 * dt * be1 * q4
        e_r, ss_r = exp_near(1.0, arg, arg), c
    else:
        e_l, ss_l = exp_near(s[S_E1H], 0.5 * dt * be1 * q4, -0.5 * dt * be1 * (h - q4)), c
        e_r, ss_r = exp_near(s[S_E2H], -0.5 * dt * be2 * q4, -0.5 * dt * (be2 * (h + q4) - g3)), 0.0
    if delta >= 0.0:
        v = ss_l + (v - ss_l) * e_l
        m_right += (ss_r + (v - ss_r) * e_r) * delta
    else:
        v = ss_r + (v - ss_r) * e_r
        m_left -= (ss_l + (v - ss_l) * e_l) * delta
    Le = L + delta
    Re = R + delta
    nl = m_left / (b - Le)
    nr = m_right / (Re - b)
    s[S_SPLIT + 4 * jb] = k
    s[S_SPLIT + 4 * jb + 1] = b - Le
    s[S_SPLIT + 4 * jb + 2] = nl
    s[S_SPLIT + 4 * jb + 3] = nr
    s[S_N + k] = (m_left + m_right) / dx
    m1, x1, ih1 = _piece_sums(r, nl, Le, b)
    m2, x2, ih2 = _piece_sums(r, nr, b, Re)
    return m1 + m2, x1 + x2, ih1 + ih2


@kernel
def rebase_splits(p, s):
    """Put each split back on its breakpoint after the corrector's rigid shift of the grid.

    The shift moves a split cell's material, and with it the boundary between its two means, off
    the breakpoint by the shift; the sliver between them would take the other side's rates from
    the next step on (and cost the next step a second crossing piece). The cell is re-split on
    the breakpoint with the means that keep its mass and its first moment (so X and N0, and with
    them the corrector's equilibrium, are unchanged): the sliver's mass joins the other side, and
    the mass q = w (distance of the old boundary from the far edge) (n_l - n_r) / dx moves back so
    that the moment is kept. A cell the shift moved off its breakpoint, or one whose re-split
    would leave a side with negative mass, keeps its split as it is."""
    dx = p[P_DX]
    h = p[P_H]
    x0 = s[S_X0]
    tiny = SPLIT_TINY * dx
    for j in range(2):
        k = int(s[S_SPLIT + 4 * j])
        if k < 0:
            continue
        b = 0.0 if j == 0 else h
        L = x0 + (k - 0.5) * dx
        R = L + dx
        w_l = b - L
        w_r = R - b
        if not (w_l > tiny and w_r > tiny):
            continue
        P = L + s[S_SPLIT + 4 * j + 1]
        if abs(P - b) > REBASE_MAX * dx:
            continue
        nl = s[S_SPLIT + 4 * j + 2]
        nr = s[S_SPLIT + 4 * j + 3]
        if P >= b:  # the sliver [b, P) of left material is now right of b
            w = P - b
            q = w * (R - P) * (nl - nr) / dx
            m_l = nl * w_l + q
            m_r = nr * (R - P) + nl * w - q
        else:  # the sliver [P, b) of right material is now left of b
            w = b - P
            q = w * (P - L) * (nl - nr) / dx
            m_l = nl * (P - L) + nr * w + q
            m_r = nr * w_r - q
        if m_l < 0.0 or m_r < 0.0:
            continue
        s[S_SPLIT + 4 * j + 1] = w_l
        s[S_SPLIT + 4 * j + 2] = m_l / w_l
        s[S_SPLIT + 4 * j + 3] = m_r / w_r


@kernel
def transport(p, s, key, tab, delta, dt):
    """Move the grid by delta and integrate the binding/unbinding exactly over dt.

    ``tab`` holds the power tables of the regions (:func:`_huxley_tables`) and ``key[0]`` the dt
    they were built for: rebuilt here where that is not dt. They depend on the rate constants, the
    grid and dt only, so muscles that share those may share them (the engine plugin does;
    :func:`own_tables` are those a state vector carries). Returns (X, N0) at the end of the step
    and stores I_H and the active range."""
    nb = int(p[P_NB])
    dx = p[P_DX]
    h = p[P_H]
    if not tables_fit(key[0], dt):
        _huxley_tables(p, key, tab, dt)
    x0 = s[S_X0]
    # cells touching a breakpoint during the step (and cells holding a split from before)
    inv_dx = 1.0 / dx
    s0, e0 = _special_range(x0, dx, inv_dx, delta, 0.0, nb)
    sh, eh = _special_range(x0, dx, inv_dx, delta, h, nb)
    for j in range(8):  # the splits at the start of the step, into the scratch slots S_OLD
        s[S_OLD + j] = s[S_SPLIT + j]
    for j in range(2):
        kb = int(s[S_OLD + 4 * j])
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
    r = cell_rates(p, s, tab, delta, dt, e0, sh, eh)
    _h, g2, be1, c, g3, be2, e0f, _x1a, e1a, _x1b, _e1b, _x2, e2 = r
    cut = 1e-16 * c
    xs = x0 + delta
    # region x < 0 for the whole step: cells [lo, s0)
    N_0 = 0.0
    X_0 = 0.0
    x = xs + lo * dx
    for i in range(lo, s0):
        v = s[S_N + i] * e0f
        v = v if v >= cut else 0.0
        s[S_N + i] = v
        N_0 += v
        X_0 += x * v
        x += dx
    # region [0, h]: cells [e0, sh); region x > h: cells [eh, hi)
    N_1, X_1, XX_1 = _sum_region(s[S_N + e0:S_N + sh], tab[0:nb], e0, x0, dx, delta, c, e1a, -1.0)
    N_2, X_2, XX_2 = _sum_region(s[S_N + eh:S_N + hi], tab[nb:2 * nb], eh, x0, dx, delta, 0.0, e2, cut)
    d12 = dx * dx / 12.0  # int x^2 over a cell = (x_c^2 + dx^2/12) dx
    X = (X_0 + X_1 + X_2) * dx
    N0 = (N_0 + N_1 + N_2) * dx
    IH = -(g2 * X_0 + be1 * (XX_1 + d12 * N_1) + be2 * (XX_2 + d12 * N_2) - g3 * X_2) * dx
    # the cells at the breakpoints
    tiny = SPLIT_TINY * dx
    for jb in range(2):
        i_start = s0 if jb == 0 else sh
        i_stop = e0 if jb == 0 else eh
        b = 0.0 if jb == 0 else h
        kb = int(s[S_OLD + 4 * jb])
        L = x0 + (kb - 0.5) * dx
        if (kb == i_start and i_stop == kb + 1 and abs(L + s[S_OLD + 4 * jb + 1] - b) <= tiny
                and L + delta + tiny < b < L + dx + delta - tiny):
            m, x1, ih = _split_cell(r, s, kb, x0, dx, delta, dt, jb, b)
            X += x1
            N0 += m
            IH += ih
            continue
        for i in range(i_start, i_stop):
            m, x1, ih = _special_cell(r, s, i, x0, dx, delta, dt, jb, b)
            X += x1
            N0 += m
            IH += ih
    # new active range
    new_lo = lo
    while new_lo < hi and s[S_N + new_lo] == 0.0:
        new_lo += 1
    new_hi = hi
    while new_hi > new_lo and s[S_N + new_hi - 1] == 0.0:
        new_hi -= 1
    s[S_X0] = xs
    s[S_LO] = new_lo if new_lo < new_hi else 0
    s[S_HI] = new_hi
    s[S_IH] = IH
    return X, N0
