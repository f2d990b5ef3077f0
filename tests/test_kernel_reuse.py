"""The kernels' shortcuts give the numbers of the long way, bit for bit.

* ``hill_step`` writes its outputs from the CE-length solve's last residual evaluation where that
  was at the new length (``_hill_root``'s ``at``); ``hill_evaluate`` on the new state must give the
  same outputs exactly.
* The engine plugin hands ``huxley_speed``'s predicted velocity to ``huxley_step_at`` where it takes
  one sub-step; that must be ``huxley_step`` exactly.
* ``_huxley_roll`` shifts the window's active bins with a block move (``memops.move``/``zero``);
  that must be the element loops it replaced.

The protocol moves the muscle through activation rise and fall and through stretch and shortening
fast enough (80 mm/s) to load both sides of the force-velocity relation. Where the solve ends
elsewhere (its bracketing fallback) ``hill_step`` calls ``hill_evaluate`` itself.
"""

import numpy as np
import pytest

from musclesim.muscles import create
from musclesim.muscles import kernels as K
from musclesim.muscles.hill import _hill_advance, hill_evaluate, hill_step
from musclesim.muscles.huxley import huxley_speed, huxley_step, huxley_step_at, huxley_step_with
from musclesim.muscles.srs import NO_SRS


def _protocol(dt, l0):
    t = np.arange(0.0, 0.6, dt)
    u = ((t > 0.05) & (t < 0.4)).astype(float) * (0.3 + 0.7 * (t > 0.2))
    v = 0.08 * np.sin(2 * np.pi * 6 * t) * (t > 0.1)     # up to 80 mm/s each way
    l = l0 + np.concatenate([[0.0], np.cumsum(v[:-1] * dt)])
    return t, l, v, u


@pytest.mark.parametrize("kw", [{}, dict(force_velocity=False), dict(force_length=False),
                                dict(se_curve="exponential")])
def test_hill_step_outputs_equal_a_fresh_evaluation(kw):
    m = create("hill_expanded", **kw)
    dt = 2.5e-4
    t, l, v, u = _protocol(dt, 0.32)
    s = m.initial_state(l[0], 0.0)
    out = np.empty(K.N_OUT)
    ref = np.empty(K.N_OUT)
    reused = 0
    for k in range(1, len(t)):
        probe = s.copy()
        at, _ev = _hill_advance(m.p, probe, l[k], v[k], u[k], False, dt, NO_SRS)
        reused += bool(at)
        hill_step(m.p, s, l[k], v[k], u[k], False, dt, out)
        assert np.array_equal(probe, s)  # the probe took the step hill_step took
        hill_evaluate(m.p, s, l[k], ref)
        assert np.array_equal(out, ref), (k, out - ref)
    assert reused > 0.9 * (len(t) - 1)  # the shortcut is the common case, not a dead branch


def test_hill_step_rigid_tendon_takes_the_long_way():
    m = create("hill_simple")
    s = m.initial_state(0.32, 0.5)
    at, _ev = _hill_advance(m.p, s.copy(), 0.321, 0.01, 0.5, False, 2.5e-4, NO_SRS)
    assert not at


@pytest.mark.parametrize("kw", [{}, dict(force_length=False, parallel_element=False)])
def test_huxley_step_at_with_the_predicted_velocity_is_huxley_step(kw):
    m = create("huxley", **kw)
    dt = 2.5e-4
    t, l, v, u = _protocol(dt, 0.32)
    a = m.initial_state(l[0], 0.0)
    b = a.copy()
    oa = np.empty(K.N_OUT)
    ob = np.empty(K.N_OUT)
    for k in range(1, len(t)):
        huxley_step(m.p, a, l[k], v[k], u[k], False, dt, oa)
        before = b.copy()
        vp = huxley_speed(m.p, b, l[k], v[k], u[k], dt)
        assert np.array_equal(before, b, equal_nan=True)  # the prediction changes nothing
        if k == 1:  # and at another dt (the sub-steps' cache holds dt) neither
            huxley_speed(m.p, b, l[k], v[k], u[k], 4 * dt)
            assert np.array_equal(before, b, equal_nan=True)
        nb = int(m.p[K.P_NB])  # the state's own tables (huxley_transport.own_tables), as views
        huxley_step_at(m.p, b, b[K.S_DT:K.S_DT + 1], b[K.S_N + nb:K.S_N + 3 * nb], l[k], u[k], dt, vp, ob)
        assert np.array_equal(a, b, equal_nan=True) and np.array_equal(oa, ob), k
    assert oa[K.OUT_FORCE] > 0.0


def test_huxley_muscles_sharing_one_power_table_step_as_with_their_own():
    """The engine plugin keeps one copy of the transport's power tables (which depend on the rates,
    the grid and dt only) for all muscles of a rate set: two muscles at different lengths and
    excitations stepped in turn with one shared table, whose dt changes between them (the table is
    rebuilt on each change), give their own-table steps bit for bit."""
    m = create("huxley")
    nb = int(m.p[K.P_NB])
    shared = np.zeros(1 + 2 * nb)
    key, tab = shared[:1], shared[1:]
    runs = []
    for l0, scale, dts in ((0.32, 1.0, (2.5e-4, 5e-4)), (0.31, 0.5, (5e-4, 5e-4))):
        t, l, v, u = _protocol(2.5e-4, l0)
        runs.append((m.initial_state(l[0], 0.0), l, v, u * scale, dts))
    own = [(r[0].copy(), np.empty(K.N_OUT)) for r in runs]
    with_shared = [(r[0].copy(), np.empty(K.N_OUT)) for r in runs]
    for k in range(1, len(runs[0][1])):
        for (s0, l, v, u, dts), (a, oa), (b, ob) in zip(runs, own, with_shared):
            dt = dts[k % 2]
            huxley_step(m.p, a, l[k], v[k], u[k], False, dt, oa)
            huxley_step_with(m.p, b, key, tab, l[k], v[k], u[k], False, dt, ob)
            core = np.r_[0:K.S_DT, K.S_DT + 1:K.S_N + nb]  # the state less its own tables and their key
            assert np.array_equal(a[core], b[core], equal_nan=True) and np.array_equal(oa, ob), k
    assert np.array_equal(tab, own[1][0][K.S_N + nb:])  # the last table built, for 5e-4 s
    assert own[0][1][K.OUT_FORCE] > 0.0


@pytest.mark.parametrize("shift", [1, 3, 40, -1, -3, -40])
@pytest.mark.parametrize("span", [(150, 450), (0, 30), (570, 600), (0, 600)])
def test_huxley_window_roll_moves_the_bins_as_the_element_loop_did(shift, span):
    """``_huxley_roll`` shifts the active bins with memops.move/zero; the element loops it replaced
    (written out here) give the same array and range."""
    from musclesim.muscles.huxley import _huxley_roll
    from musclesim.muscles.layout import P_DX, P_NB, S_HI, S_LO, S_N, S_X0

    m = create("huxley")
    s = m.initial_state(0.32, 1.0)
    nb = int(m.p[P_NB])
    lo, hi = span
    rng = np.random.default_rng(abs(shift) + lo)
    s[S_N:S_N + nb] = 0.0
    s[S_N + lo:S_N + hi] = rng.random(hi - lo) + 0.1
    s[S_LO], s[S_HI] = lo, hi
    ref = s.copy()
    s[S_X0] += shift * m.p[P_DX]
    ref[S_X0] = s[S_X0]
    _huxley_roll(m.p, s)
    # the reference: the old loops
    n = ref[S_N:S_N + nb]
    k = shift
    if k > 0:
        new_lo, new_hi = min(lo + k, nb), min(hi + k, nb)
        for i in range(new_hi - 1, new_lo - 1, -1):
            n[i] = n[i - k]
        for i in range(lo, min(new_lo, hi)):
            n[i] = 0.0
    else:
        new_lo, new_hi = max(lo + k, 0), max(hi + k, 0)
        for i in range(new_lo, new_hi):
            n[i] = n[i - k]
        for i in range(max(new_hi, lo), hi):
            n[i] = 0.0
    assert np.array_equal(s[S_N:S_N + nb], n)
    assert (s[S_LO], s[S_HI]) == (new_lo, new_hi)
    assert s[S_N:S_N + nb].sum() > 0 or new_hi == new_lo
