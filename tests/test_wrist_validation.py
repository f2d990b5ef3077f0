"""The wrist fit on data it did not generate: the recording chain (sensor low-pass, quantisation,
coloured noise) against closed forms, the profile-likelihood interval against the closed-form
confidence interval of a linear least-squares problem, and the validation scenario end to end at
reduced fidelity."""

import math
from pathlib import Path

import numpy as np
import pytest

from musclesim.wrist.profile import CHI2_1_95, calibrated_threshold, profile_interval
from musclesim.wrist.sensor import SensorSpec, coloured_noise, lowpass2, lowpass2_gain, quantise, spectrum_slope


@pytest.mark.parametrize("f", [20.0, 150.0, 500.0, 900.0])
def test_lowpass_gain_is_the_closed_form(f):
    """Steady-state amplitude of a sampled sine through the filter = |H(j w)| times the gain of the
    piecewise-linear interpolation (the filter is exact for that input): sinc^2(f dt)."""
    dt, fc, zeta = 1e-4, 500.0, 0.7
    n_per = 1.0 / (f * dt)
    t = np.arange(int(round(40 * n_per))) * dt
    y = lowpass2(np.sin(2 * np.pi * f * t), dt, fc, zeta)
    tail = y[t.shape[0] // 2:]
    tt = t[t.shape[0] // 2:]
    # amplitude by least squares on sin/cos (the transient of the start has decayed)
    A = np.column_stack([np.sin(2 * np.pi * f * tt), np.cos(2 * np.pi * f * tt)])
    amp = float(np.hypot(*np.linalg.lstsq(A, tail, rcond=None)[0]))
    expected = float(lowpass2_gain(f, fc, zeta)) * np.sinc(f * dt) ** 2
    assert amp == pytest.approx(expected, rel=2e-4)


def test_lowpass_closed_form_values_and_rest_start():
    assert lowpass2_gain(0.0, 300.0, 0.7) == pytest.approx(1.0)
    assert lowpass2_gain(300.0, 300.0, 0.7) == pytest.approx(1.0 / 1.4)       # 1 / (2 zeta) at wn
    assert lowpass2_gain(3000.0, 300.0, 0.7) == pytest.approx(1.0 / math.sqrt(99.0 ** 2 + 14.0 ** 2))
    x = np.full(500, 1.7)
    assert np.max(np.abs(lowpass2(x, 1e-4, 300.0, 0.7) - 1.7)) < 1e-12      # a sensor at rest stays there
    # unit step: second-order overshoot exp(-zeta pi / sqrt(1 - zeta^2)) for zeta < 1
    step = np.concatenate([np.zeros(10), np.ones(4000)])
    y = lowpass2(step, 1e-5, 100.0, 0.3)
    assert y.max() - 1.0 == pytest.approx(math.exp(-0.3 * math.pi / math.sqrt(1 - 0.09)), rel=1e-3)


def test_quantisation_step():
    rng = np.random.default_rng(1)
    x = rng.normal(0.0, 1.0, 10000)
    lsb = 20.0 / 2 ** 16
    q = quantise(x, lsb)
    assert np.max(np.abs(q - x)) <= lsb / 2 + 1e-15
    assert np.allclose(q / lsb, np.round(q / lsb), atol=1e-9)
    assert np.std(q - x) == pytest.approx(lsb / math.sqrt(12.0), rel=0.05)   # uniform rounding error
    assert np.array_equal(quantise(x, 0.0), x)


@pytest.mark.parametrize("beta", [0.0, 1.0, 2.0])
def test_coloured_noise_spectrum_slope(beta):
    rng = np.random.default_rng(2)
    X = np.array([coloured_noise(1024, beta, rng) for _ in range(100)])
    assert np.allclose(X.std(axis=1), 1.0) and np.allclose(X.mean(axis=1), 0.0, atol=1e-12)
    assert spectrum_slope(X) == pytest.approx(-beta, abs=0.08)


def test_sensor_spec_rejects_bad_values():
    with pytest.raises(ValueError, match="bandwidth_hz"):
        SensorSpec(bandwidth_hz=0.0)
    with pytest.raises(ValueError, match="sample_every"):
        SensorSpec(sample_every=0)
    assert SensorSpec.ideal().bandwidth_hz == math.inf


def test_recording_chain_inertia_sampling_and_noise_level():
    """Residual inertia subtracts J * acceleration; every k-th sample is kept; the noise adds the
    stated fraction of the torque's variance over the window."""
    from musclesim.wrist.crossmodel import CrossModelSpec, record
    from musclesim.wrist.synth import SyntheticSpec

    dt = 1e-4
    t = np.arange(1000) * dt
    vel = 2.0 * np.sin(2 * np.pi * 20 * t)                     # handle velocity, rad/s
    angle = np.cumsum(vel) * dt
    torque = 1.5 + np.sin(2 * np.pi * 15 * t)
    syn = SyntheticSpec(velocities=(1.0,), initial_torques=(1.5,), amplitude=0.1, onset=0.03, duration=0.1,
                        sample_every=1, nominal={}, spread={})
    J = 2e-4
    sen = SensorSpec.ideal()
    spec = CrossModelSpec(synthetic=syn, sensor=SensorSpec(bandwidth_hz=math.inf, residual_inertia=J, sample_every=4,
                                                           torque_lsb=0.0, angle_lsb=0.0),
                          noise_losses=(0.0, 0.05))
    ts, q, (clean, noisy) = record(spec, {"t": t, "angle": angle, "angle_velocity": vel, "torque": torque},
                                   np.random.default_rng(0))
    assert np.array_equal(ts, t[::4]) and np.array_equal(q, angle[::4])
    acc = 2.0 * 2 * np.pi * 20 * np.cos(2 * np.pi * 20 * t)
    assert np.max(np.abs(clean - (torque - J * acc)[::4])[2:-2]) < 1e-6
    win = (ts >= 0.03) & (ts <= 0.09 + 1e-9)
    assert np.std((noisy - clean)[win]) / np.std(clean[win]) == pytest.approx(math.sqrt(0.05), rel=1e-9)
    assert sen.sample_every == 1


def _linear_problem(seed=0, n=60):
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 1.0, n)
    A = np.column_stack([np.ones(n), t, t ** 2])
    sigma = 0.1
    y = A @ np.array([1.0, -2.0, 0.5]) + sigma * rng.standard_normal(n)
    x_hat = np.linalg.lstsq(A, y, rcond=None)[0]
    return A, y, x_hat, sigma


@pytest.mark.parametrize("k", [0, 1, 2])
def test_profile_interval_is_the_closed_form_ci_of_a_linear_problem(k):
    """For r = A x - y with known sigma the profile interval with threshold chi2_1(0.95) sigma^2 / 2
    is x_k +- 1.96 sigma sqrt((A^T A)^-1_kk) exactly."""
    A, y, x_hat, sigma = _linear_problem()
    thr = calibrated_threshold(A, k, sigma ** 2)
    assert thr == pytest.approx(0.5 * CHI2_1_95 * sigma ** 2)
    big = np.full(3, 1e3)
    pr = profile_interval(lambda x: A @ x - y, x_hat, k, thr, lb=-big, ub=big, step=0.01)
    half = math.sqrt(CHI2_1_95) * sigma * math.sqrt(np.linalg.inv(A.T @ A)[k, k])
    assert not pr["lo_open"] and not pr["hi_open"]
    assert pr["lo"] == pytest.approx(x_hat[k] - half, rel=1e-6, abs=1e-8)
    assert pr["hi"] == pytest.approx(x_hat[k] + half, rel=1e-6, abs=1e-8)


def test_profile_interval_open_where_the_data_do_not_determine_the_parameter():
    """A parameter the residuals hardly depend on: its interval reaches both bounds (open); the
    threshold scales with the sandwich / white variance ratio."""
    A, y, x_hat, sigma = _linear_problem(1)
    A2 = np.column_stack([A, 1e-4 * A[:, 1]])     # 4th parameter nearly without influence
    x2 = np.append(x_hat, 0.0)
    lb, ub = np.full(4, -5.0), np.full(4, 5.0)
    pr = profile_interval(lambda x: A2 @ x - y, x2, 3, 0.5 * CHI2_1_95 * sigma ** 2, lb=lb, ub=ub)
    assert pr["lo_open"] and pr["hi_open"] and pr["lo"] == -5.0 and pr["hi"] == 5.0
    white = sigma ** 2 * np.linalg.inv(A.T @ A)[0, 0]
    assert calibrated_threshold(A, 0, sigma ** 2, 4.0 * white) == pytest.approx(2.0 * CHI2_1_95 * sigma ** 2)


def test_validation_scenario_end_to_end(tmp_path):
    """Reduced fidelity: two fast-ramp conditions from another model (huxley_thesis, wrong moment arm,
    sensor chain), fitted at two noise levels, profiled at the paper's level; results, checks,
    tables and notes carry the numbers."""
    from musclesim.experiments import registry, wrist_validation as W
    from musclesim.experiments.protocol import RunOptions

    cfg = registry.load("wrist_validation", quick=True)
    cfg["protocol"]["velocities"] = [3.25]
    cfg["protocol"]["initial_torques"] = [0.9, 2.1]
    cfg["fit"].update(n_starts=1, max_nfev=8)
    cfg["validation"].update(noise_losses=[0.0, 0.032], paper_loss=0.032, profile="corners", profile_points=2,
                             one_at_a_time=False)
    out = W.run(cfg, ["huxley"], RunOptions(scenario="wrist_validation", work=tmp_path / "w", progress=False))
    res, checks = W.analyse(cfg, out)
    assert set(res["levels"]) == {"0", "0.032"}
    for lvl in res["levels"].values():
        assert len(lvl["conditions"]) == 2
        assert 50.0 < lvl["vaf_min_pct"] <= lvl["vaf_mean_pct"] <= 100.0
        assert set(lvl["recovery"]["median_abs_rel_error"]) >= {"h", "f1", "g1", "g3"}
    # the noise costs VAF (paired noise draws on the same runs)
    assert res["levels"]["0.032"]["vaf_mean_pct"] < res["levels"]["0"]["vaf_mean_pct"]
    assert len(res["profiles"]) == 2
    for pr in res["profiles"]:
        for name, e in pr["params"].items():
            assert e["lo"] <= e["estimate"] * (1 + 1e-9) and e["estimate"] <= e["hi"] * (1 + 1e-9), name
            assert e["determined"] == (not e["lo_open"] and not e["hi_open"])
    assert [c["id"] for c in checks] == ["vaf_above_95", "reliable_estimates"]
    assert checks[0]["numbers"]["vaf_min_pct"] == pytest.approx(res["levels"]["0.032"]["vaf_min_pct"])
    t = W.tables({"results": res})
    assert t["recovery"].count("\n") == 3 and "0.032 ([V])" in t["recovery"]
    assert t["profiles"].count("\n") == 2 + 2 * 4 - 1
    assert "huxley_thesis" in W.notes({"results": res})
    # scripts/wrist_validation_table.py: the same tables into the docs' JSON; refuses --quick runs
    import json
    import runpy

    script = runpy.run_path(str(Path(__file__).resolve().parent.parent / "scripts" / "wrist_validation_table.py"))
    summary = {"scenario": "wrist_validation", "parameters": {"quick": False}, "seed": 0, "version": "test",
               "wall_seconds": 1.0, "checks": checks, "results": json.loads(json.dumps(res, default=float))}
    (tmp_path / "summary.json").write_text(json.dumps(summary))
    out = tmp_path / "docs.json"
    assert script["main"]([str(tmp_path), "--out", str(out)]) == 0
    assert json.loads(out.read_text())["tables"]["recovery"].startswith(t["recovery"])
    assert script["main"]([str(tmp_path), "--out", str(out)]) == 1          # exists: needs --force
    summary["parameters"]["quick"] = True
    (tmp_path / "summary.json").write_text(json.dumps(summary))
    assert script["main"]([str(tmp_path), "--out", str(out), "--force"]) == 1


def test_validation_scenario_bad_sample_rate():
    from musclesim.experiments import registry, wrist_validation as W

    from musclesim.experiments.config import ScenarioError

    cfg = registry.load("wrist_validation", quick=True)
    cfg["sensor"]["sample_rate"] = 3000.0
    # the rule between keys is the typed view's (checked once, naming the file)
    with pytest.raises(ScenarioError, match=r"wrist_validation\.toml: \[sensor\] sample_rate = 3000 Hz must divide "
                                            r"the 10 kHz simulation rate"):
        W.crossmodel_spec(cfg, seed=0)
