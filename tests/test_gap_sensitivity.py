"""Exp 2: the static-stiffness bound under the seeds' gap choices (no simulation: the bound alone)."""

from __future__ import annotations

import pytest

from musclesim.experiments import exp2, registry
from musclesim.experiments.gap_sensitivity import sensitivity, table
from musclesim.experiments.stability_bound import bound_for


@pytest.fixture(scope="module")
def exp2a():
    cfg = registry.load("exp2a")
    regions = [r["id"] for r in cfg["regions"]]
    return cfg, regions, sensitivity(cfg, ["huxley", "hill_expanded", "hill_simple"], regions,
                                     task_args=exp2.task_args)


def test_as_run_row_is_the_scenarios_bound(exp2a):
    cfg, regions, gs = exp2a
    row = gs["choices"][0]
    assert row["label"] == "as run" and row["set"] == {}
    for r in regions:
        a = exp2.task_args(cfg, "huxley", r, 0.0)
        assert row["bound"]["huxley"][r] == bound_for(a["model"], a["kind"], a["overrides"])["activation"]


def test_bound_scales_with_one_over_f_max_where_the_tendon_is_stiff(exp2a):
    """The muscle term of K is a F_max (F_L slope in series with a tendon whose stiffness also scales
    with F_max): the least activation that beats gravity scales as 1/F_max (600 N -> 2000 N: x 0.3)."""
    _, _, gs = exp2a
    base = {c["label"]: c for c in gs["choices"]}["as run"]["bound"]["huxley"]["high_positive"]
    big = {c["label"]: c for c in gs["choices"]}["F_max 2000 N"]["bound"]["huxley"]["high_positive"]
    assert big / base == pytest.approx(600.0 / 2000.0, abs=0.01)


def test_no_gap_choice_reaches_the_negative_regions(exp2a):
    _, _, gs = exp2a
    for c in gs["choices"]:
        for m in gs["models"]:
            assert c["bound"][m]["low_negative"] is None and c["bound"][m]["high_negative"] is None, c["label"]


def test_table_lists_every_choice(exp2a):
    cfg, regions, gs = exp2a
    text = table({"gap_sensitivity": gs}, regions, {r["id"]: r["label"] for r in cfg["regions"]})
    assert all(f"| {c['label']} |" in text for c in gs["choices"]) and "kick reading" in text
