"""musclesim's simulation API on any MuJoCo model whose muscles are engine plugins.

:class:`PluginSimulation` offers what :class:`~musclesim.sim.binding.Simulation` offers (names,
excitations, ``step``/``sync``, outputs, checkpoints, ``copy``, ``reset``) for a model that needs
no ``.muscles.toml``: its muscles are its ``musclesim.<kind>`` plugin actuators, on any tendon or
joint. :func:`musclesim.sim.rollout` runs it with the same schedules, events and
:class:`~musclesim.sim.Recording` as the callback path (a loop of ``mj_step`` + ``mj_forward`` per
step: the forward completes the muscle's step so each sample holds the state at its time).

Example::

    sim = PluginSimulation.load("myarm.xml")            # plain MJCF with musclesim plugin actuators
    rec = rollout(sim, 1.0, excitation=0.3)
    rec.muscle("biceps")["force"]
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import mujoco
import numpy as np

from musclesim.muscles import OUTPUT_NAMES

from . import excitation, plugin
from .errors import ModelFileError
from .plugin_step import QUANTITIES

__all__ = ["PluginSimulation", "PluginMuscles"]


class PluginMuscles:
    """The plugin muscles of a model, in actuator order: ``names``, ``actuator_ids``, ``kinds``,
    ``site_ids`` (the sites a rollout records: every site of the model) and ``views(data)``."""

    def __init__(self, model: mujoco.MjModel):
        self.model = model
        probe = mujoco.MjData(model)
        views = plugin.muscles(model, probe)
        if not views:
            raise ModelFileError("the model has no musclesim plugin muscles (actuators <plugin plugin=\"musclesim.KIND\"/>)")
        self.names = tuple(views)
        self.actuator_ids = np.array([v.actuator for v in views.values()], dtype=np.int64)
        self.kinds = tuple(v.kind for v in views.values())
        self.site_ids = np.arange(model.nsite, dtype=np.int64)
        # where each muscle's values sit in plugin_state (the same in every MjData of this model)
        adr = np.array([v.view.ctypes.data - probe.plugin_state.ctypes.data for v in views.values()]) // 8
        #: indices into ``plugin_state``: (n_muscles, N_OUT) outputs in OUTPUT_NAMES order, (n_muscles, 2)
        #: MTC length and velocity, (n_muscles,) error flags
        self.out_index = adr[:, None] + np.array([QUANTITIES[name] for name in OUTPUT_NAMES])[None, :]
        self.lv_index = adr[:, None] + np.array([QUANTITIES["mtc_length"], QUANTITIES["mtc_velocity"]])[None, :]
        self.err_index = adr + QUANTITIES["error"]


class PluginSimulation:
    """One simulation of a plugin-muscle model (see the module docstring).

    Args:
        model: a compiled model with ``musclesim.<kind>`` plugin actuators.
        data: its ``MjData`` (default a new one).
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData | None = None):
        self.model = model
        self.data = data if data is not None else mujoco.MjData(model)
        self.muscles = PluginMuscles(model)
        mujoco.mj_forward(self.model, self.data)

    @classmethod
    def load(cls, path: str | Path) -> "PluginSimulation":
        """Compile the MJCF at ``path`` (after ``import musclesim``: the plugins are registered)."""
        plugin.register()
        try:
            model = mujoco.MjModel.from_xml_path(str(path))
        except ValueError as exc:
            raise ModelFileError(f"{path}: the MJCF does not compile: {exc}") from None
        return cls(model)

    # ---- the Simulation API ---------------------------------------------------------------------
    @property
    def names(self) -> tuple[str, ...]:
        """The muscles' (actuators') names, in actuator order."""
        return self.muscles.names

    @property
    def n_muscles(self) -> int:
        """Number of plugin muscles."""
        return len(self.muscles.names)

    @property
    def time(self) -> float:
        """Simulated time (s)."""
        return float(self.data.time)

    def set_excitation(self, u: float | Sequence[float]) -> None:
        """Excitation per muscle (or one for all), written to the muscles' ``ctrl`` by the project's
        rule (:mod:`musclesim.sim.excitation`: NaN/inf refused, finite values clipped to [0, 1])."""
        held = np.empty(self.n_muscles)
        excitation.hold(u, held, self.names)
        self.data.ctrl[self.muscles.actuator_ids] = held

    @property
    def excitation(self) -> np.ndarray:
        """The muscles' ``ctrl`` (a copy)."""
        return self.data.ctrl[self.muscles.actuator_ids].copy()

    def step(self, nstep: int = 1) -> None:
        """``mj_step`` ``nstep`` times, then raise :class:`MuscleError` if a muscle stopped."""
        mujoco.mj_step(self.model, self.data, nstep=int(nstep))
        self.check()

    def sync(self) -> None:
        """``mj_forward``: completes the muscles' last step (docs/coupling.md, step rule)."""
        mujoco.mj_forward(self.model, self.data)
        self.check()

    def outputs(self) -> np.ndarray:
        """``(n_muscles, N_OUT)`` outputs (``OUTPUT_NAMES`` order) of the current muscle state."""
        return self.data.plugin_state[self.muscles.out_index]

    def output(self, name: str) -> np.ndarray:
        """One output column by name (``OUTPUT_NAMES``), per muscle."""
        return self.outputs()[:, OUTPUT_NAMES.index(name)]

    def l_mtc(self) -> np.ndarray:
        """Muscle-tendon lengths (m) the muscles last used."""
        return self.data.plugin_state[self.muscles.lv_index[:, 0]]

    def srs_onset(self) -> None:
        """Mark now as the stretch onset of the ``hill_srs`` muscles (:func:`musclesim.sim.plugin.srs_onset`;
        a rollout's ``Event(srs_onset=True)`` calls it)."""
        plugin.srs_onset(self.model, self.data)

    def check(self) -> None:
        """Raise :class:`~musclesim.sim.errors.MuscleError` if a muscle stopped (plugin.check)."""
        plugin.check(self.model, self.data)

    @property
    def failed(self) -> bool:
        """Whether a muscle flagged an error."""
        return bool(np.any(self.data.plugin_state[self.muscles.err_index] != 0))

    def reset(self, *, keyframe: str | None = None) -> None:
        """Reset MuJoCo (to ``keyframe`` if given): each muscle restarts at its isometric state there."""
        if keyframe is None:
            mujoco.mj_resetData(self.model, self.data)
        else:
            kid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_KEY, keyframe)
            if kid < 0:
                raise KeyError(f"no keyframe {keyframe!r} in the model")
            mujoco.mj_resetDataKeyframe(self.model, self.data, kid)
        mujoco.mj_forward(self.model, self.data)

    def get_state(self) -> np.ndarray:
        """MuJoCo's full physics state, which holds the muscles' (``mjSTATE_FULLPHYSICS``), and the controls."""
        spec = mujoco.mjtState.mjSTATE_FULLPHYSICS | mujoco.mjtState.mjSTATE_CTRL
        out = np.empty(mujoco.mj_stateSize(self.model, spec))
        mujoco.mj_getState(self.model, self.data, out, spec)
        return out

    def set_state(self, state: np.ndarray) -> None:
        """Restore a :meth:`get_state` checkpoint of this model."""
        spec = mujoco.mjtState.mjSTATE_FULLPHYSICS | mujoco.mjtState.mjSTATE_CTRL
        state = np.asarray(state, dtype=float)
        if state.shape != (mujoco.mj_stateSize(self.model, spec),):
            raise ValueError(f"state has shape {state.shape}; a checkpoint of this model has "
                             f"({mujoco.mj_stateSize(self.model, spec)},)")
        mujoco.mj_setState(self.model, self.data, state, spec)
        mujoco.mj_forward(self.model, self.data)

    def copy(self) -> "PluginSimulation":
        """An independent simulation (own ``MjData``) in the same state."""
        d2 = mujoco.MjData(self.model)
        mujoco.mj_copyData(d2, self.model, self.data)
        return PluginSimulation(self.model, d2)

    def close(self) -> None:
        """Nothing to release (no callback, no registry): for symmetry with ``Simulation``."""

    def __enter__(self) -> "PluginSimulation":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
