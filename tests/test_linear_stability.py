"""The horizon-independent stability verdict (musclesim/experiments/linear_stability.py), tested on
systems whose eigenvalues and stability threshold are known in closed form."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from musclesim.experiments.exp2 import stable_thresholds
from musclesim.experiments.linear_stability import (LinearSearch, LinearSpec, PlainMujoco, era, identify,
                                                    linear_threshold, modes)

# an inverted pendulum (point mass M at height L above a hinge) with a torsional spring K and a
# damper B: I q'' + B q' + (K - M G L) q = 0, stable exactly when K > M G L
M, L, G, B, R = 1.5, 0.4, 9.81, 0.8, 0.01
I = M * L * L + 0.4 * M * R * R
K_STAR = M * G * L


def _pendulum(k: float) -> PlainMujoco:
    xml = f"""<mujoco><option timestep="0.001" integrator="RK4" gravity="0 0 -{G}"/>
    <worldbody><body><joint type="hinge" axis="0 1 0" stiffness="{k}" damping="{B}"/>
    <geom type="sphere" size="{R}" pos="0 0 {L}" mass="{M}"/></body></worldbody></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    return PlainMujoco(m, mujoco.MjData(m))


def _closed(k: float) -> complex:
    return max(np.roots([I, B, k - K_STAR]), key=lambda z: z.real)


@pytest.mark.parametrize("k", [2.0, 5.0, 5.8, 6.0, 20.0])
def test_pendulum_eigenvalues_match_the_closed_form(k):
    res = identify(_pendulum(k), [0], [0], LinearSpec(horizon=2.0))
    want = _closed(k)
    assert res["growth_rate_per_s"] == pytest.approx(want.real, rel=1e-5, abs=1e-6)
    assert res["stable"] == (k > K_STAR)
    if abs(want.imag) > 0:
        assert res["period_s"] == pytest.approx(2 * math.pi / abs(want.imag), rel=1e-5)
    else:
        assert res["period_s"] is None


def test_a_slow_divergence_is_found_from_a_short_horizon():
    # e-folding ~ 90 s: a 10 s band criterion would pass it; a 2 s response identifies it
    k = K_STAR - 0.011 * B
    want = _closed(k).real
    assert 60 < 1 / want < 150
    res = identify(_pendulum(k), [0], [0], LinearSpec(horizon=2.0))
    assert not res["stable"]
    assert res["efold_s"] == pytest.approx(1 / want, rel=1e-3)


def test_threshold_search_finds_m_g_l():
    k_max = 20.0
    res = linear_threshold(lambda e: identify(_pendulum(k_max * e), [0], [0], LinearSpec(horizon=2.0)),
                           start=1.0 / k_max, tolerance=0.005, guess=6.1 / k_max)
    lo, hi = res["bracket"]
    assert hi - lo <= 0.005 + 1e-12
    assert lo * k_max <= K_STAR <= hi * k_max
    assert len(res["evaluated"]) <= 6


def test_era_recovers_two_modes():
    dt = 0.01
    lam = [complex(-0.3, 4.0), complex(-0.3, -4.0), complex(0.05, 0.0)]
    k = np.arange(200)
    h = np.stack([np.real(2 * np.exp(lam[0] * k * dt)) + 0.5 * np.exp(lam[2].real * k * dt),
                  np.imag(np.exp(lam[0] * k * dt)) - 0.2 * np.exp(lam[2].real * k * dt)], axis=1)
    got = era(h, dt)["lambda"]
    assert len(got) == 3
    assert got[0] == pytest.approx(0.05, abs=1e-8)
    assert sorted(got[1:], key=lambda z: z.imag)[1] == pytest.approx(lam[0], abs=1e-8)
    v = modes(got, 1e-3)
    assert not v["stable"] and v["efold_s"] == pytest.approx(20.0, rel=1e-6) and v["period_s"] is None


def _fake(e_star: float):
    # growth rate linear in e, zero at e_star
    return lambda e: {"stable": 0.3 * (e_star - e) < -1e-3, "growth_rate_per_s": 0.3 * (e_star - e)}


def test_search_stops_where_the_simulation_threshold_is_linearly_stable():
    res = linear_threshold(_fake(0.3), start=0.5, tolerance=0.005)
    assert res["linear_threshold"] == 0.5 and len(res["evaluated"]) == 1


def test_search_lifts_a_false_positive_and_reports_none():
    res = linear_threshold(_fake(0.4843), start=0.449, tolerance=0.005, guess=0.4866)
    lo, hi = res["bracket"]
    assert lo < 0.4843 + 1e-3 / 0.3 <= hi and hi - lo <= 0.005
    none = linear_threshold(_fake(1.5), start=0.6, tolerance=0.005, guess=0.7)
    assert none["linear_threshold"] is None and [e for e, _ in none["evaluated"]] == [0.6, 0.7, 1.0]


def test_stable_thresholds_classify_each_case():
    mk = lambda thr, pts: {"linear_threshold": thr, "evaluated": [[e, {"stable": s, "growth_rate_per_s": g,  # noqa: E731
                                                                      "efold_s": 1 / g if g > 0 else None,
                                                                      "decay_time_s": -1 / g if g < 0 else None,
                                                                      "period_s": None}] for e, s, g in pts]}
    mx = {"a": {"fp": 0.449, "ok": 0.3, "none": None, "slow": None}}
    lin = {"a/fp": mk(0.4866, [(0.449, False, 1 / 23.0), (0.4866, True, -0.01)]),
           "a/ok": mk(0.3, [(0.3, True, -0.5)]),
           "a/none": mk(None, [(1.0, False, 2.0)]),
           "a/slow": mk(1.0, [(1.0, True, -0.01)])}
    st, ver = stable_thresholds(mx, lin, 10.0)
    assert st["a"] == {"fp": 0.4866, "ok": 0.3, "none": None, "slow": None}
    assert ver["a"]["fp"]["agreement"] == "false_positive"
    assert "e-folding 23 s" in ver["a"]["fp"]["text"] and "10 s criterion cannot see it" in ver["a"]["fp"]["text"]
    assert [ver["a"][r]["agreement"] for r in ("ok", "none", "slow")] == ["agree", "none", "slow_decay"]
