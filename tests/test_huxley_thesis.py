"""``huxley_thesis``: the Huxley model with the thesis's numerics (random bins, forward Euler, no drift
correction) against closed forms, its invariants and the NumPy reference (tests/test_kernels_vs_reference.py
covers a random protocol; here the cases that exercise the scheme's own mechanisms)."""

from __future__ import annotations

import numpy as np
import pytest

from musclesim.muscles import create, simulate
from musclesim.muscles.analytic import huxley_force_velocity, huxley_isometric_stiffness
from musclesim.muscles.reference import simulate_reference

BARE = dict(tendon="rigid", parallel_element=False, force_length=False)


def test_isometric_state_is_a_fixed_point():
    """n0 = f1/(f1+g1) on (0, h] is the steady state of dn/dt = f - (f+g) n, and v = 0 keeps the
    positions: forward Euler leaves the isometric state exactly where it is."""
    m = create("huxley_thesis", f_max=900.0)
    t = np.arange(0.0, 0.2, 1e-4)
    r = simulate(m, t, np.full_like(t, 0.32), activation=1.0)
    assert np.max(np.abs(r.force - r.force[0])) <= 1e-9 * 900.0
    assert abs(r.f_se[-1] - r.f_ce[-1] - r.f_pe[-1]) <= 1e-9 * 900.0


def test_short_range_stiffness_of_random_bins():
    """Isometric CE stiffness a F_L C2 trapz(n0)/lambda -> 2 a F_max/(lambda h); the random positions
    and the trapezoid rule (15 000 bins) leave 0.03 % (seed 0)."""
    m = create("huxley_thesis", **BARE)
    k = m.evaluate(m.initial_state(0.32, 1.0), 0.32)[7]
    k_closed = huxley_isometric_stiffness(m.params, 1.0)
    assert abs(k / k_closed - 1) < 1e-3


@pytest.mark.parametrize("v", [-0.08, -0.008, 0.008, 0.08])
def test_steady_force_velocity_against_closed_form(v):
    """Constant CE velocity, rigid tendon: the force settles on Huxley's closed-form steady state to
    within the scheme's error (measured 2e-4 - 8e-4 at dt = 0.1 ms, 15 000 bins; huxley: < 1e-4)."""
    m = create("huxley_thesis", **BARE)
    T = 0.3 if abs(v) > 0.01 else 1.5
    t = np.arange(0.0, T, 1e-4)
    r = simulate(m, t, 3.0 + v * t, activation=1.0)
    tail = r.force[int(0.8 * t.size):]
    assert np.max(np.abs(tail / huxley_force_velocity(m.params, v) - 1)) < 2e-3


def test_wrapping_bins_match_reference():
    """A long shortening moves the population by 3.4 h: bins leave the window at -2h and re-enter
    at 4h unbound, the ascending order rotates; the kernel's bookkeeping equals the reference's
    argsort/np.trapezoid to rounding."""
    m = create("huxley_thesis", n_bins=600, seed=5)
    t = np.arange(0.0, 0.3, 1e-4)
    l = 0.32 - 0.1 * np.clip(t - 0.1, 0.0, None)
    a = simulate(m, t, l, excitation=np.ones_like(t))
    b = simulate_reference(m, t, l, excitation=np.ones_like(t))
    for name in ("force", "f_ce", "l_ce", "stiffness"):
        x, y = getattr(a, name), getattr(b, name)
        assert np.max(np.abs(x - y)) <= 1e-9 * np.max(np.abs(y)), name


def test_drift_without_correction_is_not_a_step_size_error():
    """From a slack tendon at zero activation (Exp 1's start) the first active Euler step shortens
    the CE by about lambda X/N, past the length where the tendon takes the load: F_SE - F_CE - F_PE
    jumps and stays. Halving the step changes the offset by < 1 % (v_CE ~ 1/dt in that step);
    huxley, whose corrector restores the equilibrium every step, has none."""
    offsets = []
    for dt in (1e-4, 5e-5):
        t = np.arange(0.0, 0.4, dt)
        u = (t >= 0.1).astype(float)
        r = simulate(create("huxley_thesis"), t, np.full_like(t, 0.32), excitation=u)
        offsets.append(r.f_se[-1] - r.f_ce[-1] - r.f_pe[-1])
    assert offsets[0] > 0.5  # N, with f_max = 1 N
    assert abs(offsets[1] / offsets[0] - 1) < 0.01
    t = np.arange(0.0, 0.4, 1e-4)
    r = simulate(create("huxley"), t, np.full_like(t, 0.32), excitation=(t >= 0.1).astype(float))
    assert abs(r.f_se[-1] - r.f_ce[-1] - r.f_pe[-1]) < 1e-9


def test_seed_and_bins_validated():
    with pytest.raises(ValueError, match="seed"):
        create("huxley_thesis", seed=1.5)
    with pytest.raises(ValueError, match="seed"):
        create("huxley_thesis", seed=-1)
    a = create("huxley_thesis", n_bins=600, seed=1).p
    b = create("huxley_thesis", n_bins=600, seed=2).p
    assert not np.array_equal(a, b) and np.array_equal(a, create("huxley_thesis", n_bins=600, seed=1).p)
