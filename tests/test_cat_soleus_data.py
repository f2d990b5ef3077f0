"""The shipped cat soleus data (data/cat_soleus/): found through musclesim.resources, read through the
project's file readers, classified from their own columns; bad files give one clear error."""

from __future__ import annotations

import hashlib
import re

import numpy as np
import pytest

from musclesim.experiments import cat_soleus_data as D
from musclesim.resources import data_dir, data_path


def test_files_are_the_published_ones():
    """The README's SHA-256 list covers every shipped CSV and matches it (copied unchanged)."""
    folder = data_dir() / D.DATASET
    text = (folder / "README.md").read_text(encoding="utf-8")
    listed = dict((p, h) for h, p in re.findall(r"^([0-9a-f]{64})  (\S+)$", text, flags=re.M))
    shipped = sorted(str(p.relative_to(folder)) for p in folder.glob("*/*.csv"))
    assert sorted(listed) == shipped and len(shipped) == 8
    for rel, digest in listed.items():
        assert hashlib.sha256((folder / rel).read_bytes()).hexdigest() == digest
    assert "MIT License" in (folder / "LICENSE-digitisation-MIT.txt").read_text(encoding="utf-8")


def test_kirsch_curves():
    k = D.kirsch1994()
    soleus = k["fig12_k"]["soleus"]
    assert len(soleus["x"]) == 40 and np.all(np.diff(soleus["x"]) >= 0)
    # Kirsch's headline: K grows about linearly with force (correlation of the digitised points)
    assert np.corrcoef(soleus["x"], soleus["y"])[0, 1] > 0.9
    assert set(k["fig3_gain"]) == {"90Hz", "15Hz"}
    assert np.all(k["fig3_coherence"]["90Hz"]["y"] <= 1.05)


def test_herzog_trials_and_their_kinds():
    h = D.herzog_leonard2002()
    assert sorted(h) == [3.0, 9.0, 27.0]
    kinds = {v: sorted((tid, D.classify(t)["kind"]) for tid, t in tr.items()) for v, tr in h.items()}
    assert kinds[3.0] == [("43", "isometric"), ("44", "isometric"), ("45", "active_stretch"),
                          ("47", "active_stretch"), ("49", "passive_stretch"), ("50", "active_stretch")]
    assert [k for _, k in kinds[27.0]].count("passive_stretch") == 1
    t50 = h[3.0]["50"]
    assert len(t50.t) == 1500 and t50.t[-1] == pytest.approx(14.99)  # rows without a time are left out
    c = D.classify(h[3.0]["45"])
    assert c["start_mm"] == pytest.approx(6.0, abs=0.15) and c["end_mm"] == pytest.approx(9.0, abs=0.15)


@pytest.mark.parametrize("text,words", [
    ("x,Curve1\n1,2\n1,abc\n", ["line 3", "'abc' is not a number"]),
    ("y,Curve1\n1,2\n", ["line 1", "block header"]),
    ("x,Curve1\n1,2,3\n", ["line 2", "2 comma-separated cells"]),
    ("", ["no curves"]),
])
def test_bad_curve_files(tmp_path, text, words):
    p = tmp_path / "f.csv"
    p.write_text(text)
    with pytest.raises(D.CatSoleusDataError) as e:
        D.read_curves(p)
    for w in words:
        assert w in str(e.value)
    assert str(p) in str(e.value)


@pytest.mark.parametrize("text,words", [
    ("Time (s),F1 (N),L1 (mm)\n0,1,2\n0.01,,2\n0.02,1,2\n", ["line 4", "after a blank cell"]),
    ("Time,F1 (N),L1 (mm)\n0,1,2\n", ["line 1", "Time (s)"]),
    ("Time (s),F1 (N),L2 (mm)\n0,1,2\n0.01,1,2\n", ["line 1", "one trial"]),
    ("Time (s),F1 (N),L1 (mm)\n0,1,2\n0.01,1,2\n0.03,1,2\n", ["not uniformly increasing"]),
])
def test_bad_trial_files(tmp_path, text, words):
    p = tmp_path / "f.csv"
    p.write_text(text)
    with pytest.raises(D.CatSoleusDataError) as e:
        D.read_trials(p)
    for w in words:
        assert w in str(e.value)


def test_a_missing_data_file_names_what_is_there():
    with pytest.raises(FileNotFoundError, match="fig12_k.csv"):
        data_path(D.DATASET, "kirsch1994", "nope.csv")
