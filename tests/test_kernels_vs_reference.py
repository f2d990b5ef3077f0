"""The numba fast path against the slow pure-NumPy reference on a random protocol."""

import numpy as np
import pytest

from musclesim.muscles import create, simulate
from musclesim.muscles.reference import simulate_reference


def random_protocol(seed, T=0.25, dt=1e-4):
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, T, dt)
    seg = 100
    nseg = int(np.ceil(t.size / seg))
    v = np.repeat(rng.uniform(-0.1, 0.1, nseg), seg)[: t.size]
    l = 0.32 + np.concatenate([[0.0], np.cumsum(v[:-1] * dt)])
    u = np.repeat(rng.uniform(0.0, 1.0, nseg), seg)[: t.size]
    return t, l, u


CASES = [
    ("huxley", dict(n_bins=60)),
    ("huxley", dict(n_bins=60, tendon="rigid")),
    ("huxley", dict(n_bins=120, se_curve="exponential", l_pe_slack=0.25)),
    ("hill_expanded", {}),
    ("hill_expanded", dict(force_velocity=False)),
    ("hill_simple", {}),
    ("huxley_thesis", dict(n_bins=600)),
    ("huxley_thesis", dict(n_bins=600, tendon="rigid", seed=3)),
    ("huxley_dm", {}),
    ("huxley_dm", dict(tendon="rigid", se_curve="exponential")),
    ("hill_srs", {}),
    ("hill_srs", dict(tendon="rigid", parallel_element=False, srs_tau=0.005, srs_reference="turnover")),
    ("hill_srs", dict(srs_reference="turnover")),
    ("hill_srs", dict(force_velocity=False, srs_range=0.02)),
]


@pytest.mark.parametrize("kind,kw", CASES)
def test_fast_equals_reference(kind, kw):
    t, l, u = random_protocol(7)
    m = create(kind, **kw)
    a = simulate(m, t, l, excitation=u)
    b = simulate_reference(m, t, l, excitation=u)
    for name in ["force", "f_ce", "f_pe", "f_se", "l_ce", "activation"]:
        x, y = getattr(a, name), getattr(b, name)
        scale = max(np.max(np.abs(y)), 1e-12)
        assert np.max(np.abs(x - y)) <= 1e-10 * scale, f"{name}: {np.max(np.abs(x - y)) / scale:.2e}"
    # v_ce is a difference quotient of l_ce (amplifies rounding by l/dt): checked to 1e-8
    scale = np.max(np.abs(b.v_ce))
    assert np.max(np.abs(a.v_ce - b.v_ce)) <= 1e-8 * scale
    assert np.abs(a.force).max() > 0.1  # the protocol does load the muscle


@pytest.mark.parametrize("ref", ["onset", "turnover"])
def test_hill_srs_onset_set_mid_run_equals_reference(ref):
    """``simulate(srs_onset=...)`` against the reference's anchor reset at the same sample."""
    t, l, u = random_protocol(11)
    m = create("hill_srs", srs_reference=ref)
    a = simulate(m, t, l, excitation=u, srs_onset=0.1234)
    b = simulate_reference(m, t, l, excitation=u, srs_onset=0.1234)
    for name in ["force", "f_ce", "l_ce"]:
        x, y = getattr(a, name), getattr(b, name)
        assert np.max(np.abs(x - y)) <= 1e-10 * max(np.max(np.abs(y)), 1e-12), name
