"""The validation suite (kirsch1994 + herzog_leonard2002): listed, kept out of 'run thesis', runs
end to end with --quick into one report with figures, and every check that does not hold has a cause."""

from __future__ import annotations

import json

import pytest

from musclesim.app import runner
from musclesim.experiments import registry
from musclesim.experiments.causes import CAUSES


def test_registered_as_a_suite_outside_thesis():
    assert registry.SUITES["validation"] == ("kirsch1994", "herzog_leonard2002")
    assert not set(registry.SUITES["validation"]) & set(registry.SUITES["thesis"])
    assert "validation" in registry.names() and registry.names()[-1] == "thesis"


@pytest.fixture(scope="module")
def suite(tmp_path_factory):
    out = tmp_path_factory.mktemp("v") / "validation"
    runner.run(runner.RunRequest("validation", out=out, quick=True, progress=False))
    return out


def test_quick_suite(suite):
    summary = json.loads((suite / "summary.json").read_text())
    assert summary["parameters"]["parts"] == ["kirsch1994", "herzog_leonard2002"]
    report = (suite / "report.md").read_text()
    for fig in ("kirsch1994/figures/kirsch1994_fig12.png", "kirsch1994/figures/kirsch1994_fig3.png",
                "herzog_leonard2002/figures/herzog_leonard2002_27mm_per_s.png",
                "herzog_leonard2002/figures/herzog_leonard2002_enhancement.png"):
        assert (suite / fig).is_file(), fig
    assert "Kirsch et al. 1994, soleus" in report and "Herzog & Leonard 2002" in report
    failing = [c for c in summary["checks"] if not c["holds"]]
    assert failing, "the Hill and Huxley kinds are expected to miss force enhancement"
    for c in failing:
        assert c["cause"] in CAUSES, (c["scenario"], c["id"], c.get("model"))
        assert c["evidence"]
    # a cross-bridge model without titin lacks lasting force enhancement, with numbers to show it
    rfe = [c for c in failing if c["id"] == "rfe_9mm" and c["model"] == "huxley"]
    assert rfe and rfe[0]["cause"] == "physics" and "titin" in rfe[0]["why"]
