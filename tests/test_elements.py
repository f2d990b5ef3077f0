"""Tendon, parallel element, Hill force-velocity and activation against closed forms."""

import math

import numpy as np
import pytest

from musclesim.muscles import create, simulate, thelen_toe
from musclesim.muscles import kernels as K


@pytest.mark.parametrize("strain", [0.04, 0.06, 0.01])
def test_thelen_tendon_continuous_at_toe_and_fmax_at_strain(strain):
    m = create("huxley", se_strain=strain, f_max=2000.0)
    p = m.p
    slack = m.params.resolved_l_se_slack
    eps_toe, k_lin = thelen_toe(0.33, 3.0, strain)
    # OpenSim's Thelen2003 closed form for k_toe = 3, F_toe = 0.33: eps_toe = 99 e0 e^3 / (166 e^3 - 67)
    e3 = math.exp(3.0)
    assert eps_toe == pytest.approx(99 * strain * e3 / (166 * e3 - 67), rel=1e-12)
    assert k_lin == pytest.approx(0.67 / (strain - eps_toe), rel=1e-12)
    l_toe = slack * (1 + eps_toe)
    d = 1e-12 * slack
    f_lo, k_lo = K.series_element(p, l_toe - d)
    f_hi, k_hi = K.series_element(p, l_toe + d)
    # no jump in force (the difference is the slope times the gap), no jump in slope
    assert abs(f_hi - f_lo) <= 1.001 * k_lo * 2 * d
    assert f_lo == pytest.approx(2000.0 * 0.33, rel=1e-9)
    assert k_lo == pytest.approx(k_hi, rel=1e-6)
    assert K.series_element(p, slack * (1 + strain))[0] == pytest.approx(2000.0, rel=1e-12)
    assert K.series_element(p, slack * 0.999) == (0.0, 0.0)


def test_tendon_stiffness_is_the_derivative():
    m = create("hill_expanded", se_curve="exponential")
    slack = m.params.resolved_l_se_slack
    for eps in [0.01, 0.03, 0.059]:
        l = slack * (1 + eps)
        f, k = K.series_element(m.p, l)
        h = 1e-9
        fd = (K.series_element(m.p, l + h)[0] - K.series_element(m.p, l - h)[0]) / (2 * h)
        assert k == pytest.approx(fd, rel=1e-5)
    assert K.series_element(m.p, slack * 1.06)[0] == pytest.approx(1.0, rel=1e-12)


def test_parallel_element_fmax_at_its_strain():
    m = create("huxley")
    slack = m.params.resolved_l_pe_slack
    assert K.parallel_element(m.p, slack * 1.6)[0] == pytest.approx(1.0, rel=1e-12)
    assert K.parallel_element(m.p, slack)[0] == 0.0
    off = create("huxley", parallel_element=False)
    assert K.parallel_element(off.p, slack * 1.6) == (0.0, 0.0)


@pytest.mark.parametrize("afl", [1.0, 0.5, 0.05])
def test_hill_force_velocity_inverse_round_trip(afl):
    m = create("hill_expanded")
    vmax = K.hill_vmax(m.p, afl)
    assert vmax == pytest.approx(6 * 0.26716 * (1 - 0.5 * (1 - afl)))
    for v in np.concatenate([np.linspace(-0.999 * vmax, 0, 50), np.geomspace(1e-6, 50 * vmax, 50)]):
        f, _ = K.hill_fv(m.p, v, vmax)
        v2 = K.hill_fv_inverse(m.p, f, vmax)
        assert abs(v2 - v) <= 1e-9 * max(abs(v), 1e-3), (v, f, v2)
    assert K.hill_fv(m.p, 0.0, vmax)[0] == 1.0
    assert K.hill_fv(m.p, -vmax, vmax)[0] == 0.0
    assert K.hill_fv(m.p, 1e9, vmax)[0] == pytest.approx(1.3, rel=1e-6)  # -> V_ml


def test_hill_simple_equals_closed_form():
    m = create("hill_simple")
    prm = m.params
    t = np.arange(0.0, 0.2, 1e-4)
    l_mtc = 0.32 + 0.02 * np.sin(2 * np.pi * 3 * t)
    a = 0.3 + 0.6 * t / t[-1]
    r = simulate(m, t, l_mtc, activation=a)
    l_ce = l_mtc - prm.resolved_l_se_slack
    v = np.concatenate([[0.0], np.diff(l_mtc) / np.diff(t)])
    fl = np.exp(-((l_ce - prm.l_ce_opt) / prm.fl_width) ** 2)
    vmax = 6 * prm.l_ce_opt * (1 - 0.5 * (1 - a * fl))
    k = 0.3 * 0.23 * vmax
    fv = np.where(v <= 0, 0.3 * (vmax + v) / (0.3 * vmax - v), (k + 1.3 * v) / (k + v))
    np.testing.assert_allclose(r.force, a * fl * fv * prm.f_max, rtol=1e-12)
    np.testing.assert_allclose(r.l_ce, l_ce, rtol=1e-14)
    np.testing.assert_allclose(r.f_pe, 0.0)


def test_activation_first_order_closed_form():
    m = create("hill_simple")
    t = np.arange(0.0, 0.6, 1e-4)
    u = ((t >= 0.1) & (t < 0.3)).astype(float)
    r = simulate(m, t, np.full_like(t, 0.32), excitation=u)
    a = r.activation
    assert a.min() >= 0.0 and a.max() <= 1.0
    on = (t > 0.1) & (t <= 0.3)
    assert np.all(np.diff(a[on]) > 0)  # monotone rise under the step
    off = t > 0.3 + 1e-9
    assert np.all(np.diff(a[off]) < 0)
    # exact solution of da/dt = (u - a)/tau with zero-order-hold excitation
    i_rise = np.searchsorted(t, 0.1 + 0.04 - 1e-12)
    assert a[i_rise] == pytest.approx(1 - math.exp(-1), rel=1e-9)  # 63 % after t_act = 40 ms
    a_top = 1 - math.exp(-0.2 / 0.04)
    i_fall = np.searchsorted(t, 0.3 + 0.07 - 1e-12)
    assert a[i_fall] == pytest.approx(a_top * math.exp(-1), rel=1e-9)  # 1/e after t_deact = 70 ms


def test_prescribed_activation_is_used_as_is():
    m = create("huxley", n_bins=120)
    t = np.arange(0.0, 0.01, 1e-4)
    a = np.linspace(0.2, 0.7, t.size)
    r = simulate(m, t, np.full_like(t, 0.32), activation=a)
    np.testing.assert_allclose(r.activation, a)
    assert np.all(np.isnan(r.excitation))
