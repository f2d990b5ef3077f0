"""Reading and validating scenario TOML files.

A scenario file holds every number of a protocol (timings, velocities, lengths, which models,
the published thesis values and the tolerances used to compare with them); the protocol module
only declares the *schema* -- names, types, units, allowed ranges -- and reads the numbers from the
validated config. Unknown keys are errors. Every error names the file, the dotted key and the value.

Keys common to every scenario (:data:`COMMON`)::

    description = "one line for 'musclesim list'"
    source      = "where the protocol comes from"
    models      = ["huxley", "hill_expanded", ...]     # model variants, see experiments.variants
    [quick]     # optional: the same keys as the rest of the file, applied on top with --quick
    [full]      # optional: the same, applied on top with --full (the heavy version of a scenario)
    [thesis.<key>]   # published values, compared with results[<key>] in the report
    [claims.<key>]   # published conclusions, tested by the protocol -> summary["checks"]
"""

from __future__ import annotations

import collections.abc
import copy
import dataclasses
import sys
import tomllib
import types
import typing
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from ..io import UserError, read_text
from ..ranges import OutOfRange, check_number
from ..muscles.bounds import implausible
from .variants import VARIANTS

__all__ = ["ScenarioError", "MAX_BINS", "MAX_STEPS", "Key", "Table", "TableMap", "ArrayOfTables", "COMMON", "load_config",
           "load_protocol_config", "validate", "RUNTIME_KEYS", "typed", "schema_fields"]


#: resource bounds of a scenario's numbers (not physiology: what one run may cost). Huxley bins:
#: 20x the accuracy-driven default 600 (docs/models.md); time steps of one simulated run: 5e6
#: steps of the 12 saved outputs are ~0.5 GB of float64 before the stride is applied
MAX_BINS = 12000
MAX_STEPS = 5_000_000


class ScenarioError(UserError):
    """A scenario file that cannot be used (unreadable, malformed, unknown or bad key)."""


@dataclass(frozen=True)
class Key:
    """One scalar or list key.

    ``kind``: ``"float"``, ``"int"``, ``"str"``, ``"bool"``, ``"floats"`` (list of numbers),
    ``"strs"`` (list of strings), ``"range"`` (number or [lo, hi]). ``lo``/``hi`` bound numbers
    (inclusive unless ``lo_open``/``hi_open``); ``multiple_of`` an integer; ``choices`` restrict
    strings; ``min_len`` lists."""

    kind: str
    unit: str = ""
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    choices: tuple[str, ...] | None = None
    required: bool = True
    min_len: int = 0
    multiple_of: int | None = None
    doc: str = ""


@dataclass(frozen=True)
class Table:
    """A sub-table with a fixed set of keys."""

    keys: Mapping[str, Any]
    required: bool = True
    doc: str = ""


@dataclass(frozen=True)
class TableMap:
    """A sub-table whose keys are chosen from ``allowed`` (``None``: any name); each value a ``Table``."""

    value: Table
    allowed: tuple[str, ...] | None = None
    required: bool = False


@dataclass(frozen=True)
class ArrayOfTables:
    """``[[name]]`` entries, each a ``Table``."""

    item: Table
    required: bool = True
    min_len: int = 1


# Published values: compared with results[<key>] by the report ----------------------------------
THESIS_ENTRY = Table({
    "quantity": Key("str", doc="what the number is, for the report table"),
    "value": Key("range", doc="published value, or [low, high]"),
    "unit": Key("str"),
    "source": Key("str", doc="where in the seed it is published"),
    "compare": Key("str", choices=("rel", "overlap", "none"),
                   doc="rel: |ours - thesis| <= rel_tol |thesis|; overlap: the [low, high] ranges intersect; "
                       "none: shown, not judged"),
    "rel_tol": Key("float", lo=0.0, required=False),
    "note": Key("str", required=False),
})

CLAIM_ENTRY = Table({
    "claim": Key("str", doc="the published conclusion, in the seed's words"),
    "source": Key("str"),
})

COMMON: dict[str, Any] = {
    "description": Key("str", doc="one line for 'musclesim list'"),
    "source": Key("str"),
    "models": Key("strs", choices=tuple(VARIANTS), min_len=1),
}


def _fmt_key(prefix: str, name: str) -> str:
    return f"{prefix}.{name}" if prefix else name


def _bad(file: str, key: str, value: Any, why: str) -> ScenarioError:
    return ScenarioError(f"{file}: key '{key}' = {value!r}: {why}")


def _check_number(file: str, key: str, value: Any, spec: Key, integer: bool = False) -> float:
    try:
        check_number(value, lo=spec.lo, hi=spec.hi, lo_open=spec.lo_open, hi_open=spec.hi_open, integer=integer,
                     unit=spec.unit)
    except OutOfRange as exc:
        raise _bad(file, key, value, str(exc)) from None
    why = implausible(float(value), spec.unit) if spec.hi is None or spec.lo is None else None  # muscles.bounds
    if why is not None:
        raise _bad(file, key, value, why)
    return value


def _check_key(file: str, key: str, value: Any, spec: Key) -> Any:
    k = spec.kind
    if k == "float":
        return float(_check_number(file, key, value, spec))
    if k == "int":
        v = int(_check_number(file, key, value, spec, integer=True))
        if spec.multiple_of and v % spec.multiple_of:
            raise _bad(file, key, value, f"must be a multiple of {spec.multiple_of}")
        return v
    if k == "bool":
        if not isinstance(value, bool):
            raise _bad(file, key, value, "expected true or false")
        return value
    if k == "str":
        if not isinstance(value, str):
            raise _bad(file, key, value, "expected a string")
        if spec.choices is not None and value not in spec.choices:
            raise _bad(file, key, value, f"allowed values are {', '.join(spec.choices)}")
        return value
    if k in ("floats", "strs"):
        if not isinstance(value, list):
            raise _bad(file, key, value, f"expected a list of {'numbers' if k == 'floats' else 'strings'}")
        if len(value) < spec.min_len:
            raise _bad(file, key, value, f"needs at least {spec.min_len} entr{'y' if spec.min_len == 1 else 'ies'}")
        sub = Key("float" if k == "floats" else "str", unit=spec.unit, lo=spec.lo, hi=spec.hi,
                  lo_open=spec.lo_open, hi_open=spec.hi_open, choices=spec.choices)
        out = [_check_key(file, f"{key}[{i}]", v, sub) for i, v in enumerate(value)]
        if len(set(out)) != len(out):
            raise _bad(file, key, value, "entries must be distinct")
        return out
    if k == "range":
        if isinstance(value, list):
            if len(value) != 2:
                raise _bad(file, key, value, "expected a number or a [low, high] pair")
            lo, hi = (float(_check_number(file, f"{key}[{i}]", v, spec)) for i, v in enumerate(value))
            if hi < lo:
                raise _bad(file, key, value, "low must not exceed high")
            return [lo, hi]
        return float(_check_number(file, key, value, spec))
    raise AssertionError(f"unknown key kind {k!r}")


def validate(data: Any, schema: Mapping[str, Any], file: str, prefix: str = "", *, partial: bool = False) -> dict:
    """Check ``data`` (a parsed TOML table) against ``schema``; return a plain validated copy.

    ``partial``: every key optional (used for the ``[quick]`` overrides)."""
    if not isinstance(data, dict):
        raise _bad(file, prefix or "(top level)", data, "expected a table")
    unknown = sorted(set(data) - set(schema))
    if unknown:
        name = _fmt_key(prefix, unknown[0])
        raise _bad(file, name, data[unknown[0]], f"unknown key; allowed keys{' in [' + prefix + ']' if prefix else ''}: "
                   f"{', '.join(sorted(schema))}")
    out: dict[str, Any] = {}
    for name, spec in schema.items():
        key = _fmt_key(prefix, name)
        if name not in data:
            required = getattr(spec, "required", True) and not partial
            if required:
                raise ScenarioError(f"{file}: key '{key}' is missing"
                                    f"{' (' + spec.doc + ')' if getattr(spec, 'doc', '') else ''}")
            continue
        value = data[name]
        if isinstance(spec, Key):
            out[name] = _check_key(file, key, value, spec)
        elif isinstance(spec, Table):
            out[name] = validate(value, spec.keys, file, key, partial=partial)
        elif isinstance(spec, TableMap):
            if not isinstance(value, dict):
                raise _bad(file, key, value, "expected a table")
            if spec.allowed is not None:
                bad = sorted(set(value) - set(spec.allowed))
                if bad:
                    raise _bad(file, _fmt_key(key, bad[0]), value[bad[0]],
                               f"unknown key; allowed keys in [{key}]: {', '.join(spec.allowed)}")
            out[name] = {k: validate(v, spec.value.keys, file, _fmt_key(key, k), partial=partial)
                         for k, v in value.items()}
        elif isinstance(spec, ArrayOfTables):
            if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
                raise _bad(file, key, value, f"expected [[{key}]] tables")
            if len(value) < spec.min_len and not partial:
                raise _bad(file, key, value, f"needs at least {spec.min_len} [[{key}]] entries")
            out[name] = [validate(v, spec.item.keys, file, f"{key}[{i}]", partial=partial)
                         for i, v in enumerate(value)]
        else:
            raise AssertionError(f"bad schema entry {name!r}")
    return out


def _merge(base: dict, over: dict) -> dict:
    merged = copy.deepcopy(base)
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(merged.get(k), dict):
            merged[k] = _merge(merged[k], v)
        else:
            merged[k] = copy.deepcopy(v)
    return merged


#: the fidelity tables a scenario file may hold (``--quick``, ``--full``)
_FIDELITIES = ("quick", "full")


def full_schema(protocol_schema: Mapping[str, Any], thesis_keys: tuple[str, ...],
                claim_keys: tuple[str, ...]) -> dict[str, Any]:
    """The whole-file schema: :data:`COMMON` + the protocol's tables + [thesis] + [claims] + [quick]."""
    body = dict(COMMON)
    body.update(protocol_schema)
    schema = dict(body)
    schema["thesis"] = TableMap(THESIS_ENTRY, allowed=thesis_keys, required=bool(thesis_keys))
    schema["claims"] = TableMap(CLAIM_ENTRY, allowed=claim_keys, required=bool(claim_keys))
    schema["quick"] = Table(body, required=False, doc="overrides applied with --quick")
    schema["full"] = Table(body, required=False, doc="overrides applied with --full")
    return schema


def load_config(path: Path, protocol_schema: Mapping[str, Any], *, thesis_keys: tuple[str, ...] = (),
                claim_keys: tuple[str, ...] = (), quick: bool = False,
                overrides: Mapping[str, Any] | None = None, full: bool = False) -> dict[str, Any]:
    """Read and validate one scenario file; with ``quick`` apply its ``[quick]`` table on top (with
    ``full`` its ``[full]`` table; a file without one runs at its default fidelity), then
    ``overrides`` (nested keys, ``musclesim run --set``), and validate the result in full."""
    if quick and full:
        raise UserError("--quick and --full exclude each other: give one")
    path = Path(path)
    file = str(path)
    text = read_text(path, error=ScenarioError)
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{file}: malformed TOML ({exc})") from None
    schema = full_schema(protocol_schema, thesis_keys, claim_keys)
    body = {k: v for k, v in schema.items() if k not in _FIDELITIES}
    tables = {f: raw.pop(f, None) for f in _FIDELITIES}
    cfg = validate(raw, body, file)
    for f, on in (("quick", quick), ("full", full)):
        if tables[f] is not None:
            validate(tables[f], schema[f].keys, file, f, partial=True)
            if on:
                # validate the merged file in full so that overrides obey the same ranges and lengths
                raw = _merge(raw, tables[f])
                cfg = validate(raw, body, file)
    if overrides:
        cfg = validate(_merge(raw, dict(overrides)), body, f"{file} with --set")
    cfg.setdefault("thesis", {})
    cfg.setdefault("claims", {})
    cfg["quick"] = bool(quick)
    cfg["full"] = bool(full) and tables["full"] is not None
    cfg["file"] = file
    return cfg


def load_protocol_config(path: Path, protocol: Any, **kw: Any) -> dict[str, Any]:
    """:func:`load_config` of a scenario file against ``protocol``'s schema and its published keys
    (``SCHEMA``, ``THESIS_KEYS``, ``CLAIM_KEYS`` of the protocol module); ``kw`` as there. The one way a
    scenario's config is read: the registry's ``load`` and a scenario that reads another's config
    (``exp1b_dynamic`` reads its operating point's, ``exp1b``) both call it."""
    return load_config(path, protocol.SCHEMA, thesis_keys=protocol.THESIS_KEYS, claim_keys=protocol.CLAIM_KEYS,
                       **kw)


# ---- typed views ------------------------------------------------------------------------------------
#: keys of a loaded config that are not tables of the scenario file's schema: the common keys, the
#: published values and conclusions, and what the runner adds (``--set spec.*``, an ensemble draw)
RUNTIME_KEYS = frozenset({"description", "source", "thesis", "claims", "muscle_spec", "ensemble_draw"})


def _hints(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls, vars(sys.modules[cls.__module__]))


def typed(cls: type, table: Mapping[str, Any], *, ignore: frozenset[str] = RUNTIME_KEYS, where: str = "") -> Any:
    """The frozen dataclass ``cls`` filled from a validated config (or one of its tables): each field
    from the key of its name, a nested dataclass from its sub-table, a tuple from a list; a field the
    table leaves out (a key with ``required=False``) keeps its default. Validation is not repeated
    (it happened once, against the schema, with the errors of :func:`validate`); a key of ``table``
    that ``cls`` does not name, other than ``ignore``, is a programming error (``TypeError``): the
    dataclass and the schema must name the same keys."""
    hints = _hints(cls)
    names = {f.name for f in dataclasses.fields(cls)}
    extra = sorted(set(table) - names - set(ignore))
    if extra:
        raise TypeError(f"{cls.__name__} has no field for key(s) {', '.join(where + k for k in extra)}")
    kw: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        if f.name not in table:
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                raise TypeError(f"{cls.__name__}.{f.name}: key {where}{f.name} is not in the config")
            continue
        kw[f.name] = _typed_value(table[f.name], hints[f.name], f"{where}{f.name}")
    return cls(**kw)


def _typed_value(v: Any, hint: Any, where: str) -> Any:
    """One value of a validated table as the field type ``hint`` names: a dataclass from a sub-table
    (``X | None``: the same, where the key is given; ``float | tuple[float, float]``: a tuple from a
    list), a tuple of dataclasses from ``[[entries]]``
    (``tuple[X, ...]``), a tuple from a list, a read-only mapping of dataclasses from a table of
    tables (``Mapping[str, X]``); any other value as it is."""
    if typing.get_origin(hint) in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(hint) if a is not type(None)]
        if isinstance(v, list):  # a "range" key given as [low, high]: the tuple the union names
            args = [a for a in args if typing.get_origin(a) is tuple] or args
        if v is None or len(args) != 1:
            return v
        hint = args[0]
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if dataclasses.is_dataclass(hint):
        return typed(hint, v, ignore=frozenset(), where=f"{where}.")
    if origin is tuple and isinstance(v, list):
        if args and dataclasses.is_dataclass(args[0]):
            return tuple(typed(args[0], e, ignore=frozenset(), where=f"{where}[{i}].") for i, e in enumerate(v))
        return tuple(v)
    if origin in (Mapping, collections.abc.Mapping) and isinstance(v, Mapping) and len(args) == 2:
        return types.MappingProxyType({k: _typed_value(e, args[1], f"{where}.{k}") for k, e in v.items()})
    return v


def schema_fields(schema: Mapping[str, Any]) -> dict[str, Any]:
    """The key names of a protocol schema, nested as its tables are (``{table: {key: None}}``; a key
    ``None``): what a typed view of it must name (tests compare the two)."""
    out: dict[str, Any] = {}
    for k, v in schema.items():
        out[k] = schema_fields(v.keys) if isinstance(v, Table) else None
    return out
