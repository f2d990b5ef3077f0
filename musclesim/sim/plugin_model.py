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
from .plugin import INTEGRATORS, JOINT_PASSIVE, plugin_name, register
from .spec import read_spec

__all__ = ["plugin_spec", "load_plugin_model", "config_of"]


def _text(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def config_of(params: Any, *, length_offset: float = 0.0, initial_activation: float = 0.0,
              substeps: str | int = "auto", integrator: str | None = None) -> dict[str, str]:
    """The ``<config>`` of a plugin muscle with parameter set ``params`` (every field that is set);
    ``integrator`` is written when given (None: the kind's default, ``plugin.INTEGRATORS``)."""
    cfg = {f.name: _text(getattr(params, f.name)) for f in dataclasses.fields(params)
           if getattr(params, f.name) is not None}
    cfg.update(length_offset=_text(float(length_offset)), initial_activation=_text(float(initial_activation)),
               substeps=_text(substeps))
    if integrator is not None:
        cfg["integrator"] = str(integrator)
    return cfg


def _to_plugin(act, inst) -> None:
    """Make actuator ``act`` (a motor on a tendon or joint) a plugin actuator of ``inst``, gear 1."""
    act.plugin = inst
    act.plugin.name = inst.name
    act.plugin.active = True
    act.gear = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0]


def plugin_spec(muscles: MuscleSet, xml_path, *, activation: float | Sequence[float] = 0.0,
                substeps: str | int = "auto", shared: bool = True, omit_joint_passive: bool = False,
                integrator: str | None = "backward_euler") -> mujoco.MjSpec:
    """An ``MjSpec`` of ``xml_path`` in which each muscle of ``muscles`` (bound to that model) is a
    plugin actuator; ``activation``: the initial activation(s) that ``mj_resetData`` restores.

    ``shared=True`` gives the muscles of one kind one plugin instance (each ``<config>`` value a
    list, one per actuator), which costs less per step than an instance per muscle (``False``).
    The passive joint torques of a ``[[joint_passive]]`` table (thesis eq. 2.45) become
    ``musclesim.joint_passive`` actuators on their joints (with ``shared``, one instance for all of
    them; MuJoCo's plugin machinery is paid per instance); ``omit_joint_passive=True`` leaves them
    out (as in ``bench/bench_coupling.py``'s built-in arm, for a like-for-like timing; not for results).
    ``integrator`` (kinds with a choice, :data:`musclesim.sim.plugin.INTEGRATORS`): the default
    ``backward_euler`` is the callback path's step, so that the plugin form of a bundled model gives
    :class:`~musclesim.sim.Simulation`'s numbers bit for bit; None takes the plugin's default (``trbdf2``)."""
    register()
    a = np.broadcast_to(np.asarray(activation, dtype=float), (len(muscles.muscles),))
    spec = mujoco.MjSpec.from_file(str(xml_path))
    configs = [config_of(b.muscle.params, length_offset=b.offset, initial_activation=float(a[i]), substeps=substeps,
                         integrator=integrator if b.kind in INTEGRATORS else None)
               for i, b in enumerate(muscles.muscles)]
    instances: dict[str, Any] = {}
    for kind in sorted({b.kind for b in muscles.muscles}):
        spec.activate_plugin(plugin_name(kind))
        group = [c for b, c in zip(muscles.muscles, configs) if b.kind == kind]
        if shared and all(c.keys() == group[0].keys() for c in group):
            inst = spec.add_plugin(name=f"musclesim:{kind}", plugin_name=plugin_name(kind), active=True)
            inst.config = {k: " ".join(c[k] for c in group) for k in group[0]}
            instances[kind] = inst
    if muscles.spec.joint_passive and not omit_joint_passive:
        spec.activate_plugin(plugin_name(JOINT_PASSIVE))
    # each replaced actuator keeps its place (the order MuJoCo sums the actuators' forces in)
    jps = [] if omit_joint_passive else list(muscles.spec.joint_passive)
    groups = [jps] if shared and jps else [[jp] for jp in jps]  # one instance for all (cheaper per step)
    for group in groups:
        name = "musclesim:joint_passive" if len(groups) == 1 and len(group) > 1 else f"musclesim:{group[0].actuator}"
        inst = spec.add_plugin(name=name, plugin_name=plugin_name(JOINT_PASSIVE), active=True)
        inst.config = {"angle_joints": " ".join("+".join(jp.angle_joints) for jp in group),
                       **{key: " ".join(repr(float(getattr(jp, key))) for jp in group)
                          for key in ("rest", "t_max", "shape", "range")}}
        for jp in group:
            _to_plugin(spec.actuator(jp.actuator), inst)
    for b, c in zip(muscles.muscles, configs):
        inst = instances.get(b.kind)
        if inst is None:
            inst = spec.add_plugin(name=f"musclesim:{b.name}", plugin_name=plugin_name(b.kind), active=True)
            inst.config = c
        _to_plugin(spec.actuator(b.actuator), inst)
    return spec


def load_plugin_model(name_or_path: str, *, kind: str | Mapping[str, str] | None = None,
                      overrides: Mapping[str, Mapping[str, Any]] | None = None,
                      activation: float | Sequence[float] = 0.0, substeps: str | int = "auto",
                      shared: bool = True, omit_joint_passive: bool = False,
                      integrator: str | None = "backward_euler") -> mujoco.MjModel:
    """A bundled model (or an MJCF path with a ``.muscles.toml``) compiled in plugin form."""
    model, path = load_model(name_or_path)
    ms = MuscleSet(model, read_spec(spec_path(path)), kind=kind, overrides=overrides)
    return plugin_spec(ms, path, activation=activation, substeps=substeps, shared=shared,
                       omit_joint_passive=omit_joint_passive, integrator=integrator).compile()
