"""Slow pure-NumPy/SciPy reference of the muscle models, used only by the tests.

It implements the same equations as :mod:`.kernels` in the most obvious way -- an ``exp`` per bin
and per region piece, SciPy's ``brentq`` for every scalar equation, no active-range bookkeeping,
no recurrences -- so that the fast path can be checked against it (``tests/test_kernels_vs_reference.py``).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from .model import Muscle, SimResult
from .params import HillParams, HuxleyParams

__all__ = ["simulate_reference"]


def _fl(prm, l):
    if not prm.force_length:
        return 1.0, 0.0
    d = (l - prm.l_ce_opt) / prm.fl_width
    f = math.exp(-d * d)
    return f, -2.0 * d / prm.fl_width * f


def _se(prm, l_se):
    from .model import thelen_toe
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
    from .model import thelen_toe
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


# ---- Huxley -----------------------------------------------------------------------------------
class _Hux:
    def __init__(self, prm: HuxleyParams, l_mtc: float, a: float):
        self.prm = prm
        self.N = int(prm.n_bins)
        self.dx = 6 * prm.h / self.N
        self.c = prm.f1 / (prm.f1 + prm.g1)
        self.lam = prm.lam
        self.x = -2 * prm.h + (np.arange(self.N) + 0.5) * self.dx
        self.n = np.where((self.x >= 0) & (self.x <= prm.h), self.c, 0.0)
        self.C2 = prm.f_max / (np.sum(self.x * self.n) * self.dx)
        self.a = a
        if prm.tendon == "rigid":
            self.l = l_mtc - prm.resolved_l_t
        else:
            X = np.sum(self.x * self.n) * self.dx
            fun = lambda l: _se(prm, l_mtc - l) - a * _fl(prm, l)[0] * self.C2 * X - _pe(prm, l)
            l_hi = l_mtc - prm.resolved_l_se_slack
            self.l = l_hi if fun(l_hi) == 0.0 else _root(fun, l_hi, 1e-9)
        self.v = 0.0
        self.i_fh = None

    def rates(self, x):
        p = self.prm
        h = p.h
        f = np.where((x >= 0) & (x <= h), p.f1 * x / h, 0.0)
        g = np.where(x < 0, p.g2, np.where(x <= h, p.g1 * x / h, p.g1 * x / h + p.g3 * (x / h - 1)))
        return f, g

    def sums(self):
        f, g = self.rates(self.x)
        X = np.sum(self.x * self.n) * self.dx
        N0 = np.sum(self.n) * self.dx
        I_f = np.sum(self.x * f) * self.dx
        I_H = -np.sum(self.x * (f + g) * self.n) * self.dx
        return X, N0, I_f, I_H

    def advance(self, delta, dt):
        """Exact reaction along x(t) = x + delta t / dt, piece by piece between 0 and h."""
        h = self.prm.h
        xa = self.x
        xb = xa + delta
        n = self.n.copy()
        bps = np.array([0.0, h])
        # times (fractions of dt) where each bin crosses 0 and h during the step
        if delta != 0.0:
            fr = (bps[None, :] - xa[:, None]) / delta
            fr = np.where((fr > 0) & (fr < 1), fr, np.nan)
        else:
            fr = np.full((self.N, 2), np.nan)
        cuts = np.sort(np.concatenate([np.zeros((self.N, 1)), fr, np.ones((self.N, 1))], axis=1), axis=1)
        for j in range(cuts.shape[1] - 1):
            t0 = cuts[:, j]
            t1 = cuts[:, j + 1]
            ok = np.isfinite(t0) & np.isfinite(t1) & (t1 > t0)
            xm = xa + delta * 0.5 * (np.nan_to_num(t0) + np.nan_to_num(t1))
            f, g = self.rates(xm)
            r = f + g
            ss = np.divide(f, r, out=np.zeros_like(r), where=r > 0)
            tau = (np.nan_to_num(t1) - np.nan_to_num(t0)) * dt
            new = ss + (n - ss) * np.exp(-r * tau)
            n = np.where(ok, new, n)
        # bins of exactly zero value in decay regions stay zero; tiny values are cut like the kernel
        decay = (xb < 0) | (xb > h)
        n = np.where(decay & (n < 1e-16 * self.c), 0.0, n)
        self.n = n
        self.x = xb

    def roll(self):
        ref = -2 * self.prm.h + 0.5 * self.dx
        k = int(math.floor((self.x[0] - ref) / self.dx + 0.5))
        if k > 0:
            self.n = np.concatenate([np.zeros(k), self.n[:-k]])
        elif k < 0:
            self.n = np.concatenate([self.n[-k:], np.zeros(-k)])
        self.x = self.x - k * self.dx

    def step(self, l_next, v_mtc, u, is_act, dt):
        p = self.prm
        a0 = self.a
        a1 = u if is_act else _act(p, a0, u, dt)
        l0 = self.l
        X, N0, _, _ = self.sums()
        # like the kernel, the predictor's I_f and I_H are those evaluated after the previous
        # step's transport, before its O(dt^2) correction shift
        I_f, I_H = self.i_fh if self.i_fh is not None else self.sums()[2:]
        if p.tendon == "rigid":
            v = v_mtc
        else:
            fl, dfl = _fl(p, l0)
            kse = _kse(p, l_next - v_mtc * dt - l0)
            kpe = _kpe(p, l0)
            num = kse * v_mtc - (a1 - a0) / dt * fl * self.C2 * X - a0 * fl * self.C2 * (I_f + I_H)
            den = kse + kpe + a0 * fl * self.C2 * N0 / self.lam + a0 * dfl * self.C2 * X
            v = num / den if den > 1e-12 * p.f_max / p.l_ce_opt else v_mtc
        delta = v * dt / self.lam
        self.advance(delta, dt)
        self.i_fh = self.sums()[2:]
        X = np.sum(self.x * self.n) * self.dx
        N0 = np.sum(self.n) * self.dx
        l_pred = l0 + v * dt
        if p.tendon == "rigid":
            l_new = l_next - p.resolved_l_t
        else:
            def fun(l):
                xi = (l - l_pred) / self.lam
                return _se(p, l_next - l) - a1 * _fl(p, l)[0] * self.C2 * (X + N0 * xi) - _pe(p, l)
            r0 = fun(l_pred)
            l_new = l_pred if abs(r0) <= 1e-13 * p.f_max else _root(fun, l_pred, 1e-12)
        self.x = self.x + (l_new - l_pred) / self.lam
        self.a = a1
        self.v = (l_new - l0) / dt
        self.l = l_new
        self.roll()

    def outputs(self, l_mtc):
        p = self.prm
        fl, _ = _fl(p, self.l)
        X = np.sum(self.x * self.n) * self.dx
        N0 = np.sum(self.n) * self.dx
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
        afl = max(self.a * _fl(p, self.l)[0], p.a_min)
        return fse, fce, fpe, fse, self.l, self.v, self.a, float("nan")


def simulate_reference(muscle: Muscle, t, l_mtc, *, excitation=None, activation=None) -> SimResult:
    """Same contract as :func:`musclesim.muscles.simulate`; slow. ``stiffness`` is NaN for Hill."""
    t = np.asarray(t, float)
    l = np.asarray(l_mtc, float)
    is_act = activation is not None
    u = np.broadcast_to(np.asarray(activation if is_act else excitation, float), t.shape).astype(float)
    prm = muscle.params
    m = _Hux(prm, l[0], u[0]) if isinstance(prm, HuxleyParams) else _Hill(prm, l[0], u[0])
    rows = [m.outputs(l[0])]
    for k in range(len(t) - 1):
        dt = t[k + 1] - t[k]
        m.step(l[k + 1], (l[k + 1] - l[k]) / dt, u[k + 1] if is_act else u[k], is_act, dt)
        rows.append(m.outputs(l[k + 1]))
    o = np.array(rows)
    return SimResult(muscle=muscle.kind, t=t, l_mtc=l, excitation=np.full(len(t), np.nan) if is_act else u,
                     activation=o[:, 6], force=o[:, 0], f_ce=o[:, 1], f_pe=o[:, 2], f_se=o[:, 3], l_ce=o[:, 4],
                     v_ce=o[:, 5], stiffness=o[:, 7])
