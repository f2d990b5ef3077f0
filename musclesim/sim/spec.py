"""The declarative muscle spec that sits beside each MJCF model: ``models/<name>.muscles.toml``.

It says which fixed tendon carries which muscle, which actuator (a ``<motor>`` with ``gear=-1`` on
that tendon) receives the muscle tension, the rest length ``l_rest`` (the offset ``l_r`` of thesis
eq. 2.4 at the model's reference pose ``qpos0``), per-muscle parameters shared by all muscle kinds
(``[muscle.params]``) and per kind (``[muscle.huxley]``, ``[muscle.hill_expanded]``,
``[muscle.hill_simple]``), the force-length width rule, the passive joint torques of eq. 2.45
(``[[joint_passive]]``) and the sites a rollout records. See docs/coupling.md for the full format.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from musclesim.io import read_text
from musclesim.muscles import KINDS
from musclesim.ranges import OutOfRange, check_number
from musclesim.muscles.bounds import implausible

from .errors import ModelFileError, SpecError

__all__ = ["MuscleSpec", "JointPassiveSpec", "ModelSpec", "read_spec"]

_MODEL_KEYS = {"mjcf", "default_kind", "fl_width_rule", "L_sh", "record_sites"}
_MUSCLE_KEYS = {"name", "tendon", "actuator", "l_rest", "params", *KINDS}
_PASSIVE_KEYS = {"actuator", "angle_joints", "rest", "t_max", "shape", "range"}
_WIDTH_RULES = ("none", "eq2.3")


@dataclass(frozen=True)
class MuscleSpec:
    """One muscle: ``tendon`` (MJCF fixed tendon), ``actuator`` (MJCF motor), ``l_rest`` (m)."""

    name: str
    tendon: str
    actuator: str
    l_rest: float
    params: Mapping[str, Any] = field(default_factory=dict)
    per_kind: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)

    def overrides_for(self, kind: str) -> dict[str, Any]:
        """Muscle-parameter overrides for ``kind``: shared ``params`` then the kind's own table."""
        out = dict(self.params)
        out.update(self.per_kind.get(kind, {}))
        return out


@dataclass(frozen=True)
class JointPassiveSpec:
    """Passive joint torque of thesis eq. 2.45 (the spring part), written into ``actuator``.

    ``angle = sum(qpos[j] for j in angle_joints)``;
    ``T = -sign(angle - rest) * t_max / (exp(shape) - 1) * (exp(shape / range * |angle - rest|) - 1)``.
    """

    actuator: str
    angle_joints: tuple[str, ...]
    rest: float
    t_max: float
    shape: float
    range: float


@dataclass(frozen=True)
class ModelSpec:
    """A validated ``*.muscles.toml`` file: the ``[model]`` table, its ``[[muscle]]`` and ``[[joint_passive]]`` entries."""
    path: Path
    mjcf: str
    default_kind: str
    fl_width_rule: str
    L_sh: float | None
    record_sites: tuple[str, ...]
    muscles: tuple[MuscleSpec, ...]
    joint_passive: tuple[JointPassiveSpec, ...]

    @property
    def muscle_names(self) -> tuple[str, ...]:
        """The muscles' names, in file order."""
        return tuple(m.name for m in self.muscles)


def _err(path: Path, where: str, msg: str) -> SpecError:
    return SpecError(f"{path}: {where}: {msg}")


def _num(path: Path, where: str, key: str, value: Any, *, positive: bool = False, unit: str = "-") -> float:
    try:
        check_number(value)
    except OutOfRange:
        raise _err(path, where, f"{key} = {value!r}: expected a finite number") from None
    try:
        v = check_number(value, lo=0.0 if positive else None, lo_open=True)
    except OutOfRange:
        raise _err(path, where, f"{key} = {value!r}: must be > 0") from None
    why = implausible(float(v), unit)  # musclesim.muscles.bounds
    if why is not None:
        raise _err(path, where, f"{key} = {value!r}: {why}")
    return float(v)


def _str(path: Path, where: str, key: str, table: Mapping[str, Any]) -> str:
    if key not in table:
        raise _err(path, where, f"missing key {key!r}")
    v = table[key]
    if not isinstance(v, str) or not v:
        raise _err(path, where, f"{key} = {v!r}: expected a non-empty string")
    return v


def _unknown(path: Path, where: str, table: Mapping[str, Any], allowed: set[str]) -> None:
    bad = sorted(set(table) - allowed)
    if bad:
        raise _err(path, where, f"unknown key(s) {', '.join(bad)}; allowed: {', '.join(sorted(allowed))}")


def read_spec(path: str | Path) -> ModelSpec:
    """Parse and validate a ``*.muscles.toml`` file (no MuJoCo needed)."""
    path = Path(path)
    if not path.is_file():
        raise ModelFileError(f"muscle spec {path} not found; each model in models/ needs a "
                             f"<name>.muscles.toml beside its <name>.xml")
    text = read_text(path, error=SpecError)
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise _err(path, "file", f"not valid TOML ({exc})") from None
    _unknown(path, "top level", raw, {"model", "muscle", "joint_passive"})
    model = raw.get("model")
    if not isinstance(model, dict):
        raise _err(path, "[model]", "missing table [model]")
    _unknown(path, "[model]", model, _MODEL_KEYS)
    mjcf = _str(path, "[model]", "mjcf", model)
    default_kind = model.get("default_kind", "hill_expanded")
    if default_kind not in KINDS:
        raise _err(path, "[model]", f"default_kind = {default_kind!r}: valid kinds are {', '.join(KINDS)}")
    rule = model.get("fl_width_rule", "none")
    if rule not in _WIDTH_RULES:
        raise _err(path, "[model]", f"fl_width_rule = {rule!r}: allowed values are {', '.join(_WIDTH_RULES)}")
    l_sh = None
    if rule == "eq2.3":
        if "L_sh" not in model:
            raise _err(path, "[model]", "fl_width_rule = 'eq2.3' needs L_sh (the width ratio of thesis eq. 2.3)")
        l_sh = _num(path, "[model]", "L_sh", model["L_sh"], positive=True)
    sites = model.get("record_sites", [])
    if not isinstance(sites, list) or not all(isinstance(s, str) for s in sites):
        raise _err(path, "[model]", f"record_sites = {sites!r}: expected a list of site names")

    raw_muscles = raw.get("muscle")
    if not isinstance(raw_muscles, list) or not raw_muscles:
        raise _err(path, "[[muscle]]", "no muscles: add at least one [[muscle]] table")
    muscles: list[MuscleSpec] = []
    seen: set[str] = set()
    for i, m in enumerate(raw_muscles):
        where = f"[[muscle]] #{i + 1}"
        name = _str(path, where, "name", m)
        where = f"[[muscle]] {name!r}"
        if name in seen:
            raise _err(path, where, f"duplicate muscle name {name!r}")
        seen.add(name)
        _unknown(path, where, m, _MUSCLE_KEYS)
        if "l_rest" not in m:
            raise _err(path, where, "missing key 'l_rest' (MTC length at the reference pose, m)")
        params = m.get("params", {})
        if not isinstance(params, dict):
            raise _err(path, where, f"params = {params!r}: expected a table")
        per_kind = {k: dict(m[k]) for k in KINDS if k in m}
        muscles.append(MuscleSpec(name=name, tendon=_str(path, where, "tendon", m),
                                  actuator=_str(path, where, "actuator", m),
                                  l_rest=_num(path, where, "l_rest", m["l_rest"], positive=True, unit="m"),
                                  params=dict(params), per_kind=per_kind))
    passive: list[JointPassiveSpec] = []
    for i, jp in enumerate(raw.get("joint_passive", [])):
        where = f"[[joint_passive]] #{i + 1}"
        _unknown(path, where, jp, _PASSIVE_KEYS)
        joints = jp.get("angle_joints")
        if not isinstance(joints, list) or not joints or not all(isinstance(j, str) for j in joints):
            raise _err(path, where, f"angle_joints = {joints!r}: expected a non-empty list of joint names")
        if len(joints) > 4:
            raise _err(path, where, f"angle_joints = {joints!r}: at most 4 joints")
        for key in ("rest", "t_max", "shape", "range"):
            if key not in jp:
                raise _err(path, where, f"missing key {key!r}")
        passive.append(JointPassiveSpec(actuator=_str(path, where, "actuator", jp), angle_joints=tuple(joints),
                                        rest=_num(path, where, "rest", jp["rest"], unit="rad"),
                                        t_max=_num(path, where, "t_max", jp["t_max"], unit="N m"),
                                        shape=_num(path, where, "shape", jp["shape"], positive=True),
                                        range=_num(path, where, "range", jp["range"], positive=True, unit="rad")))
    return ModelSpec(path=path, mjcf=mjcf, default_kind=default_kind, fl_width_rule=rule, L_sh=l_sh,
                     record_sites=tuple(sites), muscles=tuple(muscles), joint_passive=tuple(passive))
