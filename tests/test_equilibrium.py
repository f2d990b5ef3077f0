"""F_SE = F_CE + F_PE throughout an Exp-1a protocol (thesis eq. 2.13/2.44)."""

import numpy as np
import pytest

from musclesim.muscles import create, simulate


def exp1a_protocol(dt=1e-4):
    # thesis 2.3.1: l_MTC 0.32 m, excitation 0 -> 1 at 0.5 s, 80 mm/s stretch and shortening for
    # 24 ms, then the slow 8 mm/s, 14 ms stretch; the exact timings of the full scenario are in
    # scenarios/exp1a.toml -- this test only needs the kinds of motion
    t = np.arange(0.0, 2.2, dt)
    v = np.zeros_like(t)
    v[(t >= 1.1) & (t < 1.124)] = 0.08
    v[(t >= 1.3) & (t < 1.324)] = -0.08
    v[(t >= 2.01) & (t < 2.024)] = 0.008
    l = 0.32 + np.concatenate([[0.0], np.cumsum(v[:-1] * dt)])
    return t, l, (t >= 0.5).astype(float)


@pytest.mark.parametrize("kind", ["huxley", "hill_expanded"])
def test_series_equals_contractile_plus_parallel_every_step(kind):
    t, l, u = exp1a_protocol()
    r = simulate(create(kind), t, l, excitation=u)
    gap = np.abs(r.f_se - (r.f_ce + r.f_pe))
    assert gap.max() <= 1e-3 * 1.0, f"worst |F_SE - F_CE - F_PE| = {gap.max():.2e} N at t = {t[gap.argmax()]:.4f} s"
    # and it is not trivially satisfied: the muscle is loaded and moving
    assert r.force.max() > 0.9
    assert np.abs(r.v_ce).max() > 0.01


@pytest.mark.parametrize("kind,kw", [
    ("huxley", {}),
    ("huxley", dict(force_length=False, parallel_element=False)),  # the wrist flexor's options
    ("huxley", dict(se_curve="exponential", l_pe_slack=0.25)),
    ("hill_expanded", {}),
    ("hill_expanded", dict(force_length=False, force_velocity=False)),
])
@pytest.mark.parametrize("a", [0.0, 0.3, 1.0])
def test_initial_state_is_the_isometric_equilibrium(kind, kw, a):
    m = create(kind, **kw)
    s = m.initial_state(0.32, a)
    out = m.evaluate(s, 0.32)
    fse, fce, fpe = out[3], out[1], out[2]
    assert abs(fse - fce - fpe) <= 1e-9
    if a > 0:
        assert fse > 0.25 * a  # loaded: the CE carries its isometric force through a stretched tendon
        if kind == "huxley" and not kw.get("force_length", True):
            assert fce == pytest.approx(a * 1.0, rel=1e-12)  # a F_max exactly on the aligned grid


def test_fast_length_step_is_split_into_substeps_and_stays_in_equilibrium():
    # a 2 mm step within one 0.1 ms sample: the cross-bridges move ~0.3-2 h in one step
    m = create("huxley", tendon="rigid", parallel_element=False, force_length=False)
    t = np.arange(0.0, 0.02, 1e-4)
    l = 0.32 + 0.004 * (t >= 0.01)
    r = simulate(m, t, l, activation=1.0)
    assert np.all(np.isfinite(r.force))
    # the population is shifted by 0.69 h within one step: the force jumps by the short-range
    # stiffness times the stretch (less the little detachment during the 0.1 ms step)
    k = np.searchsorted(t, 0.01)
    assert r.force[k - 1] == pytest.approx(1.0, rel=1e-9)
    srs = 2 * 1.0 / (m.params.lam * m.params.h)
    assert r.force[k] == pytest.approx(1.0 + srs * 0.004, rel=0.05)
    assert r.force[k + 1] < r.force[k]  # then the stretched bridges detach
    mc = create("huxley")
    rc = simulate(mc, t, l, activation=1.0)
    assert np.max(np.abs(rc.f_se - rc.f_ce - rc.f_pe)) <= 1e-9
