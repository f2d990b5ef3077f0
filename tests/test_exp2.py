"""Experiments 2a/2b through the command line (in-process, --quick): outputs, 1 vs 2 workers, and a
run stopped by a simulation limit that resumes to the same summary."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from musclesim.app import cli, runner
from musclesim.experiments import exp2, registry
from musclesim.io import read_series

KEEP = ("min_excitation", "bracket", "monotone", "evaluated")


def _run(*argv) -> int:
    return cli.main([str(a) for a in argv] + ["--no-progress"])


def _summary(folder: Path) -> dict:
    return json.loads((folder / "summary.json").read_text())


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    base = tmp_path_factory.mktemp("exp2")
    assert _run("run", "exp2a", "--quick", "--workers", "1", "--out", base / "w1") == 0
    return base


def test_quick_exp2a_writes_thresholds_checks_figures_and_record(runs):
    d = runs / "w1"
    s = _summary(d)
    r = s["results"]
    assert s["scenario"] == "exp2a" and s["models"] == ["huxley", "hill_expanded", "hill_simple", "huxley_thesis",
                                                   "hill_srs", "hill_srs_turnover"]
    assert set(r["min_excitation"]["huxley"]) == {"high_positive", "high_negative"}
    for m, row in r["min_excitation"].items():
        for reg, v in row.items():
            assert v is None or 0.0 <= v <= 1.0
            if v is not None:                     # the bracket is as narrow as the quick tolerance
                lo, hi = r["bracket"][m][reg]
                assert hi == v and 0 < hi - lo <= 0.05
    # every Hill model stabilises the high positive region at some excitation <= 1 (all grids)
    assert r["min_excitation"]["hill_expanded"]["high_positive"] is not None
    assert {c["id"] for c in s["checks"]} == set(exp2.CLAIM_KEYS)
    assert s["thesis"]["huxley_less_than_hill_expanded_high_positive_pct"]["value"] == 44.16
    # one series per stabilised (model, region), at its threshold, and it was stable there
    for run in s["runs"]:
        assert run["excitation"] == r["min_excitation"][run["model"]][run["region"]] and run["stable"]
        cols = read_series(d / run["file"])
        assert cols["t_s"][-1] == pytest.approx(2.0) and np.max(cols["ball_dev_m"][cols["t_s"] >= 1.5]) <= 1e-3
    lines = (d / "tasks" / "exp2a.jsonl").read_text().splitlines()
    assert len(lines) == 1 + r["simulations_run"]       # the config line + one line per simulation
    assert (d / "figures" / "exp2a_fig3_5.png").stat().st_size > 10_000
    assert "exp2a_fig3_5.png" in (d / "report.md").read_text()
    assert not runner.work_dir(d).exists()             # the record of the finished run lives inside it
    # the static-stiffness bound beside every threshold: on it within the tolerance, or a reason
    for m, row in r["stability_bound_detail"].items():
        for reg, det in row.items():
            assert r["stability_bound"][m][reg] == det["bound"] and det["threshold"] == r["min_excitation"][m][reg]
            assert det["agrees"] or det["why"]
    assert r["stability_bound"]["huxley"]["high_negative"] is None        # negative flank: none <= 1
    assert r["stability_bound"]["huxley"]["high_positive"] == pytest.approx(0.372, abs=1e-3)
    assert (d / "figures" / "exp2a_stability_bound.png").stat().st_size > 10_000
    assert "Static-stiffness bound" in (d / "report.md").read_text()
    # hill_srs (a control) beside Huxley: the comparison in summary.json and in the report
    av = r["augmented_vs_intrinsic"]
    for m in ("hill_srs", "hill_srs_turnover"):  # De Groote's formulation and the turnover variant, re-judged
        assert av["stable_regions"][m] == [k for k, v in r["stable_threshold"][m].items() if v is not None]
        assert av["thresholds"][m] == r["stable_threshold"][m] and av["simulation_thresholds"][m] == r["min_excitation"][m]
    # every bound sentence agrees with the linear verdict: "too slow to show" never beside a stable one
    for m, row in r["stability_bound_detail"].items():
        for reg, det in row.items():
            if "too slow to show" in (det.get("why") or ""):
                assert r["stability_verdict"][m][reg]["agreement"] != "agree", (m, reg)
            if "not a horizon effect" in (det.get("why") or ""):  # stable, and faster than the horizon
                at = r["stability_verdict"][m][reg]["linear_at"]
                assert r["stability_verdict"][m][reg]["agreement"] == "agree" and -1 / at["growth_rate_per_s"] <= r["t_end_s"]
    assert "Augmented vs intrinsic stiffness" in (d / "report.md").read_text()


def _huxley(results: dict) -> dict:
    return {k: results[k]["huxley"] for k in KEEP}


def _n_huxley_sims(folder: Path) -> int:
    keys = [json.loads(line)["key"] for line in (folder / "tasks" / "exp2a.jsonl").read_text().splitlines()]
    return sum(k.startswith(("huxley/", "example/huxley/", "linear/huxley/")) for k in keys)


# Searches are independent per (model, region): the runs below use --muscle huxley (the model whose
# verdicts are least regular) and are compared with the Huxley part of the 1-worker run.
def test_one_and_two_workers_give_identical_searches(runs):
    assert _run("run", "exp2a", "--quick", "--muscle", "huxley", "--workers", "2", "--out", runs / "w2") == 0
    a, b = _summary(runs / "w1")["results"], _summary(runs / "w2")["results"]
    assert _huxley(a) == _huxley(b)
    assert b["simulations_run"] == _n_huxley_sims(runs / "w1")
    assert a["stable_threshold"]["huxley"] == b["stable_threshold"]["huxley"]


def test_stopped_run_resumes_to_the_same_summary(runs, capsys):
    out = runs / "stopped"
    argv = ("run", "exp2a", "--quick", "--muscle", "huxley")
    assert _run(*argv, "--workers", "2", "--max-sims", "5", "--out", out) == 2
    err = capsys.readouterr().err
    assert "stopped after 5 new simulations" in err and "Traceback" not in err
    assert not out.exists()
    rec = runner.work_dir(out) / "exp2a" / "tasks.jsonl"
    assert len(rec.read_text().splitlines()) == 1 + 5   # config line + the five finished ones
    assert _run(*argv, "--workers", "1", "--resume", out) == 0
    resumed = _summary(out)["results"]
    assert _huxley(resumed) == _huxley(_summary(runs / "w1")["results"])
    assert resumed["simulations_reused"] == 5
    assert resumed["simulations_run"] == _n_huxley_sims(runs / "w1") - 5   # nothing finished was redone
    # resuming a finished run replaces it, so it needs --force (issue 17); it then simulates nothing
    assert _run(*argv, "--resume", out) == 2
    assert _run(*argv, "--resume", out, "--force") == 0
    assert _summary(out)["results"]["simulations_run"] == 0


def test_resume_refuses_another_configuration_and_a_missing_record(runs, capsys):
    assert _run("run", "exp2a", "--resume", runs / "w1", "--force") == 2      # made with --quick
    assert "another configuration" in capsys.readouterr().err
    assert not runner.work_dir(runs / "w1").exists()     # the record copied from the finished folder is gone
    assert _run("run", "exp2a", "--quick", "--resume", runs / "nothing_here") == 2
    assert "nothing to resume" in capsys.readouterr().err


def test_region_overrides_put_the_passive_ce_at_table_a3():
    cfg = registry.load("exp2b")
    hp = cfg["regions"][0]
    over = exp2.region_overrides(cfg, hp, "huxley")
    simple = exp2.region_overrides(cfg, hp, "hill_simple")
    assert over["m1"]["l_ce_opt"] == 0.13524 and over["m5"]["l_ce_opt"] == 0.29284
    assert over["m1"]["l_rest"] - over["m1"]["l_se_slack"] == pytest.approx(0.09133)
    assert over["m5"]["l_se_slack"] == pytest.approx(0.2 * 0.29284) and over["m1"]["n_bins"] == cfg["simulation"]["n_bins"] == 600
    from musclesim.sim import Simulation
    sim = Simulation.load("arm_2dof_ball", kind="hill_simple", overrides=simple)
    try:
        l_ce = sim.output("l_ce")
        assert l_ce[:4] == pytest.approx([0.09133] * 4, abs=1e-12)
        assert l_ce[4:] == pytest.approx([0.25798] * 2, abs=1e-12)
    finally:
        sim.close()
    assert math.isclose(cfg["perturbation"]["dqvel"], 0.005 * math.pi)
