"""``musclesim run SCENARIO --set KEY=VALUE``: scenario keys and muscle parameters from the command line."""

from __future__ import annotations

import json

import pytest

from musclesim.app import cli
from musclesim.experiments.overrides import merge_spec, parse
from musclesim.io import UserError


def test_parse_nests_dotted_keys_and_reads_toml_values():
    o = parse(["search.tolerance=0.01", "search.coarse=[0.0, 0.5]", "arm.model=arm_2dof_ball",
               "spec.*.f_max=2000", "spec.m1.tendon=\"rigid\""])
    assert o.scenario == {"search": {"tolerance": 0.01, "coarse": [0.0, 0.5]}, "arm": {"model": "arm_2dof_ball"}}
    assert o.spec == {"*": {"f_max": 2000}, "m1": {"tendon": "rigid"}}
    assert o.record()["set"][0] == "search.tolerance=0.01"


@pytest.mark.parametrize("item, words", [
    ("tolerance", "KEY=VALUE"),
    ("search..tolerance=1", "KEY=VALUE"),
    ("search.tolerance=", "no value"),
    ("spec.f_max=2", "spec.MUSCLE.PARAM"),
    ("thesis.stiffness_ratio=3.97", "not settable"),
    ("claims.x=1", "not settable"),
])
def test_parse_refuses_malformed(item, words):
    with pytest.raises(UserError, match=words):
        parse([item])


def test_merge_spec_user_values_win_and_star_reaches_every_muscle():
    cfg = {"muscle_spec": {"*": {"f_max": 2000.0}, "m2": {"se_strain": 0.04}}}
    out = merge_spec({"m1": {"l_ce_opt": 0.3, "f_max": 1.0}, "m2": {"l_ce_opt": 0.25}}, cfg)
    assert out["m1"] == {"l_ce_opt": 0.3, "f_max": 2000.0}
    assert out["m2"] == {"l_ce_opt": 0.25, "f_max": 2000.0, "se_strain": 0.04}
    assert out["*"] == {"f_max": 2000.0}
    assert merge_spec({"m1": {"a": 1}}, {}) == {"m1": {"a": 1}}


def _run(tmp_path, name, *extra):
    out = tmp_path / name
    rc = cli.main(["run", "exp1b", "--quick", "--muscle", "hill_expanded", "--no-progress", "--out", str(out), *extra])
    assert rc == 0
    return json.loads((out / "summary.json").read_text())


def test_set_changes_the_run_and_is_recorded(tmp_path):
    """F_max scales every force of the Hill muscle-tendon complex exactly (the tendon curve is F_max
    times a function of strain): --set muscle.f_max=2 doubles the force, and spec.*.f_max=2 is the
    same change through the muscle parameters."""
    base = _run(tmp_path, "base")
    two = _run(tmp_path, "two", "--set", "muscle.f_max=2")
    spec = _run(tmp_path, "spec", "--set", "spec.*.f_max=2")
    f0 = base["results"]["force_at_onset_N"]["hill_expanded"]
    f2 = two["results"]["force_at_onset_N"]["hill_expanded"]
    assert f2 == pytest.approx(2.0 * f0, rel=1e-9)
    assert spec["results"]["force_at_onset_N"] == two["results"]["force_at_onset_N"]
    assert two["parameters"]["overrides"]["set"] == ["muscle.f_max=2"]
    assert two["parameters"]["config"]["muscle"]["f_max"] == 2
    assert spec["parameters"]["overrides"]["spec"] == {"*": {"f_max": 2}}
    assert base["parameters"]["overrides"]["set"] == []


@pytest.mark.parametrize("item, words", [
    ("muscle.f_max=abc", "muscle.f_max"),
    ("muscle.nosuch=1", "nosuch"),
    ("spec.*.f_max=-1", "spec.*.f_max=-1"),
    ("spec.*.nosuch=1", "nosuch"),
    ("spec.m1.f_max=2", "one unnamed muscle"),
])
def test_bad_set_exits_2_naming_key_and_value_and_writes_nothing(tmp_path, capsys, item, words):
    out = tmp_path / "never"
    rc = cli.main(["run", "exp1b", "--quick", "--no-progress", "--out", str(out), "--set", item])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and words in err[0]
    assert not out.exists() and not list(tmp_path.iterdir())


def test_set_is_refused_for_a_suite(capsys):
    assert cli.main(["run", "thesis", "--quick", "--set", "muscle.f_max=2"]) == 2
    assert "one scenario" in capsys.readouterr().err


def test_spec_reaches_the_muscles_of_exp1b_dynamic(tmp_path):
    """exp1b_dynamic builds its muscles from exp1b's file (its operating point): a --set spec.* must
    reach them too. The Hill CE's static stiffness at the operating point is a F_max F_L': x 2."""
    def fl_slope(*extra):
        out = tmp_path / f"d{len(list(tmp_path.iterdir()))}"
        assert cli.main(["run", "exp1b_dynamic", "--quick", "--muscle", "hill_expanded", "--no-progress",
                         "--out", str(out), *extra]) == 0
        return json.loads((out / "summary.json").read_text())["results"]["fl_slope_stiffness_N_per_m"]["hill_expanded"]
    assert fl_slope("--set", "spec.*.f_max=2") == pytest.approx(2.0 * fl_slope(), rel=1e-9)
