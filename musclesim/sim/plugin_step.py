"""The muscle half of the engine plugins: ``compute`` and ``advance`` with the muscle kernels.

:mod:`.plugin_native`'s small callbacks jump here (the addresses are set when the first plugin
instance is initialised, so that registering the plugins loads no kernel). The step rule and the
layouts are described there. One ``compute`` does one of three things:

* after ``reset`` (``Q_INIT == 0``): build the isometric state at the current actuator length and
  ``initial_activation``, and hold its force;
* after a completed ``mj_step`` (``Q_PEND != 0``, set by :func:`advance`): advance the muscle over
  the step, in ``substeps`` equal sub-steps with the MTC length and velocity linear between the
  previous and the new values (:func:`substep`), excitation ``ctrl`` clamped to [0, 1];
* otherwise (RK4 stages 2-4, ``mj_forward``): nothing new.

and always writes ``actuator_force = -F``. A non-finite output freezes the muscle (force held) and
sets ``Q_ERR``; ``musclesim.sim.plugin.check`` raises it.

**Slack.** A muscle's state needs an MTC longer than the tendon's slack length (a rigid tendon's
length), :attr:`musclesim.muscles.Muscle.min_l_mtc`: shorter, the contractile element would have
a negative length. A joint can drive a muscle there (MyoSuite's interossei under random excitation);
the tendon then buckles and carries nothing. While the MTC is no longer than that (``Q_SLACK``
= 1): the force and every force output are 0, the CE length and velocity 0, and the activation
follows the excitation by the shared first-order dynamics (exact over the step), so that it is
right when the muscle takes up again. The first step that finds the MTC longer again builds the
isometric state at that length and the current activation (as at ``reset``). There the CE length
is at most the MTC's excess over the slack length, far below the force-length curve's support, so
the force takes up from about 0 (``tests/test_sim_plugin.py`` measures the step). The callback
path (:class:`musclesim.sim.Simulation`, for the bundled models, which never come near it) has no
slack state: it refuses such a length at load and stops on the non-finite values it gives later.
"""

from __future__ import annotations

import math

import numpy as np

from numba import carray, cfunc, njit, types

from musclesim.muscles import kernels as K
from musclesim.muscles.hill import hill_step_trbdf2
from musclesim.muscles.huxley import huxley_speed, huxley_step_at, huxley_step_with
from musclesim.muscles.huxley_transport import tables_fit
from musclesim.muscles.jit import kernel
from musclesim.muscles.jitcache import maintain_beside

from . import cptr
from . import plugin_native as P
from .cptr import addr, f64p, i32p, i64p

# numba keys this module's cache on this file only; its entries go when the kernels, the layouts of
# plugin_native or the intrinsics it calls change (recorded here, run before numba next compiles or loads)
maintain_beside(__file__, extra=(P.__file__, cptr.__file__))

__all__ = ["substep", "entry_points", "QUANTITIES"]

assert K.N_OUT <= P.N_Q
#: the per-muscle values a user reads (:class:`musclesim.sim.plugin.MuscleView`): name -> slot
QUANTITIES = {"mtc_length": P.Q_L, "mtc_velocity": P.Q_V, "excitation": P.Q_U, "substeps": P.Q_NSUB,
              "error": P.Q_ERR, "slack": P.Q_SLACK, **{name: P.Q_OUT + i for i, name in enumerate(K.OUTPUT_NAMES)}}


@kernel
def substep(kind, integ, adaptive, p, s, key, tab, l0, l1, v0, v1, u, dt, n, out):
    """Advance muscle state ``s`` over ``dt`` in ``n`` equal sub-steps, the MTC length and velocity
    linear from (``l0``, ``v0``) to (``l1``, ``v1``); the last sub-step ends exactly at ``l1``. Each
    sub-step is the kind's own step (``integ == INTEG_OWN``, the callback path's; ``own_step``,
    with the derived tables ``key``, ``tab``) or TR-BDF2
    (``musclesim.muscles.hill.hill_step_trbdf2``, Hill_expanded). With TR-BDF2 and ``adaptive``
    (``substeps = auto``) a step whose local force error estimate exceeds ``TRBDF2_TOL`` F_max is
    taken again from its start with more sub-steps (the local error falls as h^3), until the
    estimate is met or the sub-steps reach ``TRBDF2_MAX_SUB`` times ``n``. Returns the sub-steps taken.
    (``np.bool_(False)``: a run-time bool, see "one compile per kernel" in :mod:`musclesim.muscles.kernels`.)"""
    if integ == P.INTEG_TRBDF2:
        a0, lce0, vce0 = s[K.S_ACT], s[K.S_LCE], s[K.S_VCE]
        est = _trbdf2_run(p, s, l0, l1, v0, v1, u, dt, n, out)
        tol = TRBDF2_TOL * p[K.P_FMAX]
        n_cap = n * TRBDF2_MAX_SUB
        while adaptive and est > tol and n < n_cap:
            grow = max(2, int(math.ceil((est / tol) ** (1.0 / 3.0))))
            s[K.S_ACT], s[K.S_LCE], s[K.S_VCE] = a0, lce0, vce0
            n = min(n * grow, n_cap)
            est = _trbdf2_run(p, s, l0, l1, v0, v1, u, dt, n, out)
        return n
    h = dt / n
    for k in range(1, n):
        w = k / n
        own_step(kind, p, s, key, tab, l0 + (l1 - l0) * w, v0 + (v1 - v0) * w, u, h, out)
    own_step(kind, p, s, key, tab, l1, v1, u, h, out)
    return n


@kernel(inline="always")
def own_step(kind, p, s, key, tab, l1, v1, u, dt, out):
    """The kind's own step (``kernels.step_any``, the callback path's), a Huxley muscle's with the
    power tables ``key``, ``tab`` of its rate set (``_tables``; its state block holds none)."""
    if kind == K.KIND_HUXLEY:
        huxley_step_with(p, s, key, tab, l1, v1, u, np.bool_(False), dt, out)
    else:
        K.step_any(kind, p, s, l1, v1, u, np.bool_(False), dt, out)


@njit(cache=True)
def _tables(rec, r, p, dt, n):
    """(key, tables) for ``n`` sub-steps of ``dt`` of the muscle of record ``rec`` (record words
    ``r``): a slot of its rate set's cache (plugin_native, ``R_TAB``) whose tables fit the sub-step
    (``huxley_transport.tables_fit``), else the next slot in turn, which the transport then
    rebuilds; empty views for a kind without tables."""
    if r[P.R_TAB] == 0:
        return carray(f64p(rec), (0,)), carray(f64p(rec), (0,))
    h = dt / n  # the sub-step, as substep computes it
    size = 1 + 2 * int(p[K.P_NB])
    g = rec + 8 * r[P.R_TAB]
    cache = f64p(g)
    slot = -1
    for k in range(P.TAB_SLOTS):
        if tables_fit(cache[1 + k * size], h):
            slot = k
            break
    if slot < 0:
        slot = int(cache[0]) % P.TAB_SLOTS
        cache[0] = float(slot + 1)
    at = g + 8 * (1 + slot * size)
    return carray(f64p(at), (1,)), carray(f64p(at + 8), (size - 1,))


#: TR-BDF2's local force error per MuJoCo step, in F_max, above which ``substeps = auto`` takes the
#: step again with more sub-steps (bench/bench_substeps_models.py measures what it gives)
TRBDF2_TOL = 3e-4
#: at most this many times the sub-steps of the first try
TRBDF2_MAX_SUB = 256
#: Huxley under ``substeps = auto``: the CE moves at most this many cross-bridge reaches (lambda h) per
#: sub-step, by the step's predicted velocity (``huxley.huxley_speed``); at most HUXLEY_MAX_SUB sub-steps
HUXLEY_REACH = 0.1
HUXLEY_MAX_SUB = 256


@kernel
def _trbdf2_run(p, s, l0, l1, v0, v1, u, dt, n, out):
    """``n`` TR-BDF2 sub-steps over ``dt``; returns the largest local force error estimate (N)."""
    h = dt / n
    la = l0
    est = 0.0
    for k in range(1, n):
        w = k / n
        lb = l0 + (l1 - l0) * w
        est = max(est, hill_step_trbdf2(p, s, la, lb, v0 + (v1 - v0) * w, u, h, out))
        la = lb
    return max(est, hill_step_trbdf2(p, s, la, l1, v1, u, h, out))


@njit(cache=True)  # carray views need numba's runtime (the kernels themselves do not)
def _update(q_addr, rec, alen_l, avel_l, u, dt):
    """Build (``Q_INIT == 0``) or advance (``Q_PEND != 0``) the muscle of record ``rec`` whose
    plugin_state block starts at ``q_addr``."""
    r = i64p(rec)
    fl = f64p(rec + 8 * P.R_N)
    p = carray(f64p(rec + 8 * (P.R_N + P.F_N)), (r[P.R_NP],))
    q = f64p(q_addr)
    s = carray(f64p(q_addr + 8 * P.Q_S), (r[P.R_NSTATE] - P.Q_S,))
    out = carray(f64p(q_addr + 8 * P.Q_OUT), (K.N_OUT,))
    kind = r[P.R_KIND]
    if q[P.Q_INIT] == 0.0:
        l = alen_l + fl[P.F_LOFF]
        q[P.Q_ERR] = 0.0
        if l > fl[P.F_MINL]:
            _isometric(kind, p, s, l, fl[P.F_A0], q, out)
        elif math.isfinite(l):
            s[K.S_ACT] = fl[P.F_A0]
            _slack(q, s, out)
        else:
            for j in range(K.N_OUT):
                out[j] = 0.0
            q[P.Q_HELD] = 0.0
            q[P.Q_ERR] = P.ERR_NONFINITE
        q[P.Q_L] = l
        q[P.Q_V] = avel_l
        q[P.Q_U] = fl[P.F_A0]
        q[P.Q_INIT] = 1.0
        q[P.Q_PEND] = 0.0
        return
    q[P.Q_PEND] = 0.0
    if q[P.Q_ERR] != 0.0:
        return
    l1 = alen_l + fl[P.F_LOFF]
    u = 0.0 if not u > 0.0 else (1.0 if u > 1.0 else u)  # NaN -> 0; MuJoCo's muscles clamp ctrl too
    n = r[P.R_SUB]
    if n <= 0:  # auto: the fewest equal sub-steps no longer than the kind's largest step
        # (dt <= largest step gives 1 without the division: the same n, x/y <= 1 for x <= y)
        n = 1 if dt <= fl[P.F_MAXDT] else max(1, int(math.ceil(dt / fl[P.F_MAXDT] * (1.0 - 1e-12))))
    if not l1 > fl[P.F_MINL]:
        if math.isfinite(l1):
            s[K.S_ACT] = K.activation_step(p, s[K.S_ACT], u, dt)
            _slack(q, s, out)
        else:
            q[P.Q_ERR] = P.ERR_NONFINITE
    elif q[P.Q_SLACK] != 0.0:  # taken up again: the isometric state here, at the current activation
        _isometric(kind, p, s, l1, s[K.S_ACT], q, out)
    else:
        predicted = False
        v_pred = 0.0
        if kind == K.KIND_HUXLEY and r[P.R_SUB] <= 0:
            # auto: also enough that the CE moves no more than HUXLEY_REACH cross-bridge reaches per sub-step
            v_pred = huxley_speed(p, s, l1, avel_l, u, dt)
            travel = abs(v_pred) * dt
            reach = HUXLEY_REACH * p[K.P_LAM] * p[K.P_H]
            if not travel <= 0.5 * reach:  # else travel / reach <= 0.5 < n: no division needed
                nv = travel / reach
                if nv > n:
                    n = min(int(math.ceil(nv)), HUXLEY_MAX_SUB)
            predicted = n == 1
        key, tab = _tables(rec, r, p, dt, n)
        if predicted:  # the one step is the one just predicted: hand it its velocity
            huxley_step_at(p, s, key, tab, l1, u, dt, v_pred, out)
        elif n == 1 and r[P.R_INTEG] == P.INTEG_OWN:  # substep's one own step, without its call
            own_step(kind, p, s, key, tab, l1, avel_l, u, dt, out)
        else:
            n = substep(kind, r[P.R_INTEG], r[P.R_SUB] <= 0, p, s, key, tab, q[P.Q_L], l1, q[P.Q_V], avel_l, u, dt,
                        n, out)
        ok = True
        for j in range(K.N_OUT):
            if not math.isfinite(out[j]):
                ok = False
        if ok:
            q[P.Q_HELD] = out[K.OUT_FORCE]
        else:
            q[P.Q_ERR] = P.ERR_NONFINITE
    q[P.Q_L] = l1
    q[P.Q_V] = avel_l
    q[P.Q_U] = u
    q[P.Q_NSUB] = n


@kernel
def _isometric(kind, p, s, l, a, q, out):
    """The muscle's isometric state at MTC length ``l`` and activation ``a`` (after ``reset``, and on
    take-up after slack), its outputs and the held force."""
    K.init_any(kind, p, s, l, a)
    K.evaluate_any(kind, p, s, l, out)
    q[P.Q_HELD] = out[K.OUT_FORCE]
    q[P.Q_SLACK] = 0.0


@kernel
def _slack(q, s, out):
    """A muscle whose MTC is no longer than its tendon's slack length (module docstring): nothing
    carried, the activation (``s[S_ACT]``, already advanced) reported."""
    for j in range(K.N_OUT):
        out[j] = 0.0
    out[K.OUT_ACT] = s[K.S_ACT]
    q[P.Q_HELD] = 0.0
    q[P.Q_SLACK] = 1.0


@kernel
def _joint_passive(jp, qpos):
    """Thesis eq. 2.45 (the spring part) at the current pose: the same arithmetic, in the same order,
    as the control callback's (``native._handle``), so both paths give the same torque bit for bit."""
    ang = 0.0
    for k in range(int(jp[P.J_NJ])):
        ang += qpos[int(jp[P.J_QADR + k])]
    dev = ang - jp[P.J_REST]
    mag = jp[P.J_SCALE] * (math.exp(jp[P.J_SHAPE] / jp[P.J_RANGE] * abs(dev)) - 1.0)
    return -mag if dev > 0 else mag


def _compute(m, d, instance, capability_bit):
    """An instance's ``compute``: per muscle, the common case (a later RK4 stage, an ``mj_forward``)
    reads two flags and writes the held force; :func:`_update` builds or advances the muscle. A
    ``musclesim.sensor`` instance (MuJoCo calls it at the sensor stage, after the forces) copies the
    plugin_state slots of its muscle into its sensor's ``sensordata``."""
    c = P.consts_ptr()
    m = addr(m)
    d = addr(d)
    buf = i64p(i64p(d + c[P.C_PDATA])[0])[instance]
    if buf == 0:  # an MjData whose plugins MuJoCo did not initialise (see _advance)
        return
    hdr = i64p(buf)
    if hdr[P.I_SENS] != 0:  # a musclesim.sensor instance, at the sensor stage: copy its muscle's values
        sb = i64p(buf + 8 * hdr[P.I_SENS])
        if sb[P.SB_SOFF] < 0:  # the first evaluation: the muscle's block, from its instance's records
            mbuf = i64p(i64p(d + c[P.C_PDATA])[0])[sb[P.SB_INST]]
            if mbuf == 0:
                return
            mh = i64p(mbuf)
            for k in range(mh[P.I_NM]):
                r = i64p(mbuf + 8 * mh[P.I_N + k])
                if r[P.R_ACT] == sb[P.SB_ACT]:
                    sb[P.SB_SOFF] = r[P.R_SOFF]
            if sb[P.SB_SOFF] < 0:
                return
        q = f64p(i64p(d + c[P.C_PSTATE])[0] + 8 * (i32p(i64p(m + c[P.C_STATEADR])[0])[sb[P.SB_INST]] + sb[P.SB_SOFF]))
        sd = f64p(i64p(d + c[P.C_SENSORDATA])[0])
        for k in range(sb[P.SB_N]):
            sd[sb[P.SB_ADR] + k] = q[sb[P.SB_SLOTS + k]]
        return
    base = i64p(d + c[P.C_PSTATE])[0] + 8 * i32p(i64p(m + c[P.C_STATEADR])[0])[instance]
    aforce = f64p(i64p(d + c[P.C_AFORCE])[0])
    for k in range(hdr[P.I_NM]):
        rec = buf + 8 * hdr[P.I_N + k]
        r = i64p(rec)
        act = r[P.R_ACT]
        if r[P.R_KIND] == P.KIND_JOINT_PASSIVE:
            aforce[act] = _joint_passive(f64p(rec + 8 * P.R_N), f64p(i64p(d + c[P.C_QPOS])[0]))
            continue
        q_addr = base + 8 * r[P.R_SOFF]
        q = f64p(q_addr)
        if q[P.Q_INIT] == 0.0 or q[P.Q_PEND] != 0.0:
            _update(q_addr, rec, f64p(i64p(d + c[P.C_ALEN])[0])[act], f64p(i64p(d + c[P.C_AVEL])[0])[act],
                    f64p(i64p(d + c[P.C_CTRL])[0])[act], f64p(m + c[P.C_TS])[0])
        aforce[act] = -q[P.Q_HELD]


def _advance(m, d, instance):
    """An instance's ``advance``: a step completed, the next ``compute`` advances its muscles."""
    c = P.consts_ptr()
    buf = i64p(i64p(addr(d) + c[P.C_PDATA])[0])[instance]
    if buf == 0:  # MuJoCo's compile-time lengthrange simulation steps an MjData without plugin init
        return
    hdr = i64p(buf)
    base = i64p(addr(d) + c[P.C_PSTATE])[0] + 8 * i32p(i64p(addr(m) + c[P.C_STATEADR])[0])[instance]
    for k in range(hdr[P.I_NM]):
        r = i64p(buf + 8 * hdr[P.I_N + k])
        if r[P.R_KIND] == P.KIND_JOINT_PASSIVE:
            continue
        q = f64p(base + 8 * r[P.R_SOFF])
        if q[P.Q_INIT] != 0.0:
            q[P.Q_PEND] = 1.0


_BUILT: dict = {}


def entry_points() -> tuple[int, int]:
    """Addresses of the compiled ``compute`` and ``advance`` (compiled once per machine, then loaded
    from numba's cache)."""
    if not _BUILT:
        _BUILT["compute"] = cfunc(types.void(types.voidptr, types.voidptr, types.int32, types.int32),
                                  cache=True)(_compute)
        _BUILT["advance"] = cfunc(types.void(types.voidptr, types.voidptr, types.int32), cache=True)(_advance)
    return _BUILT["compute"].address, _BUILT["advance"].address
