"""Dynamic stiffness at the Exp 1b operating point (musclesim/experiments/exp1b_dynamic.py), --quick.

Physics the identification must reproduce: Huxley's CE Re K rises to the short-range stiffness of the
bound bridges (isometric closed form 2 a F_L F_max / (lambda h)); a Hill CE's stiffness is its
force-length slope a F_max F_L' at every frequency; at high frequency the Hill_expanded MTC is its
tendon (the F-V damper locks)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from musclesim.experiments import exp1b_dynamic as D
from musclesim.experiments.protocol import RunOptions
from musclesim.experiments.registry import load


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    cfg = load("exp1b_dynamic", quick=True)
    work = tmp_path_factory.mktemp("dyn")
    out = D.run(cfg, list(cfg["models"]), RunOptions(scenario="exp1b_dynamic", work=work / "w", progress=False, load=load))
    res, checks = D.analyse(cfg, out)
    return cfg, res, {"muscles": out.muscles}


def test_huxley_ce_reaches_the_short_range_stiffness(results):
    cfg, res, done = results
    p = done["muscles"]["huxley"]
    op = res["operating_point"]["huxley"]
    fl = math.exp(-((op["l_ce_m"] - p["l_ce_opt"]) / p["fl_width"]) ** 2)
    srs = 2.0 * op["activation"] * fl * p["f_max"] / (2.0 * p["l_ce_opt"] / p["s"] * p["h"])
    assert res["srs_limit_at_operating_point_N_per_m"]["huxley"] == pytest.approx(srs, rel=1e-12)
    assert res["srs_limit_N_per_m"]["huxley"] == pytest.approx(srs / fl, rel=1e-12)
    ks = res["dynamic_stiffness"]["huxley"]["ce"]["stiffness_N_per_m"]
    assert abs(ks[-1] / srs - 1.0) < 0.05        # at the top frequency (2 kHz)
    assert ks[0] < 0.05 * srs                       # at 1 Hz: bridges turn over, far below SRS
    assert np.all(np.diff(ks) > 0)                  # rising with frequency


@pytest.mark.parametrize("model", ["hill_expanded", "hill_simple"])
def test_hill_ce_stiffness_is_the_force_length_slope(results, model):
    cfg, res, done = results
    p = done["muscles"][model]
    op = res["operating_point"][model]
    d = (op["l_ce_m"] - p["l_ce_opt"]) / p["fl_width"]
    slope = op["activation"] * p["f_max"] * (-2.0 * d / p["fl_width"]) * math.exp(-d * d)
    assert res["fl_slope_stiffness_N_per_m"][model] == pytest.approx(slope, rel=1e-9)
    k = np.array(res["dynamic_stiffness"][model]["ce"]["kb_stiffness_N_per_m"])
    assert np.max(np.abs(k / slope - 1.0)) < 0.01
    # Re K differs only by the backward-difference velocity of the step: k + b (1 - cos wh) / h
    top = res["hill_ce_re_k_top_frequency"][model]
    assert top["measured_N_per_m"] == pytest.approx(top["predicted_from_backward_difference_N_per_m"], rel=0.01)


def test_hill_expanded_mtc_is_its_tendon_at_high_frequency(results):
    from musclesim.muscles import create, kernels as K

    cfg, res, done = results
    p = dict(done["muscles"]["hill_expanded"])
    p.pop("kind")
    m = create("hill_expanded", **p)
    op = res["operating_point"]["hill_expanded"]
    k_se = K.series_element(m.p, op["l_mtc_m"] - op["l_ce_m"])[1]
    assert res["dynamic_stiffness"]["hill_expanded"]["mtc"]["stiffness_N_per_m"][-1] == pytest.approx(k_se, rel=0.01)


def test_amplitude_is_linear(results):
    cfg, res, done = results
    for m, per in res["linearity_rel_change"].items():
        for f, lev in per.items():
            assert lev["mtc"] < 0.02, (m, f, lev)
