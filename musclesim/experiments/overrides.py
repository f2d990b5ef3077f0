"""``musclesim run SCENARIO --set KEY=VALUE``: change one number of a scenario without editing files.

Two kinds of key:

* a dotted key into the scenario's TOML, e.g. ``search.tolerance=0.01``, ``simulation.n_bins=1200``,
  ``perturbation.dqvel=0.0314``, ``muscle.f_max=2000`` (Exp 1); applied on top of the file (and of its
  ``[quick]`` table) and validated with the file's own schema, so an unknown key or a value out of
  range is refused exactly as in the file (the message names the file, the key and the value);
* ``spec.MUSCLE.PARAM`` or ``spec.*.PARAM``: a parameter of the model's muscles (their
  ``.muscles.toml``) for every model variant, e.g. ``spec.*.f_max=2000``, ``spec.m1.se_strain=0.04``;
  checked against the muscle kinds' parameter sets before anything runs.

``VALUE`` is read as a TOML value (``0.01``, ``true``, ``[1, 2]``, ``"text"``); a bare word that is not
TOML (``arm_2dof_ball``) is taken as a string. The published values (``thesis.*``, ``claims.*``) and
the ``[quick]`` table are not settable. Everything set is recorded in ``summary.json`` under
``parameters.overrides``.

A third source of muscle parameters uses the same path: the draw of one ensemble variant
(``musclesim run --ensemble N``, :mod:`.ensemble`), kept as ``cfg["ensemble_draw"]`` and turned into
one muscle's parameter values by :func:`draw_values` wherever the ``spec.*`` parameters are applied
(:func:`.base.muscle_overrides`, :func:`merge_spec`).
"""

from __future__ import annotations

import dataclasses
import functools
import tomllib
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

from musclesim.io import UserError
from musclesim.muscles import create, kinds, unused_parameters

from .variants import VARIANTS

__all__ = ["Overrides", "parse", "check_spec", "check_unused", "spec_overrides", "with_user_values", "merge_spec", "SPEC",
           "DRAW", "draw_values",
           "kind_parameters"]

#: the prefix of the muscle-parameter keys
SPEC = "spec"
_NOT_SETTABLE = ("thesis", "claims", "quick", "full", "file")
#: the config key of an ensemble variant's draw (:mod:`.ensemble`):
#: ``{"variant": i, "values": {param: x}, "apply": {param: "value" | "scale"}}``
DRAW = "ensemble_draw"


@dataclass(frozen=True)
class Overrides:
    """``scenario``: nested dict of TOML keys; ``spec``: ``{muscle name or "*": {parameter: value}}``;
    ``given``: the ``KEY=VALUE`` strings as typed."""

    scenario: dict[str, Any] = field(default_factory=dict)
    spec: dict[str, dict[str, Any]] = field(default_factory=dict)
    given: tuple[str, ...] = ()

    def __bool__(self) -> bool:
        return bool(self.given)

    def record(self) -> dict[str, Any]:
        """What ``summary.json`` keeps (``parameters.overrides``)."""
        return {"set": list(self.given), "scenario": self.scenario, "spec": self.spec}


#: the longest --set value (every number or name of a scenario file is far shorter)
MAX_VALUE_CHARS = 200


def _value(text: str) -> Any:
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def parse(items: Sequence[str] | None) -> Overrides:
    """``--set`` arguments -> :class:`Overrides`; a malformed one is a :class:`UserError` naming it."""
    scenario: dict[str, Any] = {}
    spec: dict[str, dict[str, Any]] = {}
    given = []
    for item in items or ():
        key, sep, text = item.partition("=")
        key = key.strip()
        parts = key.split(".")
        if not sep or not key or any(not p.strip() for p in parts):
            raise UserError(f"--set {item!r}: expected KEY=VALUE with a dotted KEY, e.g. --set search.tolerance=0.01 "
                            f"or --set spec.*.f_max=2000")
        if text.strip() == "":
            raise UserError(f"--set {item!r}: no value after '='")
        if len(text.strip()) > MAX_VALUE_CHARS:  # (a 5 000-digit number hit Python's int-digits limit)
            raise UserError(f"--set {key}=...: the value has {len(text.strip())} characters, more than "
                            f"{MAX_VALUE_CHARS}; give a number or a short string")
        value = _value(text.strip())
        if parts[0] == SPEC:
            if len(parts) != 3:
                raise UserError(f"--set {item!r}: muscle parameters are spec.MUSCLE.PARAM or spec.*.PARAM "
                                f"(e.g. --set spec.*.f_max=2000)")
            spec.setdefault(parts[1], {})[parts[2]] = value
        else:
            if parts[0] in _NOT_SETTABLE:
                raise UserError(f"--set {item!r}: [{parts[0]}] is not settable (published values, the quick "
                                f"table and the file name stay as shipped)")
            node = scenario
            for i, p in enumerate(parts[:-1]):
                nxt = node.setdefault(p, {})
                if not isinstance(nxt, dict):
                    raise UserError(f"--set {item!r}: {'.'.join(parts[:i + 1])} is set to a value by another --set")
                node = nxt
            if isinstance(node.get(parts[-1]), dict):
                raise UserError(f"--set {item!r}: {key} is a table; set one of its keys")
            node[parts[-1]] = value
        given.append(f"{key}={text.strip()}")
    return Overrides(scenario=scenario, spec=spec, given=tuple(given))


def check_spec(spec: Mapping[str, Mapping[str, Any]], variants: Sequence[str]) -> None:
    """Refuse muscle parameters that no variant's kind has, values its parameter set rejects, or a
    parameter that none of the variants reads (:func:`check_unused`; the message names the key and
    the value), before any simulation runs."""
    for muscle, params in spec.items():
        for name, value in params.items():
            built = []
            for v in variants:
                kind = VARIANTS[v].kind
                try:
                    built.append((v, create(kind, **{**VARIANTS[v].options, name: value}).params))
                except (ValueError, TypeError) as exc:
                    raise UserError(f"--set {SPEC}.{muscle}.{name}={value!r}: {exc}") from None
            check_unused(built, {name: value}, muscle)


def check_unused(built: Sequence[tuple[str, Any]], given: Mapping[str, Any], muscle: str = "*") -> None:
    """:class:`UserError` if a ``--set spec`` parameter in ``given`` is read by none of the muscles
    ``built`` (``(variant, parameter set)`` pairs; :func:`musclesim.muscles.unused_parameters`): it
    would be recorded as applied and change nothing."""
    for name, value in given.items():
        why = {v: unused_parameters(p).get(name) for v, p in built}
        if built and all(why.values()):
            v, reason = next(iter(why.items()))
            raise UserError(f"--set {SPEC}.{muscle}.{name}={value!r}: no model of this run reads {name} (model {v} "
                            f"({VARIANTS[v].kind}): {reason}); drop it, or choose --muscle with a model that reads it")


def spec_overrides(cfg: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """The ``--set spec.*`` parameters recorded in a loaded config (``{}`` when none)."""
    return {k: dict(v) for k, v in cfg.get("muscle_spec", {}).items()}


def with_user_values(values: Mapping[str, Any], cfg: Mapping[str, Any], name: str | None = None) -> dict[str, Any]:
    """The one precedence rule of a muscle's parameters: what the protocol gives it (``values``), then
    ``--set spec.*.PARAM``, then ``--set spec.<name>.PARAM`` (the later wins). An ensemble draw goes on
    top of all of them (:func:`draw_values`, given the result as its ``base``); a variant's fixed
    options on top of that, when the muscle is created. Used by every protocol, one muscle
    (:func:`.base.muscle_overrides`) or many (:func:`merge_spec`)."""
    spec = spec_overrides(cfg)
    out = dict(values)
    out.update(spec.get("*", {}))
    if name is not None and name != "*":
        out.update(spec.get(name, {}))
    return out


def merge_spec(per_muscle: Mapping[str, Mapping[str, Any]], cfg: Mapping[str, Any], *, kind: str | None = None,
               model: str | None = None) -> dict[str, dict[str, Any]]:
    """Per-muscle overrides of a protocol with the user's ``spec`` parameters on top
    (:func:`with_user_values` for each muscle the protocol names); ``*`` stays as ``*`` for the
    others, and a muscle only the user names gets its own values.

    With ``kind`` and ``model`` (the shipped model the muscles belong to), an ensemble draw in ``cfg``
    goes on top for every muscle of the model (:func:`draw_values`; a ``scale`` entry multiplies the
    value the muscle has with everything else applied: its model file's, the rule's F_L width, the
    protocol's and the ``--set`` values)."""
    spec = spec_overrides(cfg)
    out = {name: with_user_values(v, cfg, name) for name, v in per_muscle.items()}
    if spec.get("*"):
        out.setdefault("*", dict(spec["*"]))
    for name, params in spec.items():
        if name != "*" and name not in per_muscle:
            out[name] = dict(params)
    if kind is not None and model is not None and cfg.get(DRAW):
        for name, bound in bound_parameters(model, kind).items():
            mine = out.setdefault(name, {})
            mine.update(draw_values(cfg, kind, {**bound, **out.get("*", {}), **mine}))
    return out


@functools.lru_cache(maxsize=None)
def kind_parameters(kind: str) -> dict[str, Any]:
    """Every parameter of muscle kind ``kind`` with its default (resolved derived lengths excluded:
    those are ``None`` here)."""
    return {f.name: f.default for f in kinds.spec(kind).fields()}


def draw_values(cfg: Mapping[str, Any], kind: str, base: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The parameter values the ensemble draw of ``cfg`` (:data:`DRAW`; ``{}`` without one) gives one
    muscle of kind ``kind`` whose parameters without the draw are ``base`` (what it is created with;
    anything missing is the kind's default). ``value`` entries are taken as drawn, ``scale`` entries
    multiply the muscle's own value; a parameter the kind does not have is skipped (the ensemble
    records which: :func:`.ensemble.skipped`)."""
    draw = cfg.get(DRAW)
    if not draw:
        return {}
    own = kind_parameters(kind)
    base = dict(base or {})
    out: dict[str, Any] = {}
    for name, x in draw["values"].items():
        if name not in own:
            continue
        if draw["apply"][name] == "scale":
            b = base.get(name, own[name])
            if b is None:  # a derived default (Hill's V_vm = 6 l_ce_opt/s): the value the muscle resolves to
                prm = create(kind, **{k: v for k, v in base.items() if k in own}).params
                b = getattr(prm, f"resolved_{name}", None)
            if b is None:  # pragma: no cover - the table's validation refuses derived lengths
                raise ValueError(f"ensemble draw: {name} has no value of its own for kind {kind!r} to scale")
            out[name] = float(b) * float(x)
        else:
            out[name] = x
    return out


@functools.lru_cache(maxsize=None)
def bound_parameters(model: str, kind: str) -> dict[str, dict[str, Any]]:
    """The parameters each muscle of shipped model ``model`` gets as kind ``kind`` with no overrides
    (its ``.muscles.toml`` values and the F_L width rule on top of the kind's defaults)."""
    from musclesim.sim import MuscleSet, load_model, read_spec, spec_path

    mj, path = load_model(model)
    muscles = MuscleSet(mj, read_spec(spec_path(path)), kind=kind)
    return {b.name: {f.name: getattr(b.muscle.params, f.name) for f in dataclasses.fields(b.muscle.params)}
            for b in muscles.muscles}
