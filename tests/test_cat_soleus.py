"""The cat soleus muscle-tendon unit (musclesim/experiments/cat_soleus.py): the values read from the
data are what the data give, and the reference length puts the fully active CE at its optimum."""

from __future__ import annotations

import numpy as np
import pytest

from musclesim.experiments import cat_soleus as C, cat_soleus_data as D
from musclesim.muscles import OUT_FORCE, OUT_L_CE, create


def _eq(variant, l_mtc, a):
    o = C.overrides(variant)
    if variant == "huxley":
        o["n_bins"] = 60
    m = create(variant, **o)
    s = m.initial_state(l_mtc, a)
    return m.evaluate(s, l_mtc)


def test_values_read_from_the_data():
    h = D.herzog_leonard2002()
    t43 = h[3.0]["43"]
    assert C.value("f_max") == pytest.approx(t43.force.max() - np.median(t43.force[:50]), rel=1e-3)
    t49 = h[3.0]["49"]
    passive = float(np.median(t49.force[-100:]))
    out = _eq("huxley", C.l_ref() + 1e-3 * float(np.median(t49.length[-100:])), 0.0)
    assert out[OUT_FORCE] == pytest.approx(passive, rel=2e-3)


@pytest.mark.parametrize("variant", ["huxley", "hill_expanded", "hill_simple"])
def test_reference_length_is_the_optimum_under_f_max(variant):
    out = _eq(variant, C.l_ref(), 1.0)
    assert out[OUT_L_CE] == pytest.approx(C.value("l_ce_opt"), rel=1e-6)
    assert out[OUT_FORCE] == pytest.approx(C.value("f_max"), rel=1e-3)


def test_literature_values():
    assert C.value("l_ce_opt") == pytest.approx(0.042857, rel=1e-4)
    assert C.value("l_se_slack") == pytest.approx(0.030451, rel=1e-4)
    assert C.overrides("hill_expanded")["v_vm"] == pytest.approx(4.5 * 0.042857, rel=1e-4)
    assert "v_vm" not in C.overrides("huxley")
