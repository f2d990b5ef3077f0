"""herzog_leonard2002 (musclesim/experiments/herzog_leonard2002.py): stimulation timing read from the
traces, and a --quick run of every kind (27 mm/s trials)."""

from __future__ import annotations

import numpy as np
import pytest

from musclesim.experiments import herzog_leonard2002 as M
from musclesim.experiments.protocol import RunOptions
from musclesim.experiments.registry import load


def test_stimulation_timing_of_a_known_trace():
    """A first-order rise from 1.0 s and fall from 8.0 s (as an activation step would give), with noise:
    the onsets are found within two samples."""
    t = np.arange(1300) * 0.01
    act = np.where(t < 1.0, 0.0, 1.0 - np.exp(-(t - 1.0) / 0.1)) * (t < 8.0)
    act += (t >= 8.0) * (1.0 - np.exp(-7.0 / 0.1)) * np.exp(-(t - 8.0) / 0.1)
    f = 0.5 + 20.0 * act + np.random.default_rng(0).normal(0.0, 0.05, t.shape)
    on, off = M.stimulation(t, f, np.zeros_like(t), 0.0, 0.0, smooth_s=0.05, frac=0.1)
    assert on == pytest.approx(1.0, abs=0.021) and off == pytest.approx(8.0, abs=0.021)


def test_stimulation_of_the_measured_trials():
    cfg = load("herzog_leonard2002")
    trs = M.trials(cfg)
    assert "51" not in {t["id"] for t in trs}  # excluded in the scenario file, with its reason
    active = [t for t in trs if t["kind"] != "passive_stretch"]
    assert len(active) == 14 and len(trs) == 17
    for t in active:
        # stimulation on at about 1 s in every file; off before the end, after any stretch
        assert 0.8 < t["t_on_s"] < 1.1, t["id"]
        stretch_end = t["t"][np.flatnonzero(np.abs(t["length"] - t["end_mm"]) < 0.5)[0]]
        assert stretch_end < t["t_off_s"] < t["t"][-1] - 2.0, t["id"]
        # the force falls after deactivation: 1 s later it is below half the force before it
        before = np.mean(t["force"][(t["t"] > t["t_off_s"] - 0.5) & (t["t"] < t["t_off_s"])])
        after = np.mean(t["force"][(t["t"] > t["t_off_s"] + 1.0) & (t["t"] < t["t_off_s"] + 1.2)])
        assert after < 0.6 * before, t["id"]


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    cfg = load("herzog_leonard2002", quick=True)
    out = M.run(cfg, list(cfg["models"]), RunOptions(scenario="herzog_leonard2002",
                                                    work=tmp_path_factory.mktemp("h"), progress=False))
    return cfg, out, *M.analyse(cfg, out)


def test_quick_run_every_kind(quick):
    cfg, out, res, checks = quick
    assert len(out.runs) == 6 and set(res["rms_error_N"]) == set(cfg["models"])
    meas = res["rfe_N"]["measured"]
    assert set(meas) == {"6to9mm", "3to9mm", "0to9mm"}
    # Herzog & Leonard's headline, from their own data: enhancement after stretch, more for longer ones
    assert meas["0to9mm"]["27mm_per_s"] > meas["6to9mm"]["27mm_per_s"] > 0.5
    assert res["pfe_N"]["measured"]["0to9mm"]["27mm_per_s"] > 1.0
    assert {c["id"] for c in checks} == set(M.CLAIM_KEYS)


def test_kinds_without_history_have_no_lasting_enhancement(quick):
    """A Hill CE's force depends on its present length, velocity and activation; Huxley's bridges
    re-equilibrate within ~1 / (f1 + g1) = 2 ms: one second after the stretch neither keeps more than
    a few hundredths of a newton of the 3-4 N the real muscle keeps."""
    cfg, out, res, checks = quick
    for m in ("huxley", "hill_expanded", "huxley_dm"):
        for name, per in res["rfe_N"][m].items():
            assert abs(per["27mm_per_s"]) < 0.1, (m, name)
        assert res["enhancement_decay_s"][m]["0to9mm"]["27mm_per_s"] < 0.3
    # the full-activation isometric force at 9 mm is predicted, not fitted (measured 23.3 N)
    assert res["isometric_force_N"]["huxley"]["9mm"]["27mm_per_s"] == pytest.approx(
        res["isometric_force_N"]["measured"]["9mm"]["27mm_per_s"], rel=0.1)


def test_bad_settings_are_clear_errors(tmp_path):
    from musclesim.app import runner
    from musclesim.experiments.overrides import parse
    from musclesim.io import UserError

    for sets, words in ((['trials.exclude=["99"]'], ["no trial '99'", "43"]),
                        (["trials.speeds_mm_per_s=[5.0]"], ["5 mm/s has no data", "3, 9, 27"])):
        with pytest.raises(UserError) as e:
            runner.run(runner.RunRequest("herzog_leonard2002", out=tmp_path / "r", quick=True, progress=False, overrides=parse(sets)))
        for w in words:
            assert w in str(e.value)
        assert not (tmp_path / "r").exists()
