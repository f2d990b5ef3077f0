"""``hill_srs``: Hill_expanded plus De Groote et al. (2017)'s short-range stiffness element.

Closed forms of the element (rigid tendon, prescribed activation, so that the CE length is given
and hill_srs's CE force minus Hill_expanded's is F_SRS exactly): the isometric SRS stiffness
gamma F_max a F_L / l_ce_opt, the force held at the critical stretch (the stiffness fades beyond
it), no push in shortening; De Groote's formulation (the default, ``srs_reference = "onset"``): a
held stretch keeps its force, the force follows the stretch since the onset back down (no slip, no
ratchet), the onset can be set later (``simulate(srs_onset=...)``, ``Event(srs_onset=True)``); the
turnover variant: relaxation with tau, recovery of the range after a hold, re-attachment at a shorter
length. The kernel against the independent NumPy reference is in tests/test_kernels_vs_reference.py.
"""

import math

import numpy as np
import pytest

from musclesim.muscles import KINDS, HillSrsParams, create, simulate
from musclesim.muscles import kernels as K

RIGID = dict(tendon="rigid", parallel_element=False, f_max=900.0)
TURN = dict(srs_reference="turnover")
A = 0.6
L0 = 0.32


def _fl(m, l_ce):
    p = m.params
    return math.exp(-((l_ce - p.l_ce_opt) / p.fl_width) ** 2)


def _srs_force(t, l, onset=None, **kw):
    """F_SRS(t): hill_srs's CE force minus Hill_expanded's on the same CE-length path."""
    s = simulate(create("hill_srs", **RIGID, **kw), t, l, activation=np.full_like(t, A), srs_onset=onset)
    h = simulate(create("hill_expanded", **RIGID), t, l, activation=np.full_like(t, A))
    assert np.array_equal(s.l_ce, h.l_ce)
    return s, s.f_ce - h.f_ce


def test_kind_everywhere_in_the_muscle_layer():
    assert "hill_srs" in KINDS
    m = create("hill_srs")
    assert m.kind_id == K.KIND_HILL_SRS and m.state_size == 4 and m.p.size == K.N_P_HILL_SRS
    assert isinstance(m.params, HillSrsParams)
    # the Hill part of the packed vector is Hill_expanded's, slot for slot
    assert np.array_equal(m.p[:K.N_P_HILL], create("hill_expanded").p)
    with pytest.raises(ValueError, match="srs_tau"):
        create("hill_srs", srs_tau=0.0)
    with pytest.raises(ValueError, match="srs_range"):
        create("hill_srs", srs_range=-1e-3)
    with pytest.raises(ValueError, match="srs_reference = 'fixed': allowed values are onset, turnover"):
        create("hill_srs", srs_reference="fixed")
    assert create("hill_srs").params.srs_reference == "onset"  # the default: De Groote's formulation
    assert m.p[K.P_SRS_ONSET] == 1.0 and create("hill_srs", **TURN).p[K.P_SRS_ONSET] == 0.0


@pytest.mark.parametrize("tendon", ["rigid", "compliant"])
def test_isometric_srs_stiffness_is_gamma_active_force_over_lopt(tendon):
    kw = dict(f_max=900.0, tendon=tendon)
    s, h = create("hill_srs", **kw), create("hill_expanded", **kw)
    xs, xh = s.initial_state(L0, A), h.initial_state(L0, A)
    assert xs[K.S_LCE] == xh[K.S_LCE] and xs[K.S_SRS_X] == 0.0  # same equilibrium, unstrained element
    os_, oh = s.evaluate(xs, L0), h.evaluate(xh, L0)
    assert os_[K.OUT_FORCE] == oh[K.OUT_FORCE]
    k = 280.0 * 900.0 * A * _fl(s, xs[K.S_LCE]) / s.params.l_ce_opt
    assert os_[K.OUT_STIFF] - oh[K.OUT_STIFF] == pytest.approx(k, rel=1e-12)


def test_turnover_quick_stretch_within_range_gives_k_times_stretch():
    dt = 1e-6
    t = np.arange(0.0, 5e-6, dt)
    m = create("hill_srs", **RIGID, **TURN)
    d = 0.5 * m.params.srs_range * m.params.l_ce_opt
    l = np.where(t >= dt, L0 + d, L0)
    s, f = _srs_force(t, l, **TURN)
    c = math.exp(-dt / m.params.srs_tau)
    g = 280.0 * 900.0 * A
    assert f[0] == 0.0
    for n in range(1, t.size):  # the stretch at step 1, then held: c^n of it left
        assert f[n] == pytest.approx(g * _fl(m, s.l_ce[n]) * c ** n * d / m.params.l_ce_opt, rel=1e-12)


def test_turnover_beyond_the_range_the_force_no_longer_rises_then_fades_and_the_range_recovers():
    dt = 1e-4
    t = np.arange(0.0, 0.2, dt)
    m = create("hill_srs", **RIGID, **TURN)
    p = m.params
    rng, tau, lopt = p.srs_range, p.srs_tau, p.l_ce_opt
    # three quick stretches of 1.5 x the range in one step each (at 1, 2, 3), hold, then at
    # step 1001 (0.1 s later) a second stretch of half the range
    l = L0 + lopt * rng * (0.5 * np.clip(np.arange(t.size), 0, 3) + 0.5 * (np.arange(t.size) >= 1001))
    s, f = _srs_force(t, l, **TURN)
    g = 280.0 * 900.0 * A
    c = math.exp(-dt / tau)
    fl = np.array([_fl(m, x) for x in s.l_ce])
    # steps 1..3: the strain would be 0.5, ~1.0, ~1.5 x range; held at the range from step 2 on
    assert f[1] == pytest.approx(g * fl[1] * c * 0.5 * rng, rel=1e-12)
    assert f[2] == pytest.approx(g * fl[2] * min(c * (c * 0.5 + 0.5), 1.0) * rng, rel=1e-12)
    assert f[3] == pytest.approx(g * fl[3] * rng, rel=1e-12)  # at the critical stretch: the plateau
    # hold: the force fades with tau exactly (c^n per step)
    for n in (10, 300, 997):
        assert f[3 + n] == pytest.approx(g * fl[3 + n] * rng * c ** n, rel=1e-9)
    # the range has recovered: the second stretch adds k * (its size) on top of what is left
    x_left = rng * c ** 997
    assert f[1001] == pytest.approx(g * fl[1001] * c * (x_left + 0.5 * rng), rel=1e-9)
    assert f[1001] - f[1000] > 0.45 * g * fl[1001] * rng


def test_turnover_shortening_gives_no_push_and_the_element_reattaches_at_the_shorter_length():
    dt = 1e-6
    t = np.arange(0.0, 6e-6, dt)
    m = create("hill_srs", **RIGID, **TURN)
    d = 0.4 * m.params.srs_range * m.params.l_ce_opt
    # release by 2d at step 1, stretch back by d at step 2
    l = L0 + np.array([0.0, -2 * d, -d, -d, -d, -d])
    s, f = _srs_force(t, l, **TURN)
    c = math.exp(-dt / m.params.srs_tau)
    assert f[1] == 0.0
    assert f[2] == pytest.approx(280.0 * 900.0 * A * _fl(m, s.l_ce[2]) * c * d / m.params.l_ce_opt, rel=1e-12)


def test_turnover_slow_ramp_is_a_maxwell_element():
    """Within the range a constant-velocity stretch gives F_SRS = k v tau (1 - exp(-t / tau)) as
    dt -> 0 (the spring in series with its turnover)."""
    dt = 1e-5
    t = np.arange(0.0, 0.1, dt)
    v = 0.01  # m/s: v tau = 0.35 mm < the range (1.52 mm)
    s, f = _srs_force(t, L0 + v * t, **TURN)
    m = create("hill_srs", **RIGID, **TURN)
    k = 280.0 * 900.0 * A * np.array([_fl(m, x) for x in s.l_ce]) / m.params.l_ce_opt
    tau = m.params.srs_tau
    expected = k * v * tau * (1.0 - np.exp(-t / tau))
    assert np.max(np.abs(f - expected)) <= 2e-3 * np.max(expected)


def test_onset_held_stretch_keeps_its_force_and_follows_the_length_back_without_slip():
    """De Groote's formulation: F_SRS = k (l - l_onset) within the range, k delta beyond it, a function
    of the stretch since the onset alone: no fade, no slip of the reference, nothing below the onset."""
    dt = 1e-4
    m = create("hill_srs", **RIGID)
    p = m.params
    d = p.srs_range * p.l_ce_opt
    # steps: +0.5 d (held 500 steps), +1.5 d (beyond the range), back to +0.5 d, to -1.0 d, to +0.25 d
    x = np.concatenate([[0.0], np.full(500, 0.5), np.full(100, 1.5), np.full(100, 0.5), np.full(100, -1.0),
                        np.full(100, 0.25)])
    t = np.arange(x.size) * dt
    s, f = _srs_force(t, L0 + d * x)
    g = 280.0 * 900.0 * A / p.l_ce_opt
    fl = np.array([_fl(m, v) for v in s.l_ce])
    want = g * fl * np.clip(x, 0.0, 1.0) * d
    np.testing.assert_allclose(f, want, rtol=1e-12, atol=1e-9)
    assert f[500] == pytest.approx(f[1], rel=1e-3)   # held 50 ms: the force stays (turnover would keep 24 %)
    assert f[650] == pytest.approx(g * fl[650] * 0.5 * d, rel=1e-12)  # back within the range: no slip
    assert f[850] == pytest.approx(g * fl[850] * 0.25 * d, rel=1e-12)  # after a release: the onset's reference


def test_onset_can_be_set_later_and_the_stretch_before_it_does_not_count():
    dt = 1e-4
    m = create("hill_srs", **RIGID)
    d = m.params.srs_range * m.params.l_ce_opt
    x = np.concatenate([[0.0], np.full(9, 0.8), np.full(10, 1.1)])   # stretch, onset at step 8, stretch 0.3 d
    t = np.arange(x.size) * dt
    s, f = _srs_force(t, L0 + d * x, onset=8 * dt)
    g = 280.0 * 900.0 * A / m.params.l_ce_opt
    assert f[5] == pytest.approx(g * _fl(m, s.l_ce[5]) * 0.8 * d, rel=1e-12)
    assert f[8] == 0.0 and f[9] == 0.0                              # from the onset: unstrained
    assert f[15] == pytest.approx(g * _fl(m, s.l_ce[15]) * 0.3 * d, rel=1e-9)
    # the turnover variant has no fixed reference and other kinds no element: srs_onset changes nothing
    for h in (create("hill_expanded", **RIGID), create("hill_srs", **RIGID, **TURN)):
        a = simulate(h, t, L0 + d * x, activation=np.full_like(t, A))
        b = simulate(h, t, L0 + d * x, activation=np.full_like(t, A), srs_onset=8 * dt)
        assert np.array_equal(a.force, b.force)


def test_no_activation_no_srs_and_gamma_zero_is_hill_expanded():
    t = np.arange(0.0, 0.05, 1e-4)
    l = L0 + 0.01 * np.sin(60 * t)
    for kw in (dict(srs_gamma=0.0), {}):
        u = np.full_like(t, A if kw else 0.0)
        a = simulate(create("hill_srs", **kw), t, l, activation=u)
        b = simulate(create("hill_expanded"), t, l, activation=u)
        np.testing.assert_allclose(a.force, b.force, rtol=0, atol=1e-12)


def test_mujoco_binding_runs_hill_srs_and_takes_its_parameters():
    """The binding dispatches hill_srs through the native callback; per-muscle overrides reach the
    SRS element (a stiffer element: a different force once the arm moves)."""
    from musclesim.sim import Simulation

    forces = []
    for gamma in (280.0, 0.0):
        sim = Simulation.load("arm_1dof_ball", kind="hill_srs", activation=0.3,
                              overrides={"m1": {"srs_gamma": gamma}, "m2": {"srs_gamma": gamma}})
        try:
            assert {b.kind for b in sim.muscles.muscles} == {"hill_srs"}
            assert list(sim.muscles.kind_ids) == [K.KIND_HILL_SRS] * 2
            sim.set_excitation([0.3, 0.3])
            sim.data.qvel[0] = 0.5  # a kick: one muscle is stretched, the other shortens
            sim.step(100)  # 25 ms
            sim.sync()
            f = sim.output("force")
            assert np.all(np.isfinite(f)) and np.all(f > 0)
            forces.append(f.copy())
        finally:
            sim.close()
    # the stretched muscle pulls harder with the element (the shortened one: no push, the same)
    assert np.max(forces[0] - forces[1]) > 1.0


def test_srs_compare_reads_exp2_and_exp3_results_and_ignores_other_shapes():
    from musclesim.experiments import srs_compare

    mx = {"huxley": {"hp": 0.4, "hn": None}, "hill_expanded": {"hp": 0.5, "hn": None},
          "hill_srs": {"hp": 0.3, "hn": 0.9}}
    c = srs_compare.exp2({"min_excitation": mx})
    assert c["stable_regions"]["hill_srs"] == ["hp", "hn"] and not c["same_regions_as_huxley"]
    assert c["hill_srs_over_huxley"] == {"hp": pytest.approx(0.75), "hn": None}
    assert c["pct_less_than_hill_expanded"]["hill_srs"]["hp"] == pytest.approx(40.0)
    assert srs_compare.exp2({"min_excitation": {"huxley": {}}}) is None
    opt = {m: {"cost": v} for m, v in (("huxley", 2.0), ("hill_expanded", 4.0), ("hill_srs", 3.0))}
    rob = {"huxley": {"a": 0.5}, "hill_expanded": {"a": 0.2}, "hill_srs": {"a": 0.1}}
    c = srs_compare.exp3({"optimum": opt, "robustness_summary": rob})
    assert c["cost_hill_srs_over_huxley"] == 1.5 and c["hill_srs_more_robust_than_huxley"] == {"a": True}
    assert srs_compare.exp3({"optimum": {"huxley": [1, 2]}}) is None       # another shape: nothing
    assert "hill_srs 3" in srs_compare.notes({"scenario": "exp3", "results": {"optimum": opt}})
    assert srs_compare.notes({"scenario": "exp1a", "results": {}}) == ""


def test_simulation_srs_onset_unstrains_the_element_and_updates_the_outputs():
    """``Event(srs_onset=True)`` / ``Simulation.srs_onset()``: the stretched muscle's element force
    (k times its stretch since the start) is gone from its CE force; the element state is 0 (the MTC
    force, the tendon's, moves at the next step)."""
    from musclesim.sim import Event, Simulation, rollout

    sim = Simulation.load("arm_1dof_ball", kind="hill_srs", activation=0.3)
    try:
        sim.set_excitation([0.3, 0.3])
        rollout(sim, 0.02, events=[Event(0.0, dqvel={sim.model.joint(0).name: 0.5})], record=False)
        sim.sync()
        before = sim.output("f_ce")
        s_off = sim.muscles.s_off
        x = [sim._s[s_off[i] + K.S_SRS_X] for i in range(2)]
        assert max(x) > 0 > min(x)  # one stretched since the start, one shortened
        sim.srs_onset()
        after = sim.output("f_ce")
        i, j = int(np.argmax(x)), int(np.argmin(x))
        assert sim._s[s_off[i] + K.S_SRS_X] == 0.0 and before[i] - after[i] > 1.0  # its SRS force is gone
        assert after[j] == before[j]  # the shortened one had none
        # the same through an event, at the end of a rollout
        dt = float(sim.model.opt.timestep)
        rollout(sim, 10 * dt, excitation=0.3, record=False)
        assert sim._s[s_off[i] + K.S_SRS_X] != 0.0
        rollout(sim, 10 * dt, events=[Event(float(sim.data.time) + 10 * dt, srs_onset=True)], record=False)
        assert sim._s[s_off[i] + K.S_SRS_X] == 0.0
    finally:
        sim.close()
