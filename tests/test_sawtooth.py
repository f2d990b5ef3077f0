"""huxley_thesis's static force is a sawtooth in length (musclesim/experiments/sawtooth.py): the
mechanism the Exp 2 cause text reports, measured here against the continuum model."""

from __future__ import annotations

import pytest

from musclesim.experiments import exp2, registry, sawtooth


@pytest.fixture(scope="module")
def low_negative():
    cfg = registry.load("exp2a")
    region = next(r for r in cfg["regions"] if r["id"] == "low_negative")
    return sawtooth.measure(cfg["arm"]["model"], exp2.region_overrides(cfg, region, "huxley_thesis"), 0.75,
                            bins=(3000,), seeds=(0,))


def test_3000_random_bins_make_a_positive_static_stiffness_where_the_continuum_has_a_negative_one(low_negative):
    s = low_negative["summary"]["3000"]
    cont = low_negative["continuum"]
    # the continuum's steady force falls with length on the negative flank (F_L slope with the tendon) ...
    assert cont["net_slope_N_per_m"] < 0 and cont["rise_fraction"] < 0.2
    # ... huxley_thesis's rises in most steps, at the bridges' short-range stiffness (~1e5 N/m)
    assert s["rise_fraction"] > 0.6
    assert 3e4 < s["median_local_stiffness_N_per_m"] < 3e5
    assert s["net_slope_N_per_m"] > 0


def test_the_sentence_carries_the_measured_numbers(low_negative):
    st = dict(low_negative, region="low_negative")
    txt = sawtooth.describe(st)
    s = st["summary"]["3000"]
    assert f"rises in {100 * s['rise_fraction']:.0f} % of 2.5 um steps" in txt
    assert f"{s['median_local_stiffness_N_per_m'] / 1e3:.3g} kN/m" in txt
    assert f"{s['net_slope_N_per_m']:+.3g} N/m where the continuum huxley's is " \
           f"{st['continuum']['net_slope_N_per_m']:+.3g} N/m" in txt
