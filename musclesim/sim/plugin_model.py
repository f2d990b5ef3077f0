"""A bundled model (its MJCF and ``.muscles.toml``) in engine-plugin form: every musclesim muscle an
``<actuator><plugin>`` of its kind on its own tendon, with the parameters the binding resolved.

The control-callback path (:class:`~musclesim.sim.binding.Simulation`) and this form give the same
numbers bit for bit (``tests/test_sim_plugin.py`` steps both): the plugin takes
``length_offset`` = the binding's eq. 2.4 offset, the resolved parameters as exact decimal
strings (``repr`` of each float), and writes ``actuator_force = -F`` on a gear-1 tendon actuator
where the callback wrote ``ctrl = F`` into a gear -1 motor: the same product, sign exact.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Mapping, Sequence

import mujoco
import numpy as np

from .binding import MuscleSet, load_model, spec_path
from .errors import SpecError
from .plugin import plugin_name, register
from .spec import read_spec

__all__ = ["plugin_spec", "load_plugin_model", "config_of"]


def _text(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def config_of(params: Any, *, length_offset: float = 0.0, initial_activation: float = 0.0,
              substeps: str | int = "auto") -> dict[str, str]:
    """The ``<config>`` of a plugin muscle with parameter set ``params`` (every field that is set)."""
    cfg = {f.name: _text(getattr(params, f.name)) for f in dataclasses.fields(params)
           if getattr(params, f.name) is not None}
    cfg.update(length_offset=_text(float(length_offset)), initial_activation=_text(float(initial_activation)),
               substeps=_text(substeps))
    return cfg


def plugin_spec(muscles: MuscleSet, xml_path, *, activation: float | Sequence[float] = 0.0,
                substeps: str | int = "auto", shared: bool = True, omit_joint_passive: bool = False) -> mujoco.MjSpec:
    """An ``MjSpec`` of ``xml_path`` in which each muscle of ``muscles`` (bound to that model) is a
    plugin actuator; ``activation``: the initial activation(s) that ``mj_resetData`` restores.

    ``shared=True`` gives the muscles of one kind one plugin instance (each ``<config>`` value a
    list, one per actuator), which costs less per step than an instance per muscle (``False``).
    A model with passive joint torques (a ``[[joint_passive]]`` table, thesis eq. 2.45) is refused:
    they have no plugin form yet. ``omit_joint_passive=True`` leaves their motors idle instead (as
    in ``bench/bench_coupling.py``'s built-in arm, for a like-for-like timing; not for results)."""
    if muscles.spec.joint_passive and not omit_joint_passive:
        raise SpecError(f"{xml_path}: the passive joint torques of its [[joint_passive]] table (thesis eq. 2.45) "
                        "have no plugin form yet; use musclesim.sim.Simulation for this model")
    register()
    a = np.broadcast_to(np.asarray(activation, dtype=float), (len(muscles.muscles),))
    spec = mujoco.MjSpec.from_file(str(xml_path))
    configs = [config_of(b.muscle.params, length_offset=b.offset, initial_activation=float(a[i]), substeps=substeps)
               for i, b in enumerate(muscles.muscles)]
    instances: dict[str, Any] = {}
    for kind in sorted({b.kind for b in muscles.muscles}):
        spec.activate_plugin(plugin_name(kind))
        group = [c for b, c in zip(muscles.muscles, configs) if b.kind == kind]
        if shared and all(c.keys() == group[0].keys() for c in group):
            inst = spec.add_plugin(name=f"musclesim:{kind}", plugin_name=plugin_name(kind), active=True)
            inst.config = {k: " ".join(c[k] for c in group) for k in group[0]}
            instances[kind] = inst
    for b, c in zip(muscles.muscles, configs):
        spec.delete(spec.actuator(b.actuator))
        inst = instances.get(b.kind)
        if inst is None:
            inst = spec.add_plugin(name=f"musclesim:{b.name}", plugin_name=plugin_name(b.kind), active=True)
            inst.config = c
        act = spec.add_actuator(name=b.actuator, target=b.tendon, trntype=mujoco.mjtTrn.mjTRN_TENDON)
        act.plugin = inst
        act.plugin.name = inst.name
        act.plugin.active = True
    return spec


def load_plugin_model(name_or_path: str, *, kind: str | Mapping[str, str] | None = None,
                      overrides: Mapping[str, Mapping[str, Any]] | None = None,
                      activation: float | Sequence[float] = 0.0, substeps: str | int = "auto",
                      shared: bool = True, omit_joint_passive: bool = False) -> mujoco.MjModel:
    """A bundled model (or an MJCF path with a ``.muscles.toml``) compiled in plugin form."""
    model, path = load_model(name_or_path)
    ms = MuscleSet(model, read_spec(spec_path(path)), kind=kind, overrides=overrides)
    return plugin_spec(ms, path, activation=activation, substeps=substeps, shared=shared,
                       omit_joint_passive=omit_joint_passive).compile()
