"""Typed, frozen scenario configs (musclesim.experiments.config.typed and each experiment's
config.py): the dataclass names exactly the keys of its schema, holds the validated values, cannot be
changed, and refuses a config that has a key it does not name."""

from __future__ import annotations

import dataclasses

import pytest

from musclesim.experiments import config, herzog_leonard2002, kirsch1994, registry

#: experiment -> (its typed config class, its of())
TYPED = {"kirsch1994": (kirsch1994.Kirsch1994Config, kirsch1994.of),
         "herzog_leonard2002": (herzog_leonard2002.HerzogLeonard2002Config, herzog_leonard2002.of)}
#: the top-level fields that are not tables of the schema
TOP = {"file", "models", "quick", "full", "seed"}


def _fields(cls) -> dict:
    return {f.name: (_fields(f.type if isinstance(f.type, type) else _resolve(cls, f.name))
                     if dataclasses.is_dataclass(_resolve(cls, f.name)) else None)
            for f in dataclasses.fields(cls)}


def _resolve(cls, name):
    import sys
    import typing

    return typing.get_type_hints(cls, vars(sys.modules[cls.__module__]))[name]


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
    for table, keys in config.schema_fields(registry.protocol(name).SCHEMA).items():
        for key in keys:
            got, want = getattr(getattr(c, table), key), cfg[table].get(key)
            assert (tuple(want) if isinstance(want, list) else want) == got, (table, key)
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.simulation.dt = 1.0  # type: ignore[misc]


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
