"""The muscle-kind table (musclesim/muscles/kinds.py) is the one place a kind is declared: create,
pack, Muscle, the public lists, the variants, the CLI choices and the kernel dispatch all agree with it."""

from __future__ import annotations

import ast
import dataclasses
from pathlib import Path

import numpy as np
import pytest

from musclesim.muscles import KIND_SUMMARY, KINDS, HillParams, HillSrsParams, HuxleyParams, Muscle, create, kinds, pack
from musclesim.muscles import kernels as K
from musclesim.muscles import params_class

ROOT = Path(__file__).resolve().parents[1]


def test_public_names_come_from_the_table():
    assert KINDS == tuple(s.name for s in kinds.TABLE) == kinds.KINDS
    assert dict(KIND_SUMMARY) == {s.name: s.summary for s in kinds.TABLE}
    assert len(set(KINDS)) == len(KINDS) == 6
    for s in kinds.TABLE:
        assert params_class(s.name) is s.params
        assert kinds.spec(s.name) is s


def test_unknown_kind_names_the_kinds():
    with pytest.raises(ValueError, match=r"unknown muscle kind 'hux'; valid kinds: huxley, hill_expanded"):
        kinds.spec("hux")
    with pytest.raises(ValueError, match="unknown muscle kind"):
        create("hux")


def test_create_uses_each_kinds_code_packer_and_base():
    for s in kinds.TABLE:
        m = create(s.name)
        assert m.kind == s.name and m.kind_id == s.code and type(m.params) is s.params
        assert np.array_equal(m.p, pack(m.params))      # pack of a bare parameter set picks the same packer
        for f in s.fields():                             # the kind's defaults, its base applied
            assert getattr(m.params, f.name) == f.default
    simple = create("hill_simple")
    assert simple.params == HillParams(tendon="rigid", parallel_element=False)
    assert create("hill_simple", tendon="compliant").params.tendon == "compliant"  # base is overridable


def test_state_sizes_are_the_documented_layouts():
    """layout.py's docstring: Huxley 39 slots + 3 per bin; thesis 8 + 2 per position; DM 6; Hill 3; SRS 4."""
    assert create("huxley").state_size == 39 + 3 * 600
    assert create("huxley", n_bins=120).state_size == 39 + 3 * 120
    assert create("huxley_thesis", n_bins=600).state_size == 8 + 2 * 600
    assert create("huxley_dm").state_size == 6
    assert create("hill_expanded").state_size == create("hill_simple").state_size == 3
    assert create("hill_srs").state_size == 4
    # of which derived tables (the engine plugin keeps them out of plugin_state): Huxley's two power tables
    assert create("huxley").table_size == 2 * 600 and create("huxley", n_bins=120).table_size == 2 * 120
    assert all(create(k).table_size == 0 for k in KINDS if k != "huxley")
    for kind in KINDS:  # the state the kernels initialise is exactly that long and finite
        m = create(kind, n_bins=600) if "n_bins" in {f.name for f in kinds.spec(kind).fields()} else create(kind)
        s = m.initial_state(0.32, 0.5)
        assert s.shape == (m.state_size,) and np.all(np.isfinite(s[:3]))


def test_muscle_refuses_another_kinds_parameters():
    with pytest.raises(TypeError, match="muscle kind 'hill_expanded' takes HillParams, got HillSrsParams"):
        Muscle("hill_expanded", HillSrsParams())
    with pytest.raises(TypeError, match="takes HuxleyThesisParams, got HuxleyParams"):
        Muscle("huxley_thesis", HuxleyParams())
    assert Muscle("hill_simple", HillParams()).kind_id == kinds.spec("hill_expanded").code


def test_fields_carry_units_ranges_and_defaults():
    f = {x.name: x for x in kinds.spec("huxley").fields()}
    assert (f["g3"].unit, f["g3"].range, f["g3"].default) == ("1/s", "[0, inf)", 305.0962)
    assert (f["f_max"].unit, f["f_max"].range) == ("N", "(0, inf)")
    assert f["tendon"].range == "" and f["tendon"].default == "compliant"
    v = {x.name: x for x in kinds.spec("hill_expanded").fields()}["v_er"]
    assert v.range == "[0, 1)"
    assert [x.name for x in kinds.spec("hill_srs").fields()] == [x.name for x in dataclasses.fields(HillSrsParams)]


def test_unknown_parameter_lists_the_valid_ones():
    with pytest.raises(ValueError, match=r"unknown parameter\(s\) n_bins for muscle kind 'hill_simple'; valid: a_min"):
        create("hill_simple", n_bins=60)


def _dispatch_codes(fn_name: str) -> tuple[set[str], int]:
    """The layout names compared with ``kind`` in kernels.<fn_name>'s if-chain, and its number of else branches."""
    tree = ast.parse((ROOT / "musclesim" / "muscles" / "kernels.py").read_text())
    fn = next(n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == fn_name)
    names, n_else = set(), 0
    node = fn.body[0]
    while isinstance(node, ast.If):
        names.add(node.test.comparators[0].id)
        n_else += 0 if node.orelse and isinstance(node.orelse[0], ast.If) else 1
        node = node.orelse[0] if node.orelse else None
    return names, n_else


@pytest.mark.parametrize("fn_name", ["init_any", "step_any", "evaluate_any"])
def test_every_code_has_one_branch_of_the_kernel_dispatch(fn_name):
    """numba dispatches through one static if-chain (kinds.py says why); its branches cover the
    table's codes, each once, with Hill (the one code not compared) as the else branch."""
    names, n_else = _dispatch_codes(fn_name)
    compared = {getattr(K, n) for n in names}
    codes = {s.code for s in kinds.TABLE}
    assert n_else == 1 and len(compared) == len(names)
    assert compared | {K.KIND_HILL} == codes and K.KIND_HILL not in compared
    for s in kinds.TABLE:
        assert kinds.by_code(s.code).code == s.code


def test_variants_and_cli_choices_follow_the_table():
    from musclesim.experiments.variants import CONTROLS, MUSCLE_CHOICES, VARIANTS

    assert MUSCLE_CHOICES == (*KINDS, "all")
    # the table's controls, then hill_srs's turnover formulation (a variant of that kind, not a kind)
    assert CONTROLS == ("huxley_thesis", "huxley_dm", "hill_srs", "hill_srs_turnover")
    assert VARIANTS["hill_srs_turnover"].kind == "hill_srs"
    for s in kinds.TABLE:
        v = VARIANTS[s.name]
        assert (v.kind, v.label, v.color, v.options) == (s.name, s.label, s.color, {})
    assert list(VARIANTS)[:len(KINDS)] == list(KINDS)


_ONE_KIND = """
import numpy as np
from musclesim.muscles import create, simulate, huxley, huxley_dm, huxley_thesis, hill
t = np.arange(0.0, 0.01, 1e-4)
m = create("hill_simple")
r = simulate(m, t, np.full_like(t, m.min_l_mtc + m.params.l_ce_opt), excitation=0.5)
m.step(m.initial_state(m.min_l_mtc + m.params.l_ce_opt, 0.1), m.min_l_mtc + m.params.l_ce_opt, 0.0, 0.2, 1e-4)
print("SIGS", [len(f.signatures) for f in (hill.hill_step, huxley.huxley_step, huxley_thesis.thesis_step,
                                           huxley_dm.dm_step, hill.hill_srs_step)])
"""


def test_a_kinds_entry_points_load_that_kinds_kernels_only(tmp_path):
    """``simulate`` and ``Muscle`` run through the kind's own entry points (``KindSpec.kernels``):
    in a fresh process with an empty numba cache that runs only Hill_simple, Hill's step kernel is
    compiled and no other kind's step kernel is, so a first run of one kind does not pay the
    others' compile. (With a full cache nothing would show: a function loaded from the cache brings
    its callees' code along, their dispatchers stay empty.)"""
    import os
    import subprocess
    import sys

    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba"))
    out = subprocess.run([sys.executable, "-c", _ONE_KIND], capture_output=True, text=True, timeout=600, env=env)
    assert out.returncode == 0, out.stderr[-3000:]
    line = [ln for ln in out.stdout.splitlines() if ln.startswith("SIGS ")][-1]
    assert line == "SIGS [1, 0, 0, 0, 0]", line
    assert kinds.spec("hill_simple").kernels is kinds.spec("hill_expanded").kernels  # one code, one set
