"""Causes of failing checks (musclesim/experiments/causes.py)."""

from __future__ import annotations

import pytest

from musclesim.experiments import causes
from musclesim.experiments.registry import load


def test_the_thesis_percentages_of_exp2a_and_exp2b_contradict_each_other():
    # 2a: 44.16 % less (high positive), +13.95 % Huxley, +70.13 % Hill_expanded (to medium positive)
    imp = causes.implied_percentages(load("exp2a")["thesis"])
    e = imp["huxley_less_than_hill_expanded_medium_positive_pct"]
    assert e["printed"] == 46.25
    assert e["implied"] == pytest.approx(100 * (1 - (1 - 0.4416) * 1.1395 / 1.7013), rel=1e-12)
    assert e["implied"] == pytest.approx(62.6, abs=0.05)
    s = imp["huxley_less_than_hill_simple_medium_positive_pct"]
    assert s["implied"] == pytest.approx(100 * (1 - (1 - 0.6260) * 1.1395 / 1.7375), rel=1e-12)
    # 2b: 18.87 % less, Huxley unchanged, Hill_expanded +32.08 % -> 38.6 %, printed 30.00 %
    imp = causes.implied_percentages(load("exp2b")["thesis"])
    e = imp["huxley_less_than_hill_expanded_medium_positive_pct"]
    assert (e["printed"], round(e["implied"], 1)) == (30.0, 38.6)


def _summary(checks, results=None, thesis=None, config=None):
    return {"checks": checks, "results": results or {}, "thesis": thesis or {},
            "parameters": {"config": config or {}, "muscles": {}}}


def test_annotate_gives_every_failing_check_a_cause_or_none_and_clears_holding_ones():
    ok = {"id": "x", "holds": True, "numbers": {}, "cause": "stale"}
    bad = {"id": "stretch_forces_similar", "holds": False,
           "numbers": {"max_abs_difference_N": {"hill_expanded": 0.04, "hill_simple": 0.11}, "threshold_N": 0.05}}
    unknown = {"id": "made_up", "holds": False, "numbers": {}}
    sums = {"exp1a": _summary([ok, bad, unknown])}
    causes.annotate(sums)
    assert "cause" not in ok
    assert bad["cause"] == "tolerance" and "0.11 N" in bad["why"] and bad["evidence"]["threshold_N"] == 0.05
    assert unknown["cause"] is None
    assert causes.unexplained(sums) == ["exp1a/made_up"]
    assert set(causes.CAUSES) == {"physics", "seed_gap", "seed_inconsistent", "protocol_reading", "numerics",
                                  "tolerance"}
