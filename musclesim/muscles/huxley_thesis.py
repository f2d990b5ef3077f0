"""``huxley_thesis``: the Huxley muscle-tendon model with the thesis's own numerics ([T] 2.1.2).

Same model and parameters as ``huxley`` (rate functions, force-length, Thelen tendon and parallel
element, activation), integrated the way the thesis describes it, so that its numbers can be
told apart from its numerics:

* **random bins**: ``n_bins`` cross-bridge positions drawn once, uniformly on the window
  ``[-2h, 4h]`` (seeded, ``HuxleyThesisParams.seed``), each carrying ``n`` (eq. 2.23); ``n0`` from
  eq. 2.24; ``C2 = F_max / trapz(x0 n0)`` (eq. 2.33);
* **forward Euler at the step** for every state (``x``, ``n``, ``l_ce``, activation): derivatives at
  the start of the step, ``dx/dt = v_CE / lambda`` (eq. 2.21, 2.25), ``dn/dt = f - (f+g) n``;
* **the velocity equation without drift correction**: ``v_CE`` from differentiating
  ``F_SE = F_CE + F_PE`` (eq. 2.26 as the seed notes derive it: ``a F_L C2`` instead of the printed
  ``F_max C2``, plus the activation-rate and ``F_L``-slope terms; the same equation as ``huxley``'s
  predictor), its integrals by the trapezoid rule over the sorted positions (eq. 2.31); ``l_CE``
  is integrated and never corrected, so ``F_SE - F_CE - F_PE`` drifts (the thesis names drift
  correction as a limitation). From a slack tendon at zero activation (Exp 1's start) the first
  active step shortens the CE by ``lambda X/N`` (the whole bound population's mean offset) in one
  Euler step, past the point where the tendon takes up the load: a permanent offset;
* bins leaving the window re-enter at the other edge unbound (``n = 0``).

All bins move by the same displacement each step, so their sorted order is a rotation of the
array: the state keeps the index of the smallest position (``T_HEAD``) and a wrap moves that index,
no sorting needed.

Parameter vector: the ``huxley`` slots (:mod:`.layout`, ``N_P_HUXLEY`` of them) followed by the
``n_bins`` initial positions, ascending. State::

    s[0] a   s[1] l_ce   s[2] v_ce   s[3] index of the smallest position
    s[4] X = trapz(x n)   s[5] N = trapz(n)   s[6] I_f = trapz(x f)   s[7] I_H = -trapz(x (f+g) n)
    s[8 : 8+N] positions x (m)   s[8+N : 8+2N] bound fractions n

(slots ``T_*`` in :mod:`.layout`)
"""

from __future__ import annotations

import numpy as np

from .elements import force_length, parallel_element, series_element
from .huxley import _huxley_correct, outputs, predictor_velocity
from .huxley_transport import _FM  # the fast-math flags of the vectorised loops
from .jit import kernel
from .layout import (N_P_HUXLEY, P_C, P_C2, P_F1, P_G1, P_G2, P_G3, P_H, P_LAM, P_LT, P_NB, P_RIGID,
                     P_SE_SLACK, P_TACT, P_TDEACT, T_ACT, T_HEAD, T_IF, T_IH, T_LCE, T_N_INT, T_VCE, T_X, T_X_INT)

__all__ = ["thesis_init", "thesis_step", "thesis_evaluate", "thesis_sums"]

@kernel(inline="always")
def _rates(x, inv_h, f1, g1, g2, g3):
    """(f, g) of [T] eq. 2.17-2.18 at position x (inv_h = 1/h)."""
    r = x * inv_h
    if x < 0.0:
        return 0.0, g2
    if r <= 1.0:
        return f1 * r, g1 * r
    return 0.0, g1 * r + g3 * (r - 1.0)


@kernel
def _sort4(a, b, c, d):
    if a > b:
        a, b = b, a
    if c > d:
        c, d = d, c
    if a > c:
        a, c = c, a
    if b > d:
        b, d = d, b
    if b > c:
        b, c = c, b
    return a, b, c, d


@kernel
def _thesis_regions(xs, lo, hi, h):
    """Indices b0, b1 splitting the ascending xs[lo:hi] into x < 0, 0 <= x <= h, x > h."""
    b0 = lo + np.searchsorted(xs[lo:hi], 0.0, side="left")
    b1 = lo + np.searchsorted(xs[lo:hi], h, side="right")
    return b0, b1


@kernel(fastmath=_FM)
def _thesis_euler(xs, ns, lo, hi, h, dt, du, f1, g1, g2, g3):
    """Forward Euler of n at the current positions of the ascending xs[lo:hi], then x += du; region
    by region (no branch in the loops, so they vectorise)."""
    b0, b1 = _thesis_regions(xs, lo, hi, h)
    inv_h = 1.0 / h
    for i in range(lo, b0):                       # x < 0: f = 0, g = g2
        ns[i] -= dt * g2 * ns[i]
        xs[i] += du
    for i in range(b0, b1):                       # 0 <= x <= h: f = f1 x/h, g = g1 x/h
        r = xs[i] * inv_h
        ns[i] += dt * r * (f1 - (f1 + g1) * ns[i])
        xs[i] += du
    for i in range(b1, hi):                       # x > h: f = 0, g = g1 x/h + g3 (x/h - 1)
        r = xs[i] * inv_h
        ns[i] -= dt * (g1 * r + g3 * (r - 1.0)) * ns[i]
        xs[i] += du


@kernel(fastmath=_FM)
def _thesis_dot(xs, ns, lo, hi, region, inv_h, f1, g1, g2, g3):
    """Sum over lo <= i < hi (interior bins of one region) of w_i (x n, n, x f, -x (f+g) n),
    w_i = (x[i+1] - x[i-1]) / 2: the trapezoid rule written per point."""
    X = 0.0
    N = 0.0
    i_f = 0.0
    i_h = 0.0
    if region == 0:
        for i in range(lo, hi):
            w = 0.5 * (xs[i + 1] - xs[i - 1])
            xn = xs[i] * ns[i]
            X += w * xn
            N += w * ns[i]
            i_h -= w * g2 * xn
    elif region == 1:
        for i in range(lo, hi):
            w = 0.5 * (xs[i + 1] - xs[i - 1])
            x = xs[i]
            r = x * inv_h
            xn = x * ns[i]
            X += w * xn
            N += w * ns[i]
            i_f += w * x * f1 * r
            i_h -= w * (f1 + g1) * r * xn
    else:
        for i in range(lo, hi):
            w = 0.5 * (xs[i + 1] - xs[i - 1])
            x = xs[i]
            r = x * inv_h
            xn = x * ns[i]
            X += w * xn
            N += w * ns[i]
            i_h -= w * (g1 * r + g3 * (r - 1.0)) * xn
    return X, N, i_f, i_h


@kernel
def _thesis_point(p, xs, ns, i, head):
    """The trapezoid terms of bin i with its logical neighbours (for the bins where the
    rotation or the array's ends make them differ from the physical ones)."""
    nb = xs.shape[0]
    prev = i - 1 if i > 0 else nb - 1
    nxt = i + 1 if i < nb - 1 else 0
    x = xs[i]
    x_lo = x if i == head else xs[prev]
    x_hi = x if nxt == head else xs[nxt]
    w = 0.5 * (x_hi - x_lo)
    f, g = _rates(x, 1.0 / p[P_H], p[P_F1], p[P_G1], p[P_G2], p[P_G3])
    return w * x * ns[i], w * ns[i], w * x * f, -w * x * (f + g) * ns[i]


@kernel
def thesis_sums(p, s):
    """Trapezoid integrals X, N, I_f, I_H over the positions in ascending (rotated) order."""
    nb = int(p[P_NB])
    head = int(s[T_HEAD])
    h = p[P_H]
    inv_h = 1.0 / h
    f1, g1, g2, g3 = p[P_F1], p[P_G1], p[P_G2], p[P_G3]
    xs = s[T_X:T_X + nb]
    ns = s[T_X + nb:T_X + 2 * nb]
    X = 0.0
    N = 0.0
    i_f = 0.0
    i_h = 0.0
    # bins whose logical neighbours are not both their physical ones: the array's ends and the two
    # sides of the rotation point; every other bin goes through the vectorised loops
    sp0, sp1, sp2, sp3 = _sort4(0, nb - 1, head, (head - 1) % nb)
    last = -1
    for sp in (sp0, sp1, sp2, sp3):
        if sp == last:
            continue
        a, b, c, d = _thesis_point(p, xs, ns, sp, head)
        X += a
        N += b
        i_f += c
        i_h += d
        lo = last + 1
        if lo < sp:  # interior run lo..sp-1: ascending, physical neighbours are logical ones
            b0, b1 = _thesis_regions(xs, lo, sp, h)
            for r_lo, r_hi, region in ((lo, b0, 0), (b0, b1, 1), (b1, sp, 2)):
                a, b, c, d = _thesis_dot(xs, ns, r_lo, r_hi, region, inv_h, f1, g1, g2, g3)
                X += a
                N += b
                i_f += c
                i_h += d
        last = sp
    s[T_X_INT] = X
    s[T_N_INT] = N
    s[T_IF] = i_f
    s[T_IH] = i_h


@kernel
def thesis_evaluate(p, s, l_mtc, out):
    outputs(p, s[T_ACT], s[T_LCE], s[T_VCE], s[T_X_INT], s[T_N_INT], l_mtc, out)


@kernel
def thesis_init(p, s, l_mtc, a):
    """Isometric state (eq. 2.24) at activation a; l_CE from the equilibrium F_SE = F_CE + F_PE."""
    nb = int(p[P_NB])
    h = p[P_H]
    c = p[P_C]
    for i in range(nb):
        x = p[N_P_HUXLEY + i]
        s[T_X + i] = x
        s[T_X + nb + i] = c if 0.0 < x <= h else 0.0
    s[T_HEAD] = 0.0
    s[T_ACT] = a
    s[T_VCE] = 0.0
    thesis_sums(p, s)
    if p[P_RIGID] != 0.0:
        s[T_LCE] = l_mtc - p[P_LT]
        return
    l_hi = l_mtc - p[P_SE_SLACK]  # start at the slack tendon, as huxley_init does
    s[T_LCE] = l_hi + _huxley_correct(p, a, l_hi, l_mtc, s[T_X_INT], 0.0)


@kernel
def thesis_step(p, s, l_mtc_next, v_mtc, u, u_is_act, dt, out):
    nb = int(p[P_NB])
    h = p[P_H]
    lam = p[P_LAM]
    c2 = p[P_C2]
    a0 = s[T_ACT]
    l0 = s[T_LCE]
    # ---- derivatives at the start of the step
    if u_is_act:
        adot = (u - a0) / dt
    else:
        uu = 0.0 if u < 0.0 else (1.0 if u > 1.0 else u)
        adot = (uu - a0) / (p[P_TACT] if uu > a0 else p[P_TDEACT])
    if p[P_RIGID] != 0.0:
        v = v_mtc
    else:
        # d/dt (F_SE - F_CE - F_PE) = 0 solved for v_CE (seed notes' derivation of eq. 2.26), at the
        # start of the step; nothing restores the equilibrium afterwards
        fl, dfl = force_length(p, l0)
        X = s[T_X_INT]
        _fse, kse = series_element(p, l_mtc_next - v_mtc * dt - l0)
        _fpe, kpe = parallel_element(p, l0)
        # a prescribed activation is the input over the step: the cross-bridge terms of d(a F_L C2 X)
        # carry it (a1 X1 - a0 X0 = (a1 - a0) X0 + a1 (X1 - X0)); with a0 there, a step from a0 = 0
        # lost the rise entirely (the predictor's fallback, force 0 for ever) and one from a0 = 0.01
        # shortened the CE 1/a0 times too far. Integrated activation (excitation): a0, Euler's own
        a_x = u if u_is_act else a0
        v = predictor_velocity(p, kse, kpe, fl, dfl, v_mtc, adot, a_x, c2, lam, X, s[T_IF] + s[T_IH], s[T_N_INT])
    # ---- forward Euler of n at the positions at the start of the step (each ascending run of the
    # rotated array region by region), then transport
    du = v / lam * dt
    xs = s[T_X:T_X + nb]
    ns = s[T_X + nb:T_X + 2 * nb]
    head = int(s[T_HEAD])
    f1, g1, g2, g3 = p[P_F1], p[P_G1], p[P_G2], p[P_G3]
    _thesis_euler(xs, ns, head, nb, h, dt, du, f1, g1, g2, g3)
    _thesis_euler(xs, ns, 0, head, h, dt, du, f1, g1, g2, g3)
    # ---- bins that left [-2h, 4h] re-enter at the other edge, unbound: as every bin moved by du,
    # they are the last (du > 0) or the first (du < 0) in ascending order, which just rotates
    lo = -2.0 * h
    hi = 4.0 * h
    width = hi - lo
    k = 0
    if du > 0.0:
        i = head - 1 if head > 0 else nb - 1
        while k < nb and xs[i] > hi:
            xs[i] -= width
            ns[i] = 0.0
            k += 1
            i = i - 1 if i > 0 else nb - 1
        head = (head - k) % nb
    elif du < 0.0:
        i = head
        while k < nb and xs[i] < lo:
            xs[i] += width
            ns[i] = 0.0
            k += 1
            i = i + 1 if i < nb - 1 else 0
        head = (head + k) % nb
    s[T_HEAD] = head
    s[T_ACT] = a0 + dt * adot if not u_is_act else u
    s[T_LCE] = l0 + v * dt
    s[T_VCE] = v
    thesis_sums(p, s)
    thesis_evaluate(p, s, l_mtc_next, out)
