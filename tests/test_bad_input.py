"""Bad input raises ValueError naming what is wrong."""

import numpy as np
import pytest

from musclesim.muscles import create, simulate


@pytest.mark.parametrize("kind,kw,match", [
    ("huxley", dict(f_max=0.0), r"f_max = 0.0 N: allowed range is \(0, inf\)"),
    ("huxley", dict(f_max=-3.0), "f_max"),
    ("huxley", dict(h=-1e-8), r"HuxleyParams\.h = -1e-08"),
    ("huxley", dict(f1=0.0), "f1"),
    ("huxley", dict(g2=-5.0), "g2"),
    ("huxley", dict(l_ce_opt=0.0), "l_ce_opt"),
    ("huxley", dict(l_se_slack=-0.1), "l_se_slack"),
    ("huxley", dict(n_bins=30), "n_bins = 30"),
    ("huxley", dict(n_bins=601), "multiple of 6"),
    ("huxley", dict(f_max=float("nan")), "must be finite"),
    ("hill_expanded", dict(v_ml=0.9), "v_ml"),
    ("hill_expanded", dict(tendon="elastic"), "tendon = 'elastic'"),
    ("hill_simple", dict(t_act=0.0), "t_act"),
    ("huxley", dict(force_velocity=False), "unknown parameter"),
])
def test_bad_parameters(kind, kw, match):
    with pytest.raises(ValueError, match=match):
        create(kind, **kw)


def test_unknown_kind_lists_valid():
    with pytest.raises(ValueError, match="huxley, hill_expanded, hill_simple"):
        create("zajac")


@pytest.fixture
def m():
    return create("hill_simple")


def test_nan_and_inf_inputs(m):
    t = np.arange(0.0, 0.01, 1e-4)
    l = np.full_like(t, 0.32)
    l_bad = l.copy()
    l_bad[5] = np.nan
    with pytest.raises(ValueError, match=r"l_mtc\[5\] = nan"):
        simulate(m, t, l_bad, excitation=1.0)
    u = np.ones_like(t)
    u[3] = np.inf
    with pytest.raises(ValueError, match=r"excitation\[3\] = inf"):
        simulate(m, t, l, excitation=u)
    t_bad = t.copy()
    t_bad[2] = np.nan
    with pytest.raises(ValueError, match=r"t\[2\]"):
        simulate(m, t_bad, l, excitation=1.0)


def test_shapes_order_and_ranges(m):
    t = np.arange(0.0, 0.01, 1e-4)
    l = np.full_like(t, 0.32)
    with pytest.raises(ValueError, match="does not match len"):
        simulate(m, t, l[:-1], excitation=1.0)
    with pytest.raises(ValueError, match="excitation: length 3"):
        simulate(m, t, l, excitation=[1, 1, 1])
    t2 = t.copy()
    t2[4] = t2[3]
    with pytest.raises(ValueError, match="strictly increasing"):
        simulate(m, t2, l, excitation=1.0)
    with pytest.raises(ValueError, match="exactly one of"):
        simulate(m, t, l)
    with pytest.raises(ValueError, match="exactly one of"):
        simulate(m, t, l, excitation=1.0, activation=1.0)
    with pytest.raises(ValueError, match=r"activation\[0\] = 1.5: allowed range is \[0.0, 1.0\]"):
        simulate(m, t, l, activation=1.5)
    with pytest.raises(ValueError, match=r"l_mtc\[0\] = -0.32"):
        simulate(m, t, -l, excitation=1.0)
