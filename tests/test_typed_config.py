"""Typed, frozen scenario configs (musclesim.experiments.config.typed and each experiment's
config.py): the dataclass names exactly the keys of its schema, holds the validated values, cannot be
changed, and refuses a config that has a key it does not name."""

from __future__ import annotations

import dataclasses
import json
import sys
import types
import typing

import pytest

from musclesim.experiments import (config, exp1a, exp1b, exp1b_dynamic, exp1c, exp2, exp3, herzog_leonard2002, kirsch1994,
                                   myoelbow_compare, registry, wrist, wrist_validation)

#: experiment -> (its typed config class, its of())
TYPED = {"kirsch1994": (kirsch1994.Kirsch1994Config, kirsch1994.of),
         "herzog_leonard2002": (herzog_leonard2002.HerzogLeonard2002Config, herzog_leonard2002.of),
         "exp1a": (exp1a.Exp1aConfig, exp1a.of),
         "exp1b": (exp1b.Exp1bConfig, exp1b.of),
         "exp1c": (exp1c.Exp1cConfig, exp1c.of),
         "wrist": (wrist.WristConfig, wrist.of),
         "wrist_validation": (wrist_validation.WristValidationConfig, wrist_validation.of),
         "exp2a": (exp2.Exp2Config, exp2.of),
         "exp2b": (exp2.Exp2Config, exp2.of),
         "exp3": (exp3.Exp3Config, exp3.of),
         "exp1b_dynamic": (exp1b_dynamic.Exp1bDynamicConfig, exp1b_dynamic.of),
         "myoelbow_compare": (myoelbow_compare.MyoelbowCompareConfig, myoelbow_compare.of)}
#: the top-level fields that are not tables of the schema
TOP = {"file", "models", "quick", "full", "seed"}


def _fields(cls) -> dict:
    """The field names of ``cls``, nested where a field is a sub-table (``X`` or ``X | None``)."""
    out = {}
    for f in dataclasses.fields(cls):
        hint = _table_class(_resolve(cls, f.name))
        out[f.name] = _fields(hint) if hint is not None else None
    return out


def _table_class(hint):
    """The dataclass a field's type names (``X`` or ``X | None``), else None."""
    if typing.get_origin(hint) in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(hint) if a is not type(None)]
        hint = args[0] if len(args) == 1 else None
    return hint if dataclasses.is_dataclass(hint) else None


def _resolve(cls, name):
    return typing.get_type_hints(cls, vars(sys.modules[cls.__module__]))[name]


def _plain(v):
    """A typed value as the validated config holds it: a dataclass as a dict of the keys it was given
    (a field left at ``None`` is a key the file did not give), a tuple as a list, a read-only mapping
    as a dict."""
    if dataclasses.is_dataclass(v):
        return {f.name: _plain(getattr(v, f.name)) for f in dataclasses.fields(v) if getattr(v, f.name) is not None}
    if isinstance(v, tuple):
        return [_plain(e) for e in v]
    if isinstance(v, (dict, types.MappingProxyType)):
        return {k: _plain(e) for k, e in v.items()}
    return v


@pytest.mark.parametrize("name", sorted(TYPED))
def test_the_typed_config_names_exactly_the_schema_keys(name):
    cls, _ = TYPED[name]
    mod = registry.protocol(name)
    fields = _fields(cls)
    assert set(fields) - TOP == set(mod.SCHEMA)
    assert {k: v for k, v in fields.items() if k not in TOP} == config.schema_fields(mod.SCHEMA)


@pytest.mark.parametrize("name", sorted(TYPED))
@pytest.mark.parametrize("quick", [False, True])
def test_the_typed_config_holds_the_validated_values(name, quick):
    cls, of = TYPED[name]
    cfg = registry.load(name, quick=quick)
    c = of(cfg)
    assert isinstance(c, cls) and c.file == cfg["file"] and c.models == tuple(cfg["models"]) and c.quick is quick
    for table in registry.protocol(name).SCHEMA:
        # every value equal (and of the same type: no float has become an int or back) to the validated one
        got, want = _plain(getattr(c, table)), cfg.get(table)
        assert got == want and json.dumps(got, sort_keys=True) == json.dumps(want, sort_keys=True), table
    table = getattr(c, sorted(registry.protocol(name).SCHEMA)[0])
    with pytest.raises(dataclasses.FrozenInstanceError):
        setattr(table, dataclasses.fields(table)[0].name, None)
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.models = ()  # type: ignore[misc]


def test_typed_refuses_a_key_it_does_not_name_and_a_missing_one():
    cfg = registry.load("kirsch1994", quick=True)
    with pytest.raises(TypeError, match=r"Kirsch1994Config has no field for key\(s\) extra_table"):
        config.typed(kirsch1994.Kirsch1994Config, {**cfg, "extra_table": {}})
    broken = {**cfg, "criteria": {k: v for k, v in cfg["criteria"].items() if k != "r2_min"}}
    with pytest.raises(TypeError, match=r"Criteria.r2_min: key criteria.r2_min is not in the config"):
        config.typed(kirsch1994.Kirsch1994Config, broken)


def test_a_cross_key_rule_names_the_file_and_the_keys():
    """The rule between two keys is checked once, in the typed view, with the message of before."""
    from musclesim.experiments.overrides import parse

    cfg = registry.load("kirsch1994", quick=True, overrides=parse(["identification.fit_low_Hz=95"]))
    with pytest.raises(config.ScenarioError, match=r"^\S*kirsch1994\.toml: identification\.fit_low_Hz = 95 Hz must lie "
                                                   r"below the bandwidth 35 Hz$"):
        kirsch1994.of(cfg)


def test_exp1a_needs_its_named_ramps_once_in_the_typed_view():
    """The [[ramps]] labels exp1a reads are checked when the view is made, with the message of before."""
    cfg = registry.load("exp1a", quick=True)
    cfg["ramps"] = [r for r in cfg["ramps"] if r["label"] != "shorten"]
    with pytest.raises(config.ScenarioError, match=r"^\S*exp1a\.toml: key 'ramps' needs an entry with label = "
                                                   r"'shorten' \(has "):
        exp1a.of(cfg)
    c = exp1a.of(registry.load("exp1a", quick=True))
    assert [r.label for r in c.ramps] == [r["label"] for r in registry.load("exp1a", quick=True)["ramps"]]
    assert exp1a.config.ramp(c, "small_stretch").label == "small_stretch"


def test_typed_makes_an_array_of_tables_a_tuple_of_frozen_entries_and_leaves_optional_tables_out():
    c = exp1b.of(registry.load("exp1b", quick=True))
    assert all(isinstance(r, exp1b.config.Ramp) for r in c.ramps) and isinstance(c.ramps, tuple)
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.ramps[0].velocity = 0.0  # type: ignore[misc]
    cfg = registry.load("exp1c", quick=True)
    cfg.pop("hill_controls", None)
    assert exp1c.of(cfg).hill_controls is None


def test_wrist_validations_paper_loss_must_be_one_of_its_noise_levels():
    from musclesim.experiments.overrides import parse

    cfg = registry.load("wrist_validation", quick=True, overrides=parse(["validation.paper_loss=0.3"]))
    with pytest.raises(config.ScenarioError, match=r"^\S*wrist_validation\.toml: \[validation\] paper_loss = 0\.3 must "
                                                   r"be one of noise_losses \[[0-9., ]+\]$"):
        wrist_validation.of(cfg)


def test_exp2s_expected_stable_names_every_variant_and_regions_are_frozen_entries():
    c = exp2.of(registry.load("exp2b", quick=True))
    cfg = registry.load("exp2b", quick=True)
    es = c.analysis.expected_stable
    assert {f.name for f in dataclasses.fields(es)} == set(config.schema_fields(exp2.SCHEMA)["analysis"]["expected_stable"])
    for m, want in cfg["analysis"]["expected_stable"].items():
        assert getattr(es, m) == tuple(want)
    assert [r.id for r in c.regions] == [r["id"] for r in cfg["regions"]]
    assert exp2.config.region(c, cfg["regions"][-1]["id"]).label == cfg["regions"][-1]["label"]
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.regions[0].long.l_ce0 = 0.0  # type: ignore[misc, union-attr]


def test_a_range_key_given_as_low_high_is_a_tuple_and_a_single_number_stays_one():
    """exp3's [optimiser.bounds] are "range" keys (a number or [low, high]); the protocol refuses a
    single number or an empty range, with the message of before."""
    from musclesim.experiments.exp3.protocol import _bounds
    from musclesim.experiments.overrides import parse

    cfg = registry.load("exp3", quick=True)
    assert exp3.of(cfg).optimiser.bounds.a == tuple(cfg["optimiser"]["bounds"]["a"])
    one = registry.load("exp3", quick=True, overrides=parse(["optimiser.bounds.c=0.5"]))
    assert exp3.of(one).optimiser.bounds.c == 0.5
    with pytest.raises(ValueError, match=r"^optimiser\.bounds\.c = 0\.5: expected \[lower, upper\] with lower < upper$"):
        _bounds(one)
    flat = registry.load("exp3", quick=True, overrides=parse(["optimiser.bounds.d=[0.1, 0.1]"]))
    with pytest.raises(ValueError, match=r"^optimiser\.bounds\.d = \[0\.1, 0\.1\]: expected"):
        _bounds(flat)
