"""Hill-side controls (musclesim/experiments/hill_controls.py): the Hill runs at the ends of the
reconstructed constants' ranges, spliced with the nominal Huxley runs."""

from __future__ import annotations

from musclesim.experiments import exp1c, hill_controls, registry
from musclesim.experiments.protocol import RunOptions


def test_controls_rerun_only_the_hill_models_and_record_each_verdict(tmp_path):
    cfg = registry.load("exp1c", quick=True)
    cfg["hill_controls"] = {"models": ["hill_expanded"],
                            "v_vm": {"range": [0.5, 2.0], "source": "test"}}
    outcome = exp1c.run(cfg, ["huxley", "hill_expanded"], RunOptions(scenario="exp1c", work=tmp_path / "w"))
    seen = []

    def run(c, variants, opts):
        seen.append((list(variants), c["ensemble_draw"]["values"]))
        return exp1c.run(c, variants, opts)

    res, checks = exp1c.analysis._analyse(cfg, outcome)
    hc = hill_controls.attach(cfg, outcome, checks, run=run, analyse=exp1c.analysis._analyse)
    assert seen == [(["hill_expanded"], {"v_vm": 0.5}), (["hill_expanded"], {"v_vm": 2.0})]
    assert hc["points"] == ["v_vm=0.5", "v_vm=2"]
    for c in checks:
        h = c["hill_controls"]
        assert set(h["verdicts"]) == {"v_vm=0.5", "v_vm=2"} and h["n"] == 2
        assert h["flips"] == [p for p, v in h["verdicts"].items() if v != c["holds"]]
        assert "Hill-side controls:" in c["criterion"]
