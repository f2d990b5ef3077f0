"""Causes of failing checks (musclesim/experiments/causes.py and each experiment's own causes hook)."""

from __future__ import annotations

import pytest

from musclesim.experiments import causes, exp2, registry
from musclesim.experiments.registry import load


def test_the_thesis_percentages_of_exp2a_and_exp2b_contradict_each_other():
    # 2a: 44.16 % less (high positive), +13.95 % Huxley, +70.13 % Hill_expanded (to medium positive)
    imp = exp2.implied_percentages(load("exp2a")["thesis"])
    e = imp["huxley_less_than_hill_expanded_medium_positive_pct"]
    assert e["printed"] == 46.25
    assert e["implied"] == pytest.approx(100 * (1 - (1 - 0.4416) * 1.1395 / 1.7013), rel=1e-12)
    assert e["implied"] == pytest.approx(62.6, abs=0.05)
    s = imp["huxley_less_than_hill_simple_medium_positive_pct"]
    assert s["implied"] == pytest.approx(100 * (1 - (1 - 0.6260) * 1.1395 / 1.7375), rel=1e-12)
    # 2b: 18.87 % less, Huxley unchanged, Hill_expanded +32.08 % -> 38.6 %, printed 30.00 %
    imp = exp2.implied_percentages(load("exp2b")["thesis"])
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
    registry.annotate(sums)
    assert "cause" not in ok
    assert bad["cause"] == "tolerance" and "0.11 N" in bad["why"] and bad["evidence"]["threshold_N"] == 0.05
    assert unknown["cause"] is None
    assert causes.unexplained(sums) == ["exp1a/made_up"]
    assert set(causes.CAUSES) == {"physics", "seed_gap", "seed_inconsistent", "protocol_reading", "numerics",
                                  "tolerance"}


def _exp2_summary(thr, bound, tol=0.005):
    mx = {m: dict(row) for m, row in thr.items()}
    res = {"min_excitation": mx, "stable_threshold": mx, "published_threshold": "stable_threshold",
           "stability_bound": bound, "tolerance": tol,
           "stability_bound_agrees": {m: {r: False for r in row} for m, row in thr.items()}}
    return _summary([{"id": "huxley_lower_than_hill", "holds": False, "numbers": {}}], results=res)


@pytest.mark.parametrize("hill_low", [0.449, 0.4866])
def test_a_bound_sentence_agrees_with_the_thresholds(hill_low):
    # the text must not say "no model needs less than the bound" beside a threshold below it
    bound = {"huxley": {"low_positive": 0.4843, "low_negative": None},
             "hill_expanded": {"low_positive": 0.4843, "low_negative": None}}
    thr = {"huxley": {"low_positive": 0.4866, "low_negative": None},
           "hill_expanded": {"low_positive": hill_low, "low_negative": None}}
    s = _exp2_summary(thr, bound)
    registry.annotate({"exp2b": s})
    c = s["checks"][0]
    below = hill_low < 0.4843 - 0.005
    assert ("none of them needs less co-contraction than the bound" in c["why"]) == (not below)
    assert "no model needs less" not in c["why"] and "of the controls" not in c["why"]
    assert bool(c["evidence"]["below_bound"]) == below
    if below:
        assert "hill_expanded low_positive 0.449 vs bound 0.4843" in c["why"]
    # the on-bound count counts regions with a threshold only (not the two 'none' regions)
    assert f"{1 + (not below)} of the 2 simulation thresholds" in c["why"]
    assert "in 2 regions neither the bound nor a threshold is reached" in c["why"]


def test_a_control_below_its_bound_is_named_and_no_sentence_says_no_model():
    # hill_srs (De Groote's element: a stiffness the bound leaves out) far below the bound; the thesis's
    # models on it: the text says the thesis's models need no less, and names the control apart
    bound = {m: {"high_positive": 0.2255} for m in ("huxley", "hill_expanded", "hill_srs")}
    thr = {"huxley": {"high_positive": 0.2283}, "hill_expanded": {"high_positive": 0.2280},
           "hill_srs": {"high_positive": 0.0078}}
    s = _exp2_summary(thr, bound)
    registry.annotate({"exp2b": s})
    c = s["checks"][0]
    assert "none of them needs less co-contraction than the bound" in c["why"]
    assert "of the controls, hill_srs high_positive 0.0078 vs bound 0.2255 lie below it" in c["why"]
    assert c["evidence"]["below_bound"] == {} and c["evidence"]["controls_below_bound"] == {
        "hill_srs": {"high_positive": [0.0078, 0.2255]}}


def test_checks_carry_a_verdict_and_inconclusive_keeps_holds_null():
    from musclesim.experiments.base import check, verdict_counts

    cfg = {"claims": {"k": {"claim": "c", "source": "s"}}}
    a = check(cfg, "k", True, "crit")
    b = check(cfg, "k", False, "crit")
    c = check(cfg, "k", True, "crit", inconclusive="did not converge (13 %)")
    assert (a["verdict"], a["holds"]) == ("holds", True)
    assert (b["verdict"], b["holds"]) == ("does_not_hold", False)
    assert (c["verdict"], c["holds"], c["numbers"]["holds_if_conclusive"]) == ("inconclusive", None, True)
    assert c["inconclusive_because"] == "did not converge (13 %)"
    assert verdict_counts([a, b, c, c]) == {"holds": 1, "does_not_hold": 1, "inconclusive": 2}


def test_a_check_that_flips_inside_the_hill_range_is_a_seed_gap():
    c = {"id": "huxley_top_peak_higher", "holds": False, "numbers": {},
         "hill_controls": {"verdicts": {"v_vm=0.5": False, "v_vm=2": True}, "fraction": 0.5, "ci95": [0.1, 0.9],
                           "n": 2, "flips": ["v_vm=2"]}}
    s = _summary([c], results={"hill_controls": {}})
    causes._hill_gap(c)
    assert c["cause"] == "seed_gap" and "flips inside the plausible range" in c["why"] and "v_vm=2" in c["why"]
    steady = {"id": "x", "holds": False, "numbers": {}, "cause": "physics", "why": "w",
              "hill_controls": {"verdicts": {"v_vm=2": False}, "fraction": 0.0, "ci95": [0, 0.8], "n": 1, "flips": []}}
    causes._hill_gap(steady)
    assert steady["cause"] == "physics" and s


def _bound_row(lam_srs=None, k_srs=None):
    run = {"excitation": 0.0078, "stable": True, "lambda_min": -12.6, "lambda_min_srs": lam_srs,
           "k_srs_N_per_m": k_srs or [0.0, 0.0], "k_ce_N_per_m": [50.0, 60.0], "efold_s": 0.085,
           "damping_for_efold_t_end_N_m_s_per_rad": 126.0, "max_dev_window_m": 1.5e-5,
           "outward_velocity_rad_per_s": -5.5e-6, "reason": None, "t_stop_s": None}
    return {"contradicting_runs": [run], "kind": "hill_srs"}


CRIT = {"band": 1e-3, "outward_velocity_tol": 3.125e-5, "t_end": 10.0}


@pytest.mark.parametrize("agreement", ["agree", "false_positive", None])
def test_the_bound_sentence_follows_the_linear_verdict(agreement):
    """'Too slow to show within 10 s' only where no linear verdict says stable: beside a stable linear
    verdict the sentence says it is not a horizon effect, with the growth rate and what the bound omits."""
    from musclesim.experiments.stability_bound import why

    lin = None if agreement is None else {"agreement": agreement, "at": "0.0078",
                                          "linear_at": {"growth_rate_per_s": -0.504 if agreement == "agree" else 0.03}}
    txt = why(_bound_row(lam_srs=3.2, k_srs=[812.0, 1630.0]), CRIT, linear=lin)
    slow = "too slow to show within 10 s" in txt
    assert slow == (agreement != "agree")
    if agreement == "agree":
        assert "not a horizon effect" in txt and "growth rate -0.504 1/s" in txt
        assert "k_SRS = 812-1.63e+03 N/m per muscle" in txt and "lambda_min = 3.2 N m/rad > 0" in txt
    # without the element's numbers (another model) the sentence names no SRS
    assert "SRS" not in why(_bound_row(), CRIT, linear=lin)


def test_a_stable_verdict_slower_than_the_horizon_is_marginal_not_a_stiffness():
    from musclesim.experiments.stability_bound import why

    lin = {"agreement": "agree", "at": "0.4609", "linear_at": {"growth_rate_per_s": -0.0125}}
    txt = why(_bound_row(), CRIT, linear=lin)
    assert "marginally stable" in txt and "decay time 80 s, longer than the 10 s horizon" in txt
    assert "not a horizon effect" not in txt and "too slow to show" not in txt
