"""Slow pure-NumPy/SciPy reference of the muscle models, used only by the tests.

It implements the same equations as :mod:`.kernels` in the most obvious way -- an ``exp`` per bin
and per region piece, SciPy's ``brentq`` for every scalar equation, no active-range bookkeeping,
no recurrences -- so that the fast path can be checked against it (``tests/test_kernels_vs_reference.py``).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from .huxley_transport import REBASE_MAX, SPLIT_TINY
from .model import Muscle, SimResult, thelen_toe
from .params import HillParams, HillSrsParams, HuxleyDMParams, HuxleyParams, HuxleyThesisParams
from .reference_dm import HuxDM

__all__ = ["simulate_reference"]


def _fl(prm, l):
    if not prm.force_length:
        return 1.0, 0.0
    d = (l - prm.l_ce_opt) / prm.fl_width
    f = math.exp(-d * d)
    return f, -2.0 * d / prm.fl_width * f


def _se(prm, l_se):
    slack = prm.resolved_l_se_slack
    eps = (l_se - slack) / slack
    if eps <= 0:
        return 0.0
    k = prm.se_shape
    if prm.se_curve == "exponential":
        return prm.f_max * (math.exp(k * eps / prm.se_strain) - 1) / (math.exp(k) - 1)
    eps_toe, k_lin = thelen_toe(prm.se_f_toe, k, prm.se_strain)
    if eps <= eps_toe:
        return prm.f_max * prm.se_f_toe * (math.exp(k * eps / eps_toe) - 1) / (math.exp(k) - 1)
    return prm.f_max * (prm.se_f_toe + k_lin * (eps - eps_toe))


def _kse(prm, l_se):
    """d F_SE / d l_SE, differentiated by hand from _se."""
    slack = prm.resolved_l_se_slack
    eps = (l_se - slack) / slack
    if eps <= 0:
        return 0.0
    k = prm.se_shape
    if prm.se_curve == "exponential":
        return prm.f_max * k / prm.se_strain * math.exp(k * eps / prm.se_strain) / ((math.exp(k) - 1) * slack)
    eps_toe, k_lin = thelen_toe(prm.se_f_toe, k, prm.se_strain)
    if eps <= eps_toe:
        return prm.f_max * prm.se_f_toe * k / eps_toe * math.exp(k * eps / eps_toe) / ((math.exp(k) - 1) * slack)
    return prm.f_max * k_lin / slack


def _pe(prm, l):
    if not prm.parallel_element:
        return 0.0
    slack = prm.resolved_l_pe_slack
    eps = (l - slack) / slack
    if eps <= 0:
        return 0.0
    return prm.f_max * (math.exp(prm.pe_shape * eps / prm.pe_strain) - 1) / (math.exp(prm.pe_shape) - 1)


def _kpe(prm, l):
    if not prm.parallel_element:
        return 0.0
    slack = prm.resolved_l_pe_slack
    eps = (l - slack) / slack
    if eps <= 0:
        return 0.0
    k, e0 = prm.pe_shape, prm.pe_strain
    return prm.f_max * k / e0 * math.exp(k * eps / e0) / ((math.exp(k) - 1) * slack)


def _act(prm, a, u, dt):
    u = min(max(u, 0.0), 1.0)
    tau = prm.t_act if u > a else prm.t_deact
    return u + (a - u) * math.exp(-dt / tau)


def _root(fun, x0, scale):
    """Root of a decreasing function near x0 by bracket expansion and brentq."""
    r0 = fun(x0)
    if r0 == 0.0:
        return x0
    step = scale
    sign = 1.0 if r0 > 0 else -1.0
    a = x0
    for _ in range(400):
        b = x0 + sign * step
        if fun(b) * r0 <= 0:
            lo, hi = (a, b) if a < b else (b, a)
            return brentq(fun, lo, hi, xtol=1e-18, rtol=4 * np.finfo(float).eps, maxiter=500)
        a = b
        step *= 2
    raise RuntimeError("no bracket")


# ---- Huxley with the thesis's numerics ([T] 2.1.2) -------------------------------------------------
class _HuxThesis:
    """Random positions kept in draw order, sorted by ``argsort`` whenever an integral is needed,
    integrals by ``np.trapezoid``, forward Euler of every state at the start of the step."""

    def __init__(self, prm: HuxleyThesisParams, l_mtc: float, a: float):
        self.prm = prm
        h = prm.h
        rng = np.random.default_rng(int(prm.seed))
        self.x = np.sort(rng.uniform(-2 * h, 4 * h, int(prm.n_bins)))
        self.n = np.where((self.x > 0) & (self.x <= h), prm.f1 / (prm.f1 + prm.g1), 0.0)
        self.lam = prm.lam
        self.C2 = prm.f_max / np.trapezoid(self.x * self.n, self.x)
        self.a = a
        self.v = 0.0
        if prm.tendon == "rigid":
            self.l = l_mtc - prm.resolved_l_t
        else:
            X = self.integrals()[0]
            fun = lambda l: _se(prm, l_mtc - l) - a * _fl(prm, l)[0] * self.C2 * X - _pe(prm, l)
            l_hi = l_mtc - prm.resolved_l_se_slack
            self.l = l_hi if fun(l_hi) == 0.0 else _root(fun, l_hi, 1e-9)

    def rates(self, x):
        p = self.prm
        r = x / p.h
        f = np.where((x >= 0) & (r <= 1), p.f1 * r, 0.0)
        g = np.where(x < 0, p.g2, np.where(r <= 1, p.g1 * r, p.g1 * r + p.g3 * (r - 1)))
        return f, g

    def integrals(self):
        o = np.argsort(self.x, kind="stable")
        x, n = self.x[o], self.n[o]
        f, g = self.rates(x)
        return (np.trapezoid(x * n, x), np.trapezoid(n, x), np.trapezoid(x * f, x),
                -np.trapezoid(x * (f + g) * n, x))

    def step(self, l_next, v_mtc, u, is_act, dt):
        p = self.prm
        if is_act:
            adot = (u - self.a) / dt
        else:
            uu = min(max(u, 0.0), 1.0)
            adot = (uu - self.a) / (p.t_act if uu > self.a else p.t_deact)
        if p.tendon == "rigid":
            v = v_mtc
        else:
            X, N, i_f, i_h = self.integrals()
            fl, dfl = _fl(p, self.l)
            kse = _kse(p, l_next - v_mtc * dt - self.l)
            kpe = _kpe(p, self.l)
            a_x = u if is_act else self.a  # a prescribed activation is the input over the step (the kernel's a_x)
            A = a_x * fl * self.C2
            num = kse * v_mtc - adot * fl * self.C2 * X - A * (i_f + i_h)
            den = kse + kpe + A * N / self.lam + a_x * dfl * self.C2 * X
            v = num / den if den > 1e-12 * p.f_max / p.l_ce_opt else v_mtc
        f, g = self.rates(self.x)
        self.n = self.n + dt * (f - (f + g) * self.n)
        self.x = self.x + v / self.lam * dt
        h = p.h
        over, under = self.x > 4 * h, self.x < -2 * h
        self.x = np.where(over, self.x - 6 * h, np.where(under, self.x + 6 * h, self.x))
        self.n = np.where(over | under, 0.0, self.n)
        self.a = u if is_act else self.a + dt * adot
        self.l = self.l + v * dt
        self.v = v

    def outputs(self, l_mtc):
        p = self.prm
        X, N, _, _ = self.integrals()
        fl = _fl(p, self.l)[0]
        A = self.a * fl * self.C2
        fce = A * X
        fpe = _pe(p, self.l)
        fse = fce + fpe if p.tendon == "rigid" else _se(p, l_mtc - self.l)
        return fse, fce, fpe, fse, self.l, self.v, self.a, A * N / self.lam


# ---- Huxley -----------------------------------------------------------------------------------
class _Hux:
    """Finite-volume cells moving with the material; a cell that a breakpoint (x = 0 or h) splits
    keeps the mean n on each side of it. Every cell is treated the same general way here."""

    def __init__(self, prm: HuxleyParams, l_mtc: float, a: float):
        self.prm = prm
        self.N = int(prm.n_bins)
        self.dx = 6 * prm.h / self.N
        self.c = prm.f1 / (prm.f1 + prm.g1)
        self.lam = prm.lam
        self.x0 = -2 * prm.h + 0.5 * self.dx  # centre of cell 0
        xc = self.x0 + np.arange(self.N) * self.dx
        self.n = np.where((xc >= 0) & (xc <= prm.h), self.c, 0.0)
        self.splits: dict[int, tuple[int, float, float, float]] = {}  # breakpoint j -> (cell, w_left, n_l, n_r)
        X, N0, IH = self.sums()
        self.C2 = prm.f_max / X
        self.i_h = IH
        self.a = a
        if prm.tendon == "rigid":
            self.l = l_mtc - prm.resolved_l_t
        else:
            fun = lambda l: _se(prm, l_mtc - l) - a * _fl(prm, l)[0] * self.C2 * X - _pe(prm, l)
            l_hi = l_mtc - prm.resolved_l_se_slack
            self.l = l_hi if fun(l_hi) == 0.0 else _root(fun, l_hi, 1e-9)
        self.v = 0.0

    # rates: f + g = alpha + beta x, target n_ss, in the region of x
    def region(self, x):
        p = self.prm
        if x < 0:
            return p.g2, 0.0, 0.0
        if x <= p.h:
            return 0.0, (p.f1 + p.g1) / p.h, self.c
        return -p.g3, (p.g1 + p.g3) / p.h, 0.0

    def along(self, n, x, delta, dt):
        """Exact n after dt along x(t) = x + delta t/dt: crossing times by direct division."""
        h = self.prm.h
        times = [0.0]
        if delta != 0.0:
            for b in (0.0, h):
                tb = (b - x) / delta
                if 0.0 < tb < 1.0:
                    times.append(tb)
        times = sorted(times) + [1.0]
        for t0, t1 in zip(times[:-1], times[1:]):
            xm = x + delta * 0.5 * (t0 + t1)
            al, be, ss = self.region(xm)
            n = ss + (n - ss) * math.exp(-(t1 - t0) * dt * (al + be * xm))
        return n

    def piece_sums(self, v, a, b):
        al, be, _ = self.region(0.5 * (a + b))
        return v * (b - a), v * (b * b - a * a) / 2, -v * (al * (b * b - a * a) / 2 + be * (b ** 3 - a ** 3) / 3)

    def cell_pieces(self, k):
        L = self.x0 + (k - 0.5) * self.dx
        R = L + self.dx
        for j, (kb, wl, nl, nr) in self.splits.items():
            if kb == k:
                return [(L, L + wl, nl), (L + wl, R, nr)]
        return [(L, R, self.n[k])]

    def sums(self):
        X = N0 = IH = 0.0
        for k in range(self.N):
            for a, b, v in self.cell_pieces(k):
                m, x1, ih = self.piece_sums(v, a, b)
                N0 += m
                X += x1
                IH += ih
        return X, N0, IH

    def advance(self, delta, dt):
        h, dx = self.prm.h, self.dx
        bps = (0.0, h)
        old = dict(self.splits)
        self.splits = {}
        held = {kb: j for j, (kb, *_r) in old.items()}
        new_n = self.n.copy()
        for k in range(self.N):
            L = self.x0 + (k - 0.5) * dx
            R = L + dx
            lo_u = L + min(delta, 0.0)
            hi_u = R + max(delta, 0.0)
            touching = any(lo_u < b < hi_u for b in bps)
            if not touching and k not in held:
                xc = self.x0 + k * dx
                al, be, ss = self.region(xc + 0.5 * delta)
                v = ss + (self.n[k] - ss) * math.exp(-dt * (al + be * (xc + 0.5 * delta)))
                if ss == 0.0 and v < 1e-16 * self.c:
                    v = 0.0
                new_n[k] = v
                continue
            if k in held:
                j = held[k]
                _kb, wl, nl, nr = old[j]
                pieces = [(L, L + wl, nl), (L + wl, R, nr)]
            else:
                pieces = [(L, R, self.n[k])]
            cuts = sorted(set([b for b in bps] + [b - delta for b in bps]))
            tiny = SPLIT_TINY * dx  # a split this close to a cell edge is no split (rounding of edges)
            je = [j for j, b in enumerate(bps) if L + delta + tiny < b < R + delta - tiny]
            b_end = bps[je[0]] if je else None
            m_left = m_right = m_all = 0.0
            for pa, pb, v in pieces:
                if pb <= pa:
                    continue
                edges = [pa] + [cc for cc in cuts if pa < cc < pb] + [pb]
                for a, b in zip(edges[:-1], edges[1:]):
                    mass = self.along(v, 0.5 * (a + b), delta, dt) * (b - a)
                    m_all += mass
                    if b_end is not None:
                        if 0.5 * (a + b) + delta < b_end:
                            m_left += mass
                        else:
                            m_right += mass
            new_n[k] = m_all / dx
            if b_end is not None:
                wl = b_end - (L + delta)
                self.splits[je[0]] = (k, wl, m_left / wl, m_right / ((R + delta) - b_end))
        self.n = new_n
        self.x0 += delta

    def shift(self, xi):
        """Rigid shift of the grid by xi; each split cell is then re-split on its breakpoint with the
        two means that keep the cell's mass and first moment (when both come out non-negative)."""
        self.x0 += xi
        if xi == 0.0:
            return
        dx = self.dx
        for j, (k, wl, nl, nr) in list(self.splits.items()):
            b = (0.0, self.prm.h)[j]
            L = self.x0 + (k - 0.5) * dx
            R = L + dx
            if not (SPLIT_TINY * dx < b - L < dx - SPLIT_TINY * dx):
                continue
            P = L + wl
            if abs(P - b) > REBASE_MAX * dx:
                continue
            M = nl * (P - L) + nr * (R - P)
            X1 = nl * (P * P - L * L) / 2 + nr * (R * R - P * P) / 2
            # m_l + m_r = M, m_l (L + b)/2 + m_r (b + R)/2 = X1
            m_r = (X1 - M * (L + b) / 2) / (dx / 2)
            m_l = M - m_r
            if m_l >= 0.0 and m_r >= 0.0:
                self.splits[j] = (k, b - L, m_l / (b - L), m_r / (R - b))

    def roll(self):
        ref = -2 * self.prm.h + 0.5 * self.dx
        k = int(math.floor((self.x0 - ref) / self.dx + 0.5))
        if k > 0:
            self.n = np.concatenate([np.zeros(k), self.n[:-k]])
        elif k < 0:
            self.n = np.concatenate([self.n[-k:], np.zeros(-k)])
        self.x0 -= k * self.dx
        self.splits = {j: (kb + k, wl, nl, nr) for j, (kb, wl, nl, nr) in self.splits.items()}

    def step(self, l_next, v_mtc, u, is_act, dt):
        p = self.prm
        a0 = self.a
        a1 = u if is_act else _act(p, a0, u, dt)
        l0 = self.l
        X, N0, _ = self.sums()
        if p.tendon == "rigid":
            v = v_mtc
        else:
            fl, dfl = _fl(p, l0)
            kse = _kse(p, l_next - v_mtc * dt - l0)
            kpe = _kpe(p, l0)
            I_f = p.f1 * p.h ** 2 / 3  # int x f dx over [0, h]
            # like the kernel, I_H is the one after the previous step's transport, before its
            # O(dt^2) correction shift
            num = kse * v_mtc - (a1 - a0) / dt * fl * self.C2 * X - a0 * fl * self.C2 * (I_f + self.i_h)
            den = kse + kpe + a0 * fl * self.C2 * N0 / self.lam + a0 * dfl * self.C2 * X
            v = num / den if den > 1e-12 * p.f_max / p.l_ce_opt else v_mtc
        delta = v * dt / self.lam
        self.advance(delta, dt)
        X, N0, self.i_h = self.sums()
        l_pred = l0 + v * dt
        if p.tendon == "rigid":
            l_new = l_next - p.resolved_l_t
        else:
            def fun(l):
                xi = (l - l_pred) / self.lam
                return _se(p, l_next - l) - a1 * _fl(p, l)[0] * self.C2 * (X + N0 * xi) - _pe(p, l)
            r0 = fun(l_pred)
            l_new = l_pred if abs(r0) <= 1e-12 * p.f_max else _root(fun, l_pred, 1e-12)
        self.shift((l_new - l_pred) / self.lam)
        self.a = a1
        self.v = (l_new - l0) / dt
        self.l = l_new
        self.roll()

    def outputs(self, l_mtc):
        p = self.prm
        fl, _ = _fl(p, self.l)
        X, N0, _ = self.sums()
        fce = self.a * fl * self.C2 * X
        fpe = _pe(p, self.l)
        fse = fce + fpe if p.tendon == "rigid" else _se(p, l_mtc - self.l)
        return fse, fce, fpe, fse, self.l, self.v, self.a, self.a * fl * self.C2 * N0 / self.lam


# ---- Hill -------------------------------------------------------------------------------------
def _fv(prm: HillParams, v, vmax):
    if not prm.force_velocity:
        return 1.0
    if v <= -vmax:
        return 0.0
    if v <= 0:
        return prm.v_sh * (vmax + v) / (prm.v_sh * vmax - v)
    k = prm.v_sh * prm.v_shl * vmax
    return (k + prm.v_ml * v) / (k + v)


class _Hill:
    def __init__(self, prm: HillParams, l_mtc: float, a: float):
        self.prm = prm
        self.a = a
        self.v = 0.0
        if prm.tendon == "rigid":
            self.l = l_mtc - prm.resolved_l_t
        else:
            fun = lambda l: _se(prm, l_mtc - l) - _pe(prm, l) - self.fce(a, l, 0.0)
            self.l = _root(fun, l_mtc - prm.resolved_l_se_slack, 1e-9)

    def fce(self, a, l, v):
        p = self.prm
        afl = max(a * _fl(p, l)[0], p.a_min)
        vmax = p.resolved_v_vm * (1 - p.v_er * (1 - afl))
        return p.f_max * afl * _fv(p, v, vmax)

    def step(self, l_next, v_mtc, u, is_act, dt):
        p = self.prm
        a = u if is_act else _act(p, self.a, u, dt)
        self.a = a
        if p.tendon == "rigid":
            self.l = l_next - p.resolved_l_t
            self.v = v_mtc
            return
        l_old = self.l
        quasi = not p.force_velocity
        fun = lambda l: _se(p, l_next - l) - _pe(p, l) - self.fce(a, l, 0.0 if quasi else (l - l_old) / dt)
        self.l = _root(fun, l_old, 1e-10)
        self.v = (self.l - l_old) / dt

    def outputs(self, l_mtc):
        p = self.prm
        fce = self.fce(self.a, self.l, self.v)
        fpe = _pe(p, self.l)
        fse = fce + fpe if p.tendon == "rigid" else _se(p, l_mtc - self.l)
        return fse, fce, fpe, fse, self.l, self.v, self.a, float("nan")


class _ELEMENTS:
    """The scalar element functions above, for the huxley_dm reference (:mod:`.reference_dm`)."""
    fl, se, kse, pe, kpe = staticmethod(_fl), staticmethod(_se), staticmethod(_kse), staticmethod(_pe), staticmethod(_kpe)
    act, root = staticmethod(_act), staticmethod(_root)


class _HillSrs(_Hill):
    """Hill_expanded plus De Groote's SRS spring, written with the spring's anchor (the CE length
    at which it is unstrained) instead of the kernel's state. Onset variant: the anchor stays at the
    onset's CE length and the stretch beyond it is clipped to [0, delta l_ce_opt]; turnover variant:
    over a step the anchor relaxes toward the new CE length by exp(-dt/tau) and is then held within
    [l - delta l_ce_opt, l]."""

    def __init__(self, prm: HillSrsParams, l_mtc: float, a: float):
        super().__init__(prm, l_mtc, a)
        self.anchor = self.l

    def _anchor_at(self, l, dt):
        p = self.prm
        if p.srs_reference == "onset":  # De Groote's: the anchor stays at the onset length
            return self.anchor
        c = math.exp(-dt / p.srs_tau)
        return min(max(c * self.anchor + (1.0 - c) * l, l - p.srs_range * p.l_ce_opt), l)

    def f_srs(self, a, l, anchor):
        p = self.prm
        stretch = min(max(l - anchor, 0.0), p.srs_range * p.l_ce_opt)
        return p.srs_gamma * p.f_max * a * _fl(p, l)[0] * stretch / p.l_ce_opt

    def step(self, l_next, v_mtc, u, is_act, dt):
        p = self.prm
        a = u if is_act else _act(p, self.a, u, dt)
        self.a = a
        l_old = self.l
        if p.tendon == "rigid":
            self.l = l_next - p.resolved_l_t
            self.v = v_mtc
        else:
            quasi = not p.force_velocity
            fun = lambda l: (_se(p, l_next - l) - _pe(p, l) - self.fce(a, l, 0.0 if quasi else (l - l_old) / dt)
                             - self.f_srs(a, l, self._anchor_at(l, dt)))
            self.l = _root(fun, l_old, 1e-10)
            self.v = (self.l - l_old) / dt
        self.anchor = self._anchor_at(self.l, dt)

    def outputs(self, l_mtc):
        p = self.prm
        fce = self.fce(self.a, self.l, self.v) + self.f_srs(self.a, self.l, self.anchor)
        fpe = _pe(p, self.l)
        fse = fce + fpe if p.tendon == "rigid" else _se(p, l_mtc - self.l)
        return fse, fce, fpe, fse, self.l, self.v, self.a, float("nan")


def simulate_reference(muscle: Muscle, t, l_mtc, *, excitation=None, activation=None,
                       srs_onset=None) -> SimResult:
    """Same contract as :func:`musclesim.muscles.simulate`; slow. ``stiffness`` is NaN for Hill."""
    t = np.asarray(t, float)
    l = np.asarray(l_mtc, float)
    is_act = activation is not None
    u = np.broadcast_to(np.asarray(activation if is_act else excitation, float), t.shape).astype(float)
    prm = muscle.params
    if isinstance(prm, HuxleyDMParams):
        m = HuxDM(prm, l[0], u[0], _ELEMENTS)
    elif isinstance(prm, HuxleyThesisParams):
        m = _HuxThesis(prm, l[0], u[0])
    elif isinstance(prm, HillSrsParams):
        m = _HillSrs(prm, l[0], u[0])
    else:
        m = _Hux(prm, l[0], u[0]) if isinstance(prm, HuxleyParams) else _Hill(prm, l[0], u[0])
    rows = [m.outputs(l[0])]
    onset = (float(srs_onset) if srs_onset is not None and isinstance(m, _HillSrs) and prm.srs_reference == "onset"
             else None)  # the turnover variant has no reference to fix
    for k in range(len(t) - 1):
        if onset is not None and t[k] >= onset - 1e-12 * max(1.0, abs(t[-1])):
            m.anchor, onset = m.l, None  # the stretch onset: the spring is unstrained now
            rows[k] = m.outputs(l[k])
        dt = t[k + 1] - t[k]
        m.step(l[k + 1], (l[k + 1] - l[k]) / dt, u[k + 1] if is_act else u[k], is_act, dt)
        rows.append(m.outputs(l[k + 1]))
    o = np.array(rows)
    return SimResult(muscle=muscle.kind, t=t, l_mtc=l, excitation=np.full(len(t), np.nan) if is_act else u,
                     activation=o[:, 6], force=o[:, 0], f_ce=o[:, 1], f_pe=o[:, 2], f_se=o[:, 3], l_ce=o[:, 4],
                     v_ce=o[:, 5], stiffness=o[:, 7])
