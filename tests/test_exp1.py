"""Experiment 1 protocols: the 1b stiffness/damping fit, the prescribed inputs, and the physics of the runs."""

from __future__ import annotations

import math

import numpy as np
import pytest

from musclesim.experiments import base, exp1a, exp1b, registry
from musclesim.experiments.fit import fit_kb, segment_bounds, segment_increments

VELOCITIES = [0.0020, 0.0024, 0.0028, 0.0032, 0.0036, 0.0040, 0.0044]   # m/s, thesis 2.3.2


# ---- the Exp 1b fit -------------------------------------------------------------------------------
def test_fit_recovers_k_and_b_exactly_from_segment_data():
    rng = np.random.default_rng(3)
    n_seg = 20
    k_true = rng.normal(0.0, 150.0, n_seg)          # N/m, both signs
    b_true = rng.normal(0.0, 2.0, n_seg)            # N s/m
    dl = 2e-5 + rng.normal(0.0, 1e-7, (7, n_seg))   # m, nearly but not exactly equal across runs
    dv = np.repeat(np.array(VELOCITIES)[:, None], n_seg, axis=1)
    dF = k_true * dl + b_true * dv
    k, b, rms = fit_kb(dl, dv, dF)
    np.testing.assert_allclose(k, k_true, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(b, b_true, rtol=1e-9, atol=1e-12)
    assert np.all(rms < 1e-15)


def _synthetic_run(v: float, dt: float, length: float, k: np.ndarray, b: np.ndarray, edge: int):
    """l(t), F(t) over one stretch whose segment increments obey dF = k_j dl_j + b_j v exactly."""
    n = int(round(length / v / dt))
    l = 0.352 + v * dt * np.arange(n + 1)
    starts, ends = segment_bounds(n, k.size, edge)
    F = np.full(n + 1, 0.947)
    # F changes only inside segments (linearly), by k_j dl_j + b_j v over segment j
    for j, (a, e) in enumerate(zip(starts, ends)):
        inc = k[j] * (l[e] - l[a]) + b[j] * v
        F[a:e + 1] = F[a] + inc * (np.arange(e - a + 1) / (e - a))
        F[e + 1:] = F[e]
    return l, F


@pytest.mark.parametrize("edge", [0, 1])
def test_segmentation_and_fit_recover_k_and_b_from_synthetic_stretches(edge):
    dt, length, n_seg = 1e-4, 4e-4, 20
    k_true = np.linspace(300.0, -40.0, n_seg)
    b_true = np.linspace(-1.5, 2.5, n_seg)
    DL, DV, DF = [], [], []
    for v in VELOCITIES:
        l, F = _synthetic_run(v, dt, length, k_true, b_true, edge)
        a, bb, c = segment_increments(l, F, v, n_seg, edge)
        DL.append(a), DV.append(bb), DF.append(c)
    k, b, _ = fit_kb(np.array(DL), np.array(DV), np.array(DF))
    np.testing.assert_allclose(k, k_true, rtol=1e-8)
    np.testing.assert_allclose(b, b_true, rtol=1e-8, atol=1e-10)


def test_segment_bounds_split_the_stretch_into_equal_lengths():
    starts, ends = segment_bounds(1000, 20, edge_frames=1)
    assert starts[0] == 1 and ends[-1] == 999
    np.testing.assert_array_equal(starts[1:], ends[:-1])
    np.testing.assert_array_equal(np.diff(starts[1:]), 50)
    with pytest.raises(ValueError, match="cannot be split"):
        segment_bounds(20, 20, edge_frames=1)   # the first segment would be empty


def test_fit_refuses_a_single_velocity():
    with pytest.raises(ValueError, match="collinear"):
        fit_kb(np.full((3, 2), 2e-5), np.full((3, 2), 0.003), np.ones((3, 2)))


# ---- prescribed inputs ------------------------------------------------------------------------------
def test_ramp_profile_is_exact_piecewise_linear():
    dt = 1e-4
    ramps = [{"t_start": 1.1, "velocity": 0.08, "duration": 0.4},
             {"t_start": 2.01, "velocity": 0.008, "duration": 0.014}]
    t = base.grid(2.5, dt)
    l, v = base.ramp_profile(t.shape[0], dt, 0.32, ramps)
    assert l[0] == 0.32
    assert l[int(round(1.5 / dt))] == pytest.approx(0.32 + 0.032, abs=1e-12)
    assert l[-1] == pytest.approx(0.32 + 0.032 + 0.000112, abs=1e-12)
    np.testing.assert_allclose(np.diff(l) / dt, v[:-1], atol=1e-9)
    assert v[int(round(1.1 / dt)) - 1] == 0.0 and v[int(round(1.1 / dt))] == 0.08


def test_exp1b_plan_reads_the_toml_velocities_and_keeps_the_length():
    cfg = registry.load("exp1b")
    cfg["seed"] = 0
    runs = exp1b.plan(cfg, ["huxley"])
    assert [r.meta["velocity_m_per_s"] for r in runs] == cfg["small_stretch"]["velocities"] == VELOCITIES
    for r in runs:
        # each stretch is 0.4 mm to within one step of length
        assert abs(r.meta["stretch_length_m"] - 4e-4) <= r.meta["velocity_m_per_s"] * cfg["simulation"]["dt"]
        assert r.overrides["l_se_slack"] == pytest.approx(0.32 - 0.26678)
        assert r.overrides["n_bins"] == cfg["simulation"]["n_bins"]


def test_exp1a_plan_follows_the_toml(tmp_path):
    cfg = registry.load("exp1a")
    small = next(r for r in cfg["ramps"] if r["label"] == "small_stretch")
    small["velocity"] = 0.016                     # a changed number in the file changes the protocol
    run = exp1a.plan(cfg, ["hill_simple"])[0]
    dt = cfg["simulation"]["dt"]
    i0, i1 = int(round(2.01 / dt)), int(round(2.024 / dt))
    assert run.l_mtc[i1] - run.l_mtc[i0] == pytest.approx(0.016 * 0.014, rel=1e-9)
    assert run.excitation[int(round(0.5 / dt)) - 1] == 0.0 and run.excitation[int(round(0.5 / dt))] == 1.0


# ---- the physics, at --quick fidelity ------------------------------------------------------------------
@pytest.fixture(scope="module")
def exp1b_quick(tmp_path_factory):
    from musclesim.app.runner import RunRequest, run_scenario_into
    folder = tmp_path_factory.mktemp("exp1b")
    return run_scenario_into(folder, "exp1b", RunRequest("exp1b", quick=True, progress=False))


def test_exp1b_huxley_first_segment_stiffness_is_below_the_series_limit(exp1b_quick):
    """Segment 0's stiffness of Huxley is positive and at most the cross-bridge SRS in series with the tendon."""
    from musclesim.muscles import thelen_toe
    r = exp1b_quick["results"]
    cfg = exp1b_quick["parameters"]["config"]
    k0 = r["stiffness_N_per_m"]["huxley"][0]
    k_ce = r["ce_stiffness_at_onset_N_per_m"]["huxley"]
    # analytic isometric SRS 2 a F_max F_L / (lambda h) at the onset length
    mp = exp1b_quick["parameters"]["muscles"]["huxley"]
    assert k_ce > 0
    _, k_lin = thelen_toe(mp["se_f_toe"], mp["se_shape"], mp["se_strain"])
    k_se = mp["f_max"] * k_lin / mp["l_se_slack"]
    k_series = 1.0 / (1.0 / k_ce + 1.0 / k_se)
    assert 0.2 * k_series < k0 <= k_series * 1.001
    # Hill_simple (rigid tendon): k = dF_L/dl * F_V < 0 in every segment, the same in all to 2 %
    ks = np.array(r["stiffness_N_per_m"]["hill_simple"])
    assert np.all(ks < 0) and np.ptp(ks) < 0.02 * abs(ks.mean())
    assert cfg["analysis"]["n_segments"] == len(ks) == 20


def test_exp1b_hill_simple_stiffness_matches_its_force_length_slope(exp1b_quick):
    """Hill_simple's fitted k equals a F_max F_L'(l_CE) F_V(v) -> close to f_max * dF_L/dl at the onset."""
    r = exp1b_quick["results"]
    mp = exp1b_quick["parameters"]["muscles"]["hill_simple"]
    cfg = exp1b_quick["parameters"]["config"]
    l_ce = 0.352 - mp["l_t"] + 0.0                 # rigid tendon, after the 32 mm stretch
    d = (l_ce - mp["l_ce_opt"]) / mp["fl_width"]
    slope = -2.0 * d / mp["fl_width"] * math.exp(-d * d) * mp["f_max"]
    k = np.array(r["stiffness_N_per_m"]["hill_simple"])
    # F_V at 2-4.4 mm/s eccentric is within 1.5 % of 1
    assert k[0] == pytest.approx(slope, rel=0.03)
    assert cfg["initial"]["l_mtc"] == 0.32


def test_exp1b_summary_has_the_thesis_numbers_beside_ours(exp1b_quick):
    s = exp1b_quick
    assert s["thesis"]["stiffness_ratio"]["value"] == pytest.approx(3.9653)
    assert s["thesis"]["peak_damping_huxley"]["value"] == pytest.approx(115.76)
    assert s["results"]["stiffness_ratio"] == pytest.approx(
        max(s["results"]["stiffness_N_per_m"]["huxley"]) / max(s["results"]["stiffness_N_per_m"]["hill_expanded"]))
    ids = {c["id"] for c in s["checks"]}
    assert ids == set(exp1b.CLAIM_KEYS)
    assert all(isinstance(c["holds"], bool) and c["numbers"] for c in s["checks"])


def test_exp1b_hill_srs_adds_short_range_stiffness_within_the_series_limit(exp1b_quick):
    """hill_srs_turnover (a control, our 35 ms turnover): its segment-0 stiffness exceeds Hill_expanded's
    and is at most its CE stiffness (Hill + SRS) in series with the tendon. hill_srs (De Groote's
    formulation, the reference fixed at the first stretch's onset, no turnover): the 80 mm/s stretch
    left its element at the plateau, so at the small stretch it adds no stiffness. The comparison with
    Huxley is in the results."""
    from musclesim.muscles import thelen_toe
    r = exp1b_quick["results"]
    mp = exp1b_quick["parameters"]["muscles"]["hill_srs_turnover"]
    assert mp["srs_reference"] == "turnover" and exp1b_quick["parameters"]["muscles"]["hill_srs"]["srs_reference"] == "onset"
    k_srs = mp["srs_gamma"] * mp["f_max"] / mp["l_ce_opt"]
    k_ce = r["ce_stiffness_at_onset_N_per_m"]["hill_srs_turnover"]
    # the SRS element adds gamma F_max a F_L / l_ce_opt (a ~ 1, F_L ~ 1 at the onset) to Hill's CE stiffness
    dk = k_ce - r["ce_stiffness_at_onset_N_per_m"]["hill_expanded"]
    assert 0.9 * k_srs < dk <= k_srs
    # De Groote's: at the plateau the element's stiffness is only gamma delta a F_max F_L' (well under 1 %)
    dk_dg = r["ce_stiffness_at_onset_N_per_m"]["hill_srs"] - r["ce_stiffness_at_onset_N_per_m"]["hill_expanded"]
    assert abs(dk_dg) < 0.01 * k_srs
    _, k_lin = thelen_toe(mp["se_f_toe"], mp["se_shape"], mp["se_strain"])
    k_se = mp["f_max"] * k_lin / mp["l_se_slack"]
    k0 = r["stiffness_N_per_m"]["hill_srs_turnover"][0]
    assert r["stiffness_N_per_m"]["hill_expanded"][0] < k0 <= 1.001 / (1.0 / k_ce + 1.0 / k_se)
    av = r["augmented_vs_intrinsic"]
    for m in ("hill_srs", "hill_srs_turnover"):
        assert av[m]["peak_stiffness_N_per_m"] == pytest.approx(max(r["stiffness_N_per_m"][m]))
    assert av["peak_stiffness_hill_srs_over_huxley"] == pytest.approx(
        max(r["stiffness_N_per_m"]["hill_srs"]) / max(r["stiffness_N_per_m"]["huxley"]))
