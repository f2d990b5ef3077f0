"""Huxley CE against the closed-form Huxley (1957) steady state and the short-range stiffness."""

import numpy as np
import pytest

from musclesim.muscles import create, simulate
from musclesim.muscles.analytic import huxley_force_velocity, huxley_isometric_stiffness

VELOCITIES = [-0.8, -0.08, -0.008, 0.008, 0.08, 0.8]  # CE velocity, m/s (+ = lengthening)


@pytest.fixture(scope="module")
def bare_ce():
    # CE alone: rigid tendon, no PE, F_L off, activation 1; default grid, l_ce_opt = 0.26716 m
    return create("huxley", tendon="rigid", parallel_element=False, force_length=False)


@pytest.mark.parametrize("v", VELOCITIES)
def test_steady_state_force_matches_closed_form(bare_ce, v):
    m = bare_ce
    assert m.params.l_ce_opt == pytest.approx(0.26716)
    u = v / m.params.lam  # cross-bridge velocity
    # long enough for the window [-2h, 4h] to be swept: the state is then exactly steady
    T = min(4.0, max(0.1, 8 * m.params.h / abs(u)))
    t = np.arange(0.0, T, 1e-4)
    r = simulate(m, t, 3.0 + v * t, activation=1.0)
    ref = huxley_force_velocity(m.params, v)
    # the moving grid makes the discrete steady state periodic with the passage of one bin:
    # check the worst instant over the last passage, not an average
    dx = 6 * m.params.h / m.params.n_bins
    last = int(np.ceil(dx / abs(u) / 1e-4)) + 1
    err = np.max(np.abs(r.force[-last:] - ref)) / ref
    assert err < 1e-3, f"v = {v} m/s: worst relative error {err:.2e} over the last bin passage"


def test_closed_form_is_a_force_velocity_curve(bare_ce):
    # independent sanity of the reference: monotone, 1 at v = 0, lower when shortening
    f = [huxley_force_velocity(bare_ce.params, v) for v in VELOCITIES]
    assert np.all(np.diff(f) > 0)
    assert huxley_force_velocity(bare_ce.params, 1e-12) == pytest.approx(1.0, rel=1e-6)


@pytest.mark.parametrize("a", [1.0, 0.4])
def test_isometric_short_range_stiffness(a):
    m = create("huxley", tendon="rigid", parallel_element=False, force_length=False)
    t = np.arange(0.0, 0.01, 1e-4)
    r = simulate(m, t, np.full_like(t, 0.32), activation=a)
    k_closed = 2 * a * m.params.f_max / (m.params.lam * m.params.h)
    assert huxley_isometric_stiffness(m.params, a) == pytest.approx(k_closed)
    assert r.stiffness[-1] == pytest.approx(k_closed, rel=1e-2)
    # and it is the real slope: a quick 1 um stretch raises the force by k * dl
    t2 = np.arange(0.0, 2e-4 + 1e-12, 1e-5)
    r2 = simulate(m, t2, 0.32 + 1e-6 * (t2 / t2[-1]), activation=a)
    dF = r2.force[-1] - r2.force[0]
    assert dF / 1e-6 == pytest.approx(k_closed, rel=2e-2)
