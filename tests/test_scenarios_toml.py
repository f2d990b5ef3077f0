"""Scenario TOML files: every shipped one validates; every kind of mistake names file, key and value."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from musclesim.experiments import registry
from musclesim.experiments.config import ScenarioError, load_config
from musclesim.resources import list_scenarios, scenario_path


def test_registry_and_shipped_files_match():
    assert sorted(registry.PROTOCOLS) == list_scenarios()
    assert {"exp1a", "exp1b", "exp1c"} <= set(registry.PROTOCOLS)
    assert set(registry.SUITES["thesis"]) <= set(registry.PROTOCOLS)
    assert registry.SUITES["thesis"][:3] == ("exp1a", "exp1b", "exp1c")
    assert registry.names()[-1] == "thesis"


@pytest.mark.parametrize("name", ["exp1a", "exp1b", "exp1c"])
@pytest.mark.parametrize("quick", [False, True])
def test_shipped_scenarios_validate(name, quick):
    cfg = registry.load(name, quick=quick)
    assert cfg["quick"] is quick
    assert cfg["file"] == str(scenario_path(name))
    mod = registry.protocol(name)
    assert set(cfg["claims"]) == set(mod.CLAIM_KEYS)
    assert set(cfg["thesis"]) == set(mod.THESIS_KEYS)
    assert cfg["simulation"]["dt"] == (5e-4 if quick else 1e-4)
    assert cfg["simulation"]["n_bins"] % 6 == 0


def test_quick_overrides_only_what_it_names():
    full, quick = registry.load("exp1b"), registry.load("exp1b", quick=True)
    assert full["small_stretch"]["velocities"] == [0.0020, 0.0024, 0.0028, 0.0032, 0.0036, 0.0040, 0.0044]
    assert quick["small_stretch"]["velocities"] == [0.0020, 0.0032, 0.0044]
    assert quick["small_stretch"]["length"] == full["small_stretch"]["length"] == 0.0004
    assert quick["initial"] == full["initial"]


def _load_edited(tmp_path: Path, name: str, edit) -> dict:
    text = scenario_path(name).read_text()
    new = edit(text)
    assert new != text, "the edit did not apply"
    path = tmp_path / f"{name}.toml"
    path.write_text(new)
    mod = registry.protocol(name)
    return load_config(path, mod.SCHEMA, thesis_keys=mod.THESIS_KEYS, claim_keys=mod.CLAIM_KEYS)


CASES = [
    # (edit, expected message pieces)
    (lambda s: s.replace("[simulation]\n", "[simulation]\nstep = 1e-4\n"),
     ["key 'simulation.step'", "unknown key", "dt"]),
    (lambda s: s.replace("dt = 1e-4", "dt = -1e-4"), ["key 'simulation.dt' = -0.0001", "allowed range"]),
    (lambda s: s.replace("dt = 1e-4", 'dt = "fast"'), ["key 'simulation.dt' = 'fast'", "expected a number"]),
    (lambda s: s.replace("n_bins = 600 ", "n_bins = 6e2 "), ["key 'simulation.n_bins'", "integer"]),
    (lambda s: s.replace('models = ["huxley"', 'models = ["huxly"'), ["key 'models[0]' = 'huxly'", "huxley"]),
    (lambda s: s.replace("l_ce0 = 0.26678", ""), ["key 'initial.l_ce0' is missing"]),
    (lambda s: s.replace("[thesis.stiffness_ratio]", "[thesis.stiffnes_ratio]"),
     ["key 'thesis.stiffnes_ratio'", "unknown key", "stiffness_ratio"]),
    (lambda s: s.replace('compare = "overlap"', 'compare = "close"'), ["compare' = 'close'", "rel, overlap, none"]),
    (lambda s: s.replace("[small_stretch]", "[small_stretch"), ["malformed TOML"]),
    (lambda s: s.replace("velocities = [0.0020,", "velocities = [0.0020, 0.0020,"), ["entries must be distinct"]),
    (lambda s: s.replace("simulation = { dt = 5e-4", "simulation = { dtt = 5e-4"), ["key 'quick.simulation.dtt'"]),
]


@pytest.mark.parametrize("edit,pieces", CASES)
def test_bad_scenario_files_are_named_precisely(tmp_path, edit, pieces):
    with pytest.raises(ScenarioError) as ei:
        _load_edited(tmp_path, "exp1b", edit)
    msg = str(ei.value)
    assert msg.startswith(str(tmp_path / "exp1b.toml") + ": ")
    assert "\n" not in msg
    for p in pieces:
        assert p in msg, (p, msg)


def test_unknown_top_level_key(tmp_path):
    with pytest.raises(ScenarioError, match=re.escape("key 'colour' = 'red': unknown key")):
        _load_edited(tmp_path, "exp1a", lambda s: 'colour = "red"\n' + s)


def test_exp1a_needs_its_named_ramps(tmp_path):
    cfg = _load_edited(tmp_path, "exp1a", lambda s: s.replace('label = "small_stretch"', 'label = "tiny"'))
    with pytest.raises(ScenarioError, match="label = 'small_stretch'"):
        registry.protocol("exp1a").plan(cfg, ["huxley"])


def test_missing_file_is_a_scenario_error(tmp_path):
    mod = registry.protocol("exp1a")
    with pytest.raises(ScenarioError, match="cannot be read"):
        load_config(tmp_path / "nope.toml", mod.SCHEMA, thesis_keys=mod.THESIS_KEYS, claim_keys=mod.CLAIM_KEYS)
