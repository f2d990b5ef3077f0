"""The wrist model and the Huxley fit: reduced model vs the MuJoCo model, parameter recovery on
synthetic data with known truth (noise-free and noisy), and ``musclesim fit`` in-process."""

import dataclasses
import json

import numpy as np
import pytest

from musclesim.cli import main
from musclesim.wrist.fitting import FitOptions, fit_subject, nominal_huxley
from musclesim.wrist.model import (HandParams, activation_for, equilibrium_state, load_setup, mjcf_hand,
                                   simulate_mujoco, simulate_reduced)
from musclesim.wrist.recordings import Trial, read_recordings, write_recordings
from musclesim.wrist.signal import detect_onset
from musclesim.wrist.synth import SyntheticSpec, draw_subjects, simulate_trial_task, trial_tasks

HUX = ("h", "f1", "g1", "g3")
ONSET = 0.02
DURATION = 0.085


@pytest.fixture(scope="module")
def setup():
    return load_setup(n_bins=600)


@pytest.fixture(scope="module")
def synthetic():
    """One synthetic subject (seeded draw around the nominal), two fast conditions, noise-free and
    noisy, simulated on the MuJoCo wrist model."""
    nom = {**nominal_huxley(), **mjcf_hand().as_dict()}
    spec = SyntheticSpec(velocities=(3.25,), initial_torques=(0.9, 2.1), amplitude=0.15, onset=ONSET,
                         duration=DURATION, sample_every=1, nominal=nom, spread={p: 0.15 for p in nom},
                         noise=0.0, angle_per_torque=0.0005, seed=7)
    truth = draw_subjects(spec, 1)[0]
    rows = [r for a in trial_tasks(spec, [truth], 1).values() for r in simulate_trial_task(a)]
    noisy_spec = dataclasses.replace(spec, noise=0.02)
    noisy = [r for a in trial_tasks(noisy_spec, [truth], 1).values() for r in simulate_trial_task(a)]
    return truth, rows, noisy


def _trials(rows):
    return [Trial(subject=r["subject"], condition=r["condition"], repetition=r["repetition"], velocity=r["velocity"],
                  initial_torque=r["initial_torque"], t=r["t"], angle=r["angle"], torque=r["torque"],
                  onset=detect_onset(r["t"], r["angle"]), onset_source="detected", rows=(0, 0)) for r in rows]


def test_activation_holds_initial_torque(setup):
    a = activation_for(setup, 1.5)
    assert a == pytest.approx(1.5 / (0.015 * 987.0))
    m = setup.huxley(nominal_huxley())
    s = equilibrium_state(m, setup.l_rest - 0.006 * 0.015, a)
    out = m.evaluate(s, setup.l_rest - 0.006 * 0.015)
    assert out[0] * setup.moment_arm == pytest.approx(1.5, rel=1e-9)      # F_MTC r = tau0
    assert abs(out[3] - out[1] - out[2]) < 1e-9 * 987.0                  # F_SE = F_CE + F_PE
    with pytest.raises(ValueError, match="holds at most 14.8 N m"):
        activation_for(setup, 20.0)


@pytest.mark.parametrize("velocity,tau0", [(3.25, 2.1), (0.65, 0.9)])
def test_reduced_model_agrees_with_mujoco(setup, velocity, tau0):
    """Same equations: driven by MuJoCo's handle angle and velocity the reduced model reproduces
    MuJoCo's torque to 1e-5 N m and the MTC force to 1e-4 N; with the velocity estimated from the
    sampled angle (as for recordings) to 1.5e-2 N m (max, at the ramp's kinks) and 3e-3 N m (RMS)."""
    th, hand = nominal_huxley(), mjcf_hand()
    r = simulate_mujoco(setup, th, hand, tau0=tau0, velocity=velocity, amplitude=0.15, onset=ONSET, duration=DURATION)
    i0 = int(round(ONSET / 1e-4))
    assert np.max(np.abs(r["torque"][:i0] - tau0)) < 1e-9                 # held before the onset
    tau, F = simulate_reduced(setup, th, hand, r["angle"], 1e-4, tau0, vh=r["angle_velocity"])
    assert np.max(np.abs(tau - r["torque"])) < 1e-5
    assert np.max(np.abs(F - r["force"])) < 1e-4
    tau_est, _ = simulate_reduced(setup, th, hand, r["angle"], 1e-4, tau0)
    d = tau_est - r["torque"]
    assert np.max(np.abs(d)) < 1.5e-2
    assert np.sqrt(np.mean(d ** 2)) < 3e-3
    assert np.ptp(r["torque"][i0:]) > 0.5                                # the stretch moved the torque


def test_noise_free_recovery_reduced_model(setup, synthetic):
    """Estimator check without model mismatch: torques made by the reduced model itself."""
    truth, rows, _ = synthetic
    hand = HandParams(**truth["hand"])
    trials = []
    for tr in _trials(rows):
        c = truth["conditions"][tr.condition]
        tau, _ = simulate_reduced(setup, {p: c[p] for p in HUX}, hand, tr.angle, tr.dt, c["initial_torque"])
        trials.append(dataclasses.replace(tr, torque=tau))
    res = fit_subject(trials, FitOptions(n_starts=1, savgol_window=0.0))
    for p, v in res["hand"].items():
        assert v == pytest.approx(truth["hand"][p], rel=2e-3), p
    for t in res["trials"]:
        c = truth["conditions"][t["condition"]]
        for p in ("h", "f1", "g1"):
            assert t[p] == pytest.approx(c[p], rel=5e-3), (t["condition"], p)
        assert t["g3"] == pytest.approx(c["g3"], rel=3e-2)
        assert t["vaf"] > 99.999


def test_noise_free_round_trip_mujoco(synthetic):
    """Data from the MuJoCo model, fitted with the reduced one: h, f1, g1 and the hand within 2 %.
    g3 is the weakest (|corr(g1, g3)| > 0.9 in every fit; docs/models.md): within 10 % here."""
    truth, rows, _ = synthetic
    res = fit_subject(_trials(rows), FitOptions(n_starts=1, savgol_window=0.0))
    for p, v in res["hand"].items():
        assert v == pytest.approx(truth["hand"][p], rel=0.02), p
    for t in res["trials"]:
        c = truth["conditions"][t["condition"]]
        for p in ("h", "f1", "g1"):
            assert t[p] == pytest.approx(c[p], rel=0.02), (t["condition"], p)
        assert t["g3"] == pytest.approx(c["g3"], rel=0.10)
        R = np.array(t["correlation"])
        assert abs(R[2, 3]) > 0.9                                          # g1 and g3 trade off
        assert t["vaf"] > 99.99


def test_noisy_fit_vaf_and_bounds(synthetic):
    """0.02 N m torque noise, 1e-5 rad angle noise, Savitzky-Golay 2 ms: VAF >= 95 % on every trial,
    hand within 3 %, h within 15 %."""
    truth, _, noisy = synthetic
    res = fit_subject(_trials(noisy), FitOptions(n_starts=1))
    for p, v in res["hand"].items():
        assert v == pytest.approx(truth["hand"][p], rel=0.03), p
    for t in res["trials"]:
        assert t["vaf"] >= 95.0
        assert t["h"] == pytest.approx(truth["conditions"][t["condition"]]["h"], rel=0.15)
        assert all(t["stderr"][p] > 0 for p in HUX)


def test_fit_cli_fits_good_trials_and_reports_the_bad_one(tmp_path, synthetic):
    truth, rows, _ = synthetic
    bad = dict(rows[0], repetition=2, torque=rows[0]["torque"].copy())
    bad["torque"][500] = np.nan
    path = write_recordings(tmp_path / "rec.csv", rows + [bad])
    assert len(read_recordings(path, strict=False).skipped) == 1
    out = tmp_path / "fit"
    assert main(["fit", str(path), "--out", str(out), "--starts", "1", "--no-progress"]) == 0
    fit = json.loads((out / "fit.json").read_text())
    assert [s["trial"] for s in fit["skipped_trials"]] == ["S01/v3.25_T0.90/rep2"]
    assert "torque = 'nan'" in fit["skipped_trials"][0]["reason"]
    subj = fit["subjects"]["S01"]
    assert len(subj["trials"]) == 2 and {c["condition"] for c in subj["conditions"]} == {"v3.25_T0.90", "v3.25_T2.10"}
    assert all(c["vaf"] > 99 for c in subj["conditions"])
    assert set(subj["conditions"][0]["stderr"]) == set(HUX)
    assert fit["group"]["vaf_paper_pct"]["mean"] == 96.8
    assert (out / "report.md").is_file() and (out / "figures" / "fig3_torque_fits.png").stat().st_size > 1000
    # the folder is a results folder: 'musclesim report' rebuilds it without fitting again
    assert main(["report", str(out)]) == 0


def test_fit_and_run_bad_input_exit_2(tmp_path, capsys):
    assert main(["fit", str(tmp_path / "none.csv"), "--out", str(tmp_path / "o")]) == 2
    assert "no such file" in capsys.readouterr().err
    assert main(["run", "exp1a", "--subjects", "2", "--out", str(tmp_path / "x")]) == 2
    assert "belong to scenario wrist only" in capsys.readouterr().err
    assert main(["run", "wrist", "--noise", "0.1", "--out", str(tmp_path / "y")]) == 2
    assert "--noise needs --subjects" in capsys.readouterr().err
