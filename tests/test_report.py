"""The report: agreement rules, the comparison table, and figures rebuilt from saved files."""

from __future__ import annotations

import json

import numpy as np
import pytest

from musclesim.app import report
from musclesim.io import read_series, write_series


def entry(value, compare="rel", rel_tol=0.25):
    return {"quantity": "q", "value": value, "unit": "N/m", "source": "3.1.2", "compare": compare, "rel_tol": rel_tol}


@pytest.mark.parametrize("thesis,ours,expected", [
    (entry(0.414), 0.5, True),                 # +21 % inside 25 %
    (entry(0.414), 0.52, False),               # +26 %
    (entry(0.414), -0.414, False),
    (entry(0.414), None, None),
    (entry(3.9653, rel_tol=0.0), 3.9653, True),
    (entry([23.0, 50.0], "overlap"), [9.1, 20.0], False),
    (entry([23.0, 50.0], "overlap"), [9.1, 23.0], True),
    (entry([23.0, 50.0], "overlap"), 40.0, True),
    (entry(266.78, rel_tol=0.001), {"huxley": 266.78, "hill_expanded": 266.48}, False),   # -0.11 %
    (entry(266.78, rel_tol=0.001), {"huxley": 266.78, "hill_expanded": 266.60}, True),
    (entry(1.0, "none"), 5.0, None),
])
def test_agrees(thesis, ours, expected):
    assert report.agrees(thesis, ours) is expected


def test_fmt():
    assert report.fmt(0.41449, "N/m") == "0.4145 N/m"
    assert report.fmt([23.0, 50.0], "ms") == "23 to 50 ms"
    assert report.fmt({"huxley": 1.0, "hill_simple": 2.5}) == "huxley: 1; hill_simple: 2.5"
    assert report.fmt(None) == "n/a"


def test_comparison_rows_have_one_row_per_value_and_conclusion():
    s = {"thesis": {"stiffness_ratio": entry(3.9653)},
         "results": {"stiffness_ratio": 0.745},
         "checks": [{"id": "c", "claim": "Huxley is stiffer", "source": "3.1.2", "holds": False,
                     "criterion": "k_H > k_E", "numbers": {"k_H": 101.25, "k_E": 135.9}, "cause": "physics",
                     "also": ["numerics"], "why": "Hill's damper locks against the tendon", "evidence": {"k": 1.0}}]}
    rows = report.comparison_rows(s)
    assert rows[0][1:] == ("3.965 N/m", "0.745 N/m", "**no** (rel, tolerance 25 %)")
    claim, thesis, ours, verdict, cause = rows[1]
    assert (claim, thesis, ours, verdict) == ("Huxley is stiffer", "holds [3.1.2]", "k_H = 101.2; k_E = 135.9",
                                              "**does not hold**")
    assert cause == "physics: " + report.CAUSE_PHRASES["physics"] + " (also numerics)"
    # the criterion and the cause's reasoning are in the evidence block, not in the row
    assert "k_H > k_E" not in " ".join(rows[1]) and "tendon" not in " ".join(rows[1])
    block = report.evidence_block(s)
    assert block.startswith("<details>") and "Criterion: k_H > k_E" in block and "locks against the tendon" in block


@pytest.mark.parametrize("check,expected", [
    ({"holds": True}, "holds"), ({"holds": False}, "does_not_hold"), ({"holds": None}, "inconclusive"),
    ({"holds": False, "verdict": "inconclusive"}, "inconclusive"),   # the summary's own verdict wins
])
def test_verdict_is_read_or_derived(check, expected):
    assert report.verdict(check) == expected


def _long_summary(n_checks=6):
    """A scenario whose checks all cite the same long evidence and carry long claims and numbers."""
    evidence = {f"segment_{i}_stiffness_N_per_m": {"huxley": 93.0 + i, "hill_expanded": 136.0 + i,
                                                    "hill_simple": -3.6} for i in range(12)}
    checks = [{"id": f"c{i}", "claim": "The Huxley model displays a peak stiffness higher than " * 6, "source": "3.1.2",
               "holds": i % 3 == 0 or None if i % 3 != 1 else False, "criterion": "max k_H > max k_E " * 10,
               "numbers": {f"k_{j}": [float(j)] * 20 for j in range(8)}, "cause": "physics", "also": ["numerics"],
               "why": "a long sentence " * 30, "evidence": evidence} for i in range(n_checks)]
    checks[0]["ensemble"] = {"fraction": 0.5, "ci95": [0.2, 0.8], "n": 10}
    return {"scenario": "exp1b", "description": "Exp 1b: dynamic stiffness " * 20, "models": ["huxley"],
            "parameters": {"config": {"source": "3.1.2"}, "quick": True}, "wall_seconds": 1.0, "seed": 1,
            "version": "0", "thesis": {"q": {**entry([1.0] * 40), "quantity": "peak " * 80, "note": "n " * 100}},
            "results": {"q": [2.0] * 40}, "checks": checks, "ensemble": {"checks": True}}


def test_no_report_row_is_longer_than_600_characters_and_evidence_is_shown_once():
    s = _long_summary()
    rows = [report._row(r) for r in report.comparison_rows(s)]
    rows += [ln for ln in report.evidence_block(s).splitlines() if ln.startswith("|")]
    rows += [ln for ln in report.headline([(None, s)]) if ln.startswith("|")]
    assert max(len(r) for r in rows) <= report.MAX_ROW == 600
    block = report.evidence_block(s)
    assert block.count("segment_3_stiffness_N_per_m") == 1      # six checks cite it, it is listed once
    assert all("segment_3" not in r for r in report.claim_rows(s))


def test_headline_counts_each_verdict():
    s = _long_summary()
    text = "\n".join(report.headline([(None, s)]))
    assert text.startswith("**2 of 6 published conclusions tested hold in our data.** 2 do not hold, 2 are inconclusive.")
    assert "| 2 | 2 | 2 | 0 of 1 |" in text


def test_series_round_trip(tmp_path):
    cols = {"t_s": np.array([0.0, 1e-4, 2e-4]), "force_N": np.array([0.1234567890123, -2.0, 3e-9])}
    write_series(tmp_path / "a.csv", cols)
    assert (tmp_path / "a.csv").read_text().splitlines()[0] == "t_s,force_N"
    back = read_series(tmp_path / "a.csv")
    np.testing.assert_allclose(back["force_N"], cols["force_N"], rtol=1e-11)


def test_report_is_made_from_the_files(tmp_path):
    """Editing a saved series changes the rebuilt figure; editing summary.json changes the table."""
    from musclesim.app.runner import RunRequest, run_scenario_into
    folder = tmp_path / "c"
    folder.mkdir()
    run_scenario_into(folder, "exp1c", RunRequest("exp1c", muscle="hill_simple", quick=True, progress=False))
    md = report.build([folder], folder / "report.md")
    png = folder / "figures" / "exp1c_fig3_3.png"
    img = _pixels(png)
    assert img.std() > 0.05                                          # not blank
    first = png.read_bytes()
    # change the saved data: the figure changes, without any simulation
    f = folder / "series" / "hill_simple_v800mm_s.csv"
    cols = read_series(f)
    cols["force_N"] = cols["force_N"] * 0.5
    write_series(f, cols)
    report.build([folder], folder / "report.md")
    assert png.read_bytes() != first
    # change summary.json: the table follows it
    s = json.loads((folder / "summary.json").read_text())
    s["checks"][0]["holds"] = not s["checks"][0]["holds"]
    s["checks"][0]["verdict"] = "holds" if s["checks"][0]["holds"] else "does_not_hold"
    (folder / "summary.json").write_text(json.dumps(s))
    text = report.build([folder], folder / "report.md").read_text()
    verdict = "does not hold" if not s["checks"][0]["holds"] else "holds:"
    assert verdict in text
    assert md == folder / "report.md"


def _pixels(png):
    import matplotlib.image as mpimg
    return np.asarray(mpimg.imread(png))[..., :3]
