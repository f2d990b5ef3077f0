"""kirsch1994 (musclesim/experiments/kirsch1994.py): the identification recovers a known linear
spring-damper, the perturbation is the protocol's, and the scenario runs every kind (--quick)."""

from __future__ import annotations

import numpy as np
import pytest

from musclesim.experiments import kirsch1994 as M
from musclesim.experiments.protocol import RunOptions
from musclesim.experiments.registry import load


@pytest.mark.parametrize("bandwidth", [15.0, 35.0, 90.0])
def test_identification_recovers_a_known_spring_damper(bandwidth):
    K, B, fs = 2.5, 0.02, 5000.0   # N/mm, N s/mm, Hz
    x = M.perturbation(20000, 1.0 / fs, 0.8, bandwidth, np.random.default_rng(1))
    f = 7.0 + K * x + B * np.gradient(x, 1.0 / fs)
    r = M.identify(x, f, fs, 0.5, (4.0, bandwidth))
    assert r["K"] == pytest.approx(K, rel=0.01)
    assert r["B"] == pytest.approx(B, rel=0.01)
    assert r["vaf"] > 0.999 and r["vaf_full"] > 0.999
    band = (r["frequency_Hz"] >= 4.0) & (r["frequency_Hz"] <= bandwidth)
    w = 2 * np.pi * r["frequency_Hz"][band]
    assert np.allclose(r["gain"][band], np.hypot(K, w * B), rtol=0.03)  # per frequency: window leakage
    assert np.allclose(r["phase_deg"][band], np.degrees(np.arctan2(w * B, K)), atol=1.5)
    assert np.all(r["coherence"][band] > 0.99)


def test_identification_sees_a_mass_it_does_not_model():
    """A spring-damper-mass: the fitted K is lowered by the mass (K - w^2 M averaged over the band) and
    the VAF falls below 1 -- the fit reports what it cannot explain."""
    K, B, Ms, fs = 2.5, 0.02, 2e-5, 5000.0
    x = M.perturbation(20000, 1.0 / fs, 0.8, 90.0, np.random.default_rng(2))
    dt = 1.0 / fs
    f = K * x + B * np.gradient(x, dt) + Ms * np.gradient(np.gradient(x, dt), dt)
    r = M.identify(x, f, fs, 0.5, (4.0, 90.0))
    w = 2 * np.pi * r["frequency_Hz"][(r["frequency_Hz"] >= 4.0) & (r["frequency_Hz"] <= 90.0)]
    assert r["K"] == pytest.approx(K - Ms * np.mean(w ** 2), rel=0.05)
    assert r["vaf"] < 0.999


def test_perturbation_is_band_limited_with_its_peak_at_the_amplitude():
    from scipy.signal import welch

    x = M.perturbation(400000, 2e-4, 1.6, 15.0, np.random.default_rng(3))
    assert np.max(np.abs(x)) == pytest.approx(1.6)
    f, p = welch(x, fs=5000.0, nperseg=5000)
    # 2nd-order Butterworth: |H|^2 = 1 / (1 + (f / fc)^4): -3 dB at the corner, -40 dB per decade above it
    p0 = np.mean(p[(f > 0) & (f < 4)])
    assert np.interp(15.0, f, p) / p0 == pytest.approx(0.5, rel=0.15)
    assert np.mean(p[(f > 140) & (f < 160)]) / p0 == pytest.approx(1e-4, rel=0.3)
    with pytest.raises(ValueError, match="Nyquist"):
        M.perturbation(100, 1e-2, 1.0, 60.0, np.random.default_rng(0))


def test_data_reference_is_kirsch_soleus():
    ref = M.data_reference()
    assert ref["K"]["slope"] == pytest.approx(0.44, rel=0.01)     # N/mm per N
    assert ref["B"]["slope"] == pytest.approx(0.0031, rel=0.02)   # N s/mm per N
    assert ref["K"]["r2"] > 0.9


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    cfg = load("kirsch1994", quick=True)
    cfg["seed"] = 0
    out = M.run(cfg, list(cfg["models"]), RunOptions(scenario="kirsch1994", work=tmp_path_factory.mktemp("k"),
                                                    progress=False))
    return cfg, out, *M.analyse(cfg, out)


def test_quick_run_every_kind(quick):
    cfg, out, res, checks = quick
    assert set(res["impedance"]) == set(cfg["models"])
    for m, imp in res["impedance"].items():
        assert len(imp["K_N_per_mm"]) == len(cfg["operating"]["forces_N"])
        fr = res["frequency_response"][m]
        assert fr["nominal_force_N"] == 5.0 and len(fr["gain_N_per_mm"]) == len(fr["frequency_Hz"])
        assert set(res["fig3_error"][m]) == {"90Hz", "15Hz"}
    # the nominal force is held before the perturbation (the activation was solved for it)
    for r in out.context["tasks"].values():
        assert r["force_before_N"] == pytest.approx(r["nominal_force_N"], rel=1e-3)
    ids = {c["id"] for c in checks}
    assert ids == set(M.CLAIM_KEYS)
    assert len(checks) == len(M.CLAIM_KEYS) * len(cfg["models"])


def test_set_changes_the_perturbation():
    from musclesim.experiments.overrides import parse

    cfg = load("kirsch1994", quick=True, overrides=parse(["perturbation.amplitude_mm=0.4",
                                                               "perturbation.bandwidth_Hz=90"]))
    assert cfg["perturbation"]["amplitude_mm"] == 0.4 and cfg["perturbation"]["bandwidth_Hz"] == 90.0


@pytest.mark.parametrize("sets,words", [
    (["identification.segment_s=100"], ["identification.segment_s = 100 s", "record_s"]),
    (["perturbation.bandwidth_Hz=2"], ["fit_low_Hz = 4 Hz", "bandwidth 2 Hz"]),
    (["perturbation.bandwidth_Hz=4.5", "identification.segment_s=0.5"], ["fewer than 2 frequencies"]),
    (["simulation.dt=0.002", "perturbation.bandwidth_Hz=300"], ["Nyquist"]),
])
def test_bad_settings_are_clear_errors(tmp_path, sets, words):
    from musclesim.app import runner
    from musclesim.experiments.overrides import parse
    from musclesim.io import UserError

    out = tmp_path / "r"
    with pytest.raises(UserError) as e:
        runner.run(runner.RunRequest("kirsch1994", out=out, quick=True, progress=False, overrides=parse(sets)))
    for w in words:
        assert w in str(e.value)
    assert "kirsch1994.toml" in str(e.value)
    assert not out.exists()
