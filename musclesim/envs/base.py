"""Shared pieces of the musclesim dm_control domains: a muscle-driven ``Physics`` (the ``Task`` base
:class:`~musclesim.envs.task.MuscleTask` and ``make_environment`` are in :mod:`.task`, the reward
pieces in :mod:`.rewards`).

:class:`MusclePhysics` is a ``dm_control.mujoco.Physics`` whose ``physics.data`` is bound to a
:class:`musclesim.sim.Simulation`: the process-wide musclesim control callback advances every
muscle once per MuJoCo step (every physics sub-step of a control step) and writes its tension into
the muscle's actuator ``ctrl``. Three rules follow from that, and this class enforces them:

* **The action is excitation, never ``ctrl``.** :meth:`MusclePhysics.set_control` (which
  ``dm_control.suite.base.Task.before_step`` calls with the action) sets the muscles' excitations
  and never writes ``ctrl``. The excitation is held for every physics sub-step of the control step.
  :meth:`step` runs ``mj_step`` x n + ``mj_forward`` for both values of ``legacy_step`` (see
  there), so a raw action can never act as a tension on the first sub-step (the trap of
  dm_control's legacy Euler path, which starts with ``mj_step2`` on ``ctrl`` as it is); ``ctrl``
  of a muscle actuator always holds the tension of the last muscle advance.
* **The muscle state is part of the state.** :meth:`get_state` / :meth:`set_state` append the
  muscle state (Huxley bond distributions or Hill CE lengths, activations, held tensions,
  excitations) to dm_control's physics state; :meth:`copy` binds a new, independent muscle set to
  the copy and gives it the same muscle state.
* **Episode starts are isometric equilibria.** :meth:`equilibrate_muscles` puts every muscle at the
  isometric equilibrium of the current pose; tasks call it at the end of ``initialize_episode``.
  A bare ``physics.reset()`` (``mj_resetData``) returns the muscles to the equilibrium of the
  model's reference pose (the musclesim callback does that when it sees the step counter go back).

**The muscles are drawn in every frame.** MuJoCo does not draw ``<fixed>`` tendons, so
:meth:`MusclePhysics.render` (what ``env.physics.render()``, shimmy's and musclesim's Gymnasium
``render_mode="rgb_array"`` call) adds each muscle to the scene through dm_control's
``scene_callback``, coloured by activation (:class:`musclesim.render.paths.MuscleDrawer`, the same
drawing as ``musclesim render``); ``muscles=False`` leaves them out, a ``scene_callback`` of the
caller still runs after.

Muscle failures (a non-finite muscle value, see :class:`musclesim.sim.MuscleError`) are raised from
:meth:`step` as ``dm_control.rl.control.PhysicsError``, as dm_control does for a diverged physics.
"""

from __future__ import annotations

from typing import Any, Callable, Mapping, Sequence

import mujoco
import numpy as np
from dm_control import mujoco as dm_mujoco
from dm_control.mujoco import wrapper
from dm_control.rl import control

from musclesim.muscles import N_OUT, OUT_FORCE, OUTPUT_NAMES
from musclesim.render.paths import MuscleDrawer
from musclesim.sim import MuscleError, MuscleSet, Simulation, SimState, load_model, read_spec, spec_path
from musclesim.sim import excitation as excitation_rule
from musclesim.sim.spec import ModelSpec

from .rewards import effort_term, norm, tolerance  # noqa: F401  (re-exported: the tasks' reward pieces)

__all__ = ["MusclePhysics", "MuscleKind", "tolerance", "norm", "effort_term"]

#: ``"huxley" | "hill_expanded" | "hill_simple"``, or ``{muscle name: kind}`` (unnamed muscles get
#: the model spec's ``default_kind``).
MuscleKind = str | Mapping[str, str]

_DSBL_ACTUATION = int(mujoco.mjtDisableBit.mjDSBL_ACTUATION)
_COL_ACT = OUTPUT_NAMES.index("activation")
_COL_STIFF = OUTPUT_NAMES.index("stiffness")


class MusclePhysics(dm_mujoco.Physics):
    """``dm_control.mujoco.Physics`` with musclesim muscles on its fixed tendons.

    Build one with :meth:`load`. Named accessors of the muscles (arrays of shape ``(n_muscles,)``,
    in the order of :attr:`muscle_names`): :meth:`muscle_lengths` (l_MTC, m),
    :meth:`muscle_velocities` (v_MTC, m/s, + = lengthening), :meth:`muscle_activations` (0-1),
    :meth:`muscle_forces` (MTC tension, N), :meth:`muscle_stiffness` (CE stiffness dF_CE/dl_CE,
    N/m), :meth:`excitation` (0-1).
    """

    _sim: Simulation | None = None
    _config: tuple[ModelSpec, Any, Any] | None = None
    _drawer: MuscleDrawer | None = None
    _raw: tuple[Any, Any] | None = None  # (MjModel, MjData) of the bound muscles, set by _bind

    # ---- construction --------------------------------------------------------------------------
    @classmethod
    def load(cls, model_name: str, *, muscle: MuscleKind = "huxley",
             muscle_overrides: Mapping[str, Mapping[str, Any]] | None = None,
             edit: Callable[[mujoco.MjSpec], None] | None = None) -> "MusclePhysics":
        """Compile shipped model ``model_name`` (``musclesim.resources``) and bind its muscles.

        Args:
            model_name: e.g. ``"arm_1dof_ball"``; its ``.muscles.toml`` gives the muscles.
            muscle: kind for all muscles, or ``{muscle name: kind}``.
            muscle_overrides: ``{muscle name or "*": {parameter: value}}`` (see ``MuscleSet``).
            edit: optional function that adds *visual-only* elements (e.g. a target marker) to the
                model's ``MjSpec`` before it is compiled; it must not change any physical value.
        """
        model, path = load_model(model_name)
        if edit is not None:
            mspec = mujoco.MjSpec.from_file(str(path))
            edit(mspec)
            model = mspec.compile()
        spec = read_spec(spec_path(path))
        physics = cls.from_model(wrapper.MjModel(model))
        physics._bind(spec, muscle, muscle_overrides)
        return physics

    def _bind(self, spec: ModelSpec, kind: Any, overrides: Any) -> None:
        muscles = MuscleSet(self.model.ptr, spec, kind=kind, overrides=overrides)
        self._sim = Simulation(muscles, data=self.data.ptr)
        self._config = (spec, kind, overrides)
        names = muscles.names
        self._muscle_names = names
        self._actuator_ids = muscles.actuator_ids.copy()
        self._tendon_ids = muscles.tendon_ids.copy()
        # muscle part of the state vector: state, held tensions, outputs, excitations, error flag
        nm = len(names)
        self._n_muscle_state = int(muscles.s_off[-1]) + nm + nm * N_OUT + nm + 1
        # hot-path views, taken once (the env step reads them every control step; dm_control's named
        # indexing and the copying accessors cost tens of microseconds per step, see bench_envs.py)
        d = self.data.ptr
        self._raw = (self.model.ptr, d)
        self._ten_length, self._ten_velocity = d.ten_length, d.ten_velocity
        self._offsets = muscles.offsets
        self._u = self._sim.excitation_buffer
        self._out = self._sim.output_buffer
        self._zeros = np.zeros(nm)
        # the muscle observations' flat indices into the (n_muscles, N_OUT) outputs: activations,
        # forces, stiffnesses (write_muscle_observations)
        self._obs_out_idx = np.array([c + N_OUT * i for c in (_COL_ACT, OUT_FORCE, _COL_STIFF) for i in range(nm)],
                                     dtype=np.intp)

    @property
    def simulation(self) -> Simulation:
        """The bound :class:`musclesim.sim.Simulation` (muscle set, outputs, callback bookkeeping)."""
        if self._sim is None:
            raise RuntimeError("this Physics has no muscles bound; build it with MusclePhysics.load(...)")
        return self._sim

    @property
    def muscle_names(self) -> tuple[str, ...]:
        """The muscles' names, in MJCF (action) order."""
        return self._muscle_names

    @property
    def muscle_kinds(self) -> tuple[str, ...]:
        """The muscle kind of each muscle (``"huxley"``, ...), in action order."""
        return tuple(b.kind for b in self.simulation.muscles.muscles)

    @property
    def muscle_tendons(self) -> tuple[str, ...]:
        """The fixed tendon of each muscle, in muscle (action) order (what a video draws)."""
        return tuple(b.tendon for b in self.simulation.muscles.muscles)

    @property
    def n_muscles(self) -> int:
        """Number of muscles (the action's length)."""
        return len(self._muscle_names)

    @property
    def muscle_actuator_ids(self) -> np.ndarray:
        """``ctrl`` indices of the muscle actuators (written only by the musclesim callback)."""
        return self._actuator_ids.copy()

    # ---- control -------------------------------------------------------------------------------
    def set_excitation(self, excitation: Sequence[float] | np.ndarray) -> None:
        """Excitation in [0, 1] per muscle (shape ``(n_muscles,)``), held for every sub-step.

        The rule of :mod:`musclesim.sim.excitation`, as for a ``Simulation``: values outside [0, 1]
        are clipped (like MuJoCo's ``ctrlrange``); NaN raises ``ValueError``.
        """
        u = np.asarray(excitation, dtype=np.float64)
        if u.shape != self._zeros.shape:  # an action is one value per muscle (no scalar broadcast)
            raise ValueError(f"excitation has shape {u.shape}; expected ({self.n_muscles},), one value per "
                             f"muscle {', '.join(self._muscle_names)}")
        excitation_rule.hold(u, self._u, self._muscle_names)  # the held excitation, in place

    def set_control(self, control: Sequence[float] | np.ndarray) -> None:
        """The action of a musclesim task is excitation: same as :meth:`set_excitation`.

        Overrides dm_control's ``np.copyto(data.ctrl, control)`` so that nothing (not
        ``base.Task.before_step``, not a wrapper) can write an action into a muscle actuator's
        ``ctrl``, which holds the muscle tension in N. Other actuators (the wrist's perturbator) are
        set by their task through ``physics.named.data.ctrl``.
        """
        self.set_excitation(control)

    def step(self, nstep: int = 1) -> None:
        """``nstep`` MuJoCo steps, the muscles advanced once per step; then ``mj_forward``.

        Both values of dm_control's ``legacy_step`` step this way. dm_control's legacy step ends
        with ``mj_step1`` (and, for Euler, starts with ``mj_step2``), but in MuJoCo 4.0.1
        ``mj_step1`` increments ``timer[mjTIMER_STEP]``, the counter by which the musclesim
        callback recognises a completed step, so the muscles would advance ``nstep + 1`` times.
        ``mj_step`` x nstep + ``mj_forward`` gives the same trajectory as the legacy step and the
        same up-to-date position- and velocity-dependent fields it exists for, and the
        ``mj_forward`` completes the last step's muscle advance with this control step's
        excitation (the callback advances a step's muscles the first time MuJoCo evaluates the new
        time). It never runs ``mj_step2`` on a ``ctrl`` that the callback has not just written.
        """
        m, d = self._raw
        # dm_control's check_invalid_state (a warning counter went up: PhysicsError), without its
        # context manager's cost unless a counter moved
        warnings = self._warnings
        before = warnings.tobytes()
        mujoco.mj_step(m, d, nstep)
        mujoco.mj_forward(m, d)
        if warnings.tobytes() != before:
            self._check_new_warnings(before)
        sim = self._sim
        if sim is None or sim.failed:
            self.check_muscles()  # raises (no muscles bound, or a muscle failed)

    def _check_new_warnings(self, before: bytes) -> None:
        """dm_control's ``check_invalid_state`` exit for warning counts ``before`` (raw bytes) the
        step: its PhysicsError message, or its log line inside ``suppress_physics_errors``."""
        check = self.check_invalid_state()
        check.__enter__()
        np.copyto(self._warnings_before, np.frombuffer(before, dtype=self._warnings.dtype))
        check.__exit__(None, None, None)

    def time(self) -> float:
        """Simulation time (s): dm_control's ``physics.time()``, read from the raw ``MjData``."""
        raw = self._raw
        return raw[1].time if raw is not None else super().time()

    def reset(self, keyframe_id: int | None = None) -> None:
        """dm_control's ``reset``: ``mj_resetData`` (or ``mj_resetDataKeyframe``), then a forward
        pass with actuation disabled (see :meth:`after_reset`)."""
        if keyframe_id is not None:
            super().reset(keyframe_id)
            return
        mujoco.mj_resetData(self.model.ptr, self.data.ptr)
        self._forward_without_actuation()

    def after_reset(self) -> None:
        """dm_control's ``after_reset``: a forward pass with actuation disabled."""
        self._forward_without_actuation()

    def _forward_without_actuation(self) -> None:
        """dm_control's ``with model.disable("actuation"): physics.forward()`` (which checks the
        warnings as :meth:`step` does), without its two context managers. Also run by dm_control
        while it builds the physics, before the muscles are bound."""
        m, d = self.model.ptr, self.data.ptr
        opt = m.opt
        old = opt.disableflags
        opt.disableflags = old | _DSBL_ACTUATION
        try:
            warnings = self._warnings
            before = warnings.tobytes()
            mujoco.mj_forward(m, d)
            if warnings.tobytes() != before:
                self._check_new_warnings(before)
        finally:
            opt.disableflags = old

    def check_muscles(self) -> None:
        """Raise ``PhysicsError`` (from the ``MuscleError``) if a muscle produced a non-finite value."""
        if not self.simulation.failed:
            return
        try:
            self.simulation.check()
        except MuscleError as exc:
            raise control.PhysicsError(str(exc)) from exc

    # ---- rendering -----------------------------------------------------------------------------
    def render(self, height: int = 240, width: int = 320, camera_id: int | str = -1, *args,
               muscles: bool = True, scene_callback: Callable[[Any, mujoco.MjvScene], None] | None = None,
               **kwargs) -> np.ndarray:
        """dm_control's ``Physics.render`` with the muscles drawn (coloured by activation, grey 0
        to red 1); ``muscles=False``: MuJoCo's scene only. Other arguments as dm_control's."""
        if not muscles:
            return super().render(height, width, camera_id, *args, scene_callback=scene_callback, **kwargs)

        def draw(physics, scene):
            physics.draw_muscles(scene)
            if scene_callback is not None:
                scene_callback(physics, scene)

        return super().render(height, width, camera_id, *args, scene_callback=draw, **kwargs)

    def draw_muscles(self, scene: mujoco.MjvScene) -> None:
        """Append every muscle, coloured by its activation, to an ``mjvScene`` updated from this
        physics' data (a ``scene_callback``, or your own ``mjv_updateScene``)."""
        if self._drawer is None:
            self._drawer = MuscleDrawer(self.model.ptr, [b.tendon for b in self.simulation.muscles.muscles])
        self._drawer.draw(self.model.ptr, self.data.ptr, scene, self.muscle_activations())

    # ---- muscle state --------------------------------------------------------------------------
    def equilibrate_muscles(self, activation: float | Sequence[float]) -> None:
        """Put every muscle at the isometric equilibrium of the current pose (``qpos``).

        ``activation`` (0-1, scalar or per muscle) is also the excitation held until the first
        action, so the start is a steady state of the activation dynamics too.
        """
        sim = self.simulation
        a = np.broadcast_to(np.asarray(activation, dtype=np.float64), (self.n_muscles,)).copy()
        a_list = a.tolist()
        if not all(0.0 <= x <= 1.0 for x in a_list):
            raise ValueError(f"activation = {activation!r}: each value must be in [0, 1]")
        m, d = self._raw
        mujoco.mj_fwdPosition(m, d)
        lengths = sim.l_mtc().tolist()
        states, outs = [], []
        for b, length, act in zip(sim.muscles.muscles, lengths, a_list):
            s = b.muscle.initial_state(length, act)
            out = b.muscle.evaluate(s, length)
            if not np.isfinite(out).all():
                raise control.PhysicsError(
                    f"muscle {b.name!r} ({b.kind}) has no finite isometric equilibrium at l_MTC = "
                    f"{length:.6g} m; the initial pose is outside the muscle's range")
            states.append(s)
            outs.append(out)
        out = np.array(outs).reshape(self.n_muscles, N_OUT)
        sim.set_state(SimState(physics=self._full_physics_state(), muscle=np.concatenate(states),
                               held=out[:, OUT_FORCE].copy(), out=out, excitation=a, error=0))

    def _full_physics_state(self) -> np.ndarray:
        sig = mujoco.mjtState.mjSTATE_FULLPHYSICS
        st = np.empty(mujoco.mj_stateSize(self.model.ptr, sig))
        mujoco.mj_getState(self.model.ptr, self.data.ptr, st, sig)
        return st

    def muscle_state(self) -> np.ndarray:
        """The muscle part of :meth:`get_state`, shape ``(n_muscle_state,)``."""
        st = self.simulation.get_state()
        return np.concatenate([st.muscle, st.held, st.out.ravel(), st.excitation, [float(st.error)]])

    def set_muscle_state(self, vec: np.ndarray) -> None:
        """Restore a :meth:`muscle_state` vector (physics state as it is now)."""
        vec = np.asarray(vec, dtype=np.float64)
        if vec.shape != (self._n_muscle_state,):
            raise ValueError(f"muscle state has shape {vec.shape}; expected ({self._n_muscle_state},)")
        nm = self.n_muscles
        ns = self._n_muscle_state - 2 * nm - nm * N_OUT - 1
        k = np.cumsum([ns, nm, nm * N_OUT, nm])
        self.simulation.set_state(SimState(
            physics=self._full_physics_state(), muscle=vec[:k[0]].copy(), held=vec[k[0]:k[1]].copy(),
            out=vec[k[1]:k[2]].reshape(nm, N_OUT).copy(), excitation=vec[k[2]:k[3]].copy(), error=int(vec[-1])))

    def get_state(self, sig: int | None = None) -> np.ndarray:
        """dm_control's physics state (``sig`` as there) followed by :meth:`muscle_state`."""
        return np.concatenate([super().get_state(sig), self.muscle_state()])

    def set_state(self, physics_state: np.ndarray, sig: int | None = None) -> None:
        """Restore a :meth:`get_state` vector (MuJoCo part, then the muscles)."""
        physics_state = np.asarray(physics_state, dtype=np.float64)
        n = self._n_muscle_state
        if physics_state.ndim != 1 or physics_state.size <= n:
            raise ValueError(f"state has shape {physics_state.shape}; expected a vector from get_state() "
                             f"(MuJoCo state + {n} muscle values)")
        super().set_state(physics_state[:-n], sig)
        self.set_muscle_state(physics_state[-n:])

    def copy(self, share_model: bool = False) -> "MusclePhysics":
        """An independent copy: own ``MjData``, own muscle set and callback slot, same state."""
        new = super().copy(share_model=share_model)
        new.legacy_step = self.legacy_step
        new._bind(*self._config)
        new.set_muscle_state(self.muscle_state())
        return new

    def free(self) -> None:
        if self._sim is not None:
            self._sim.close()
            self._sim = None
        super().free()

    def __getstate__(self):
        raise TypeError("a musclesim Physics cannot be pickled (its muscles live outside MjData); save "
                        "physics.get_state() and restore it with physics.set_state() on a new environment")

    # ---- muscle accessors (n_muscles,) -----------------------------------------------------------
    def muscle_lengths(self) -> np.ndarray:
        """MTC length l_MTC (m) of each muscle (thesis eq. 2.4)."""
        return self._offsets + self._ten_length[self._tendon_ids]  # = Simulation.l_mtc()

    def muscle_velocities(self) -> np.ndarray:
        """MTC velocity v_MTC (m/s, positive = lengthening) of each muscle."""
        return self._ten_velocity[self._tendon_ids]

    def muscle_activations(self) -> np.ndarray:
        """Activation (0-1) of each muscle."""
        return self._out[:, _COL_ACT].copy()

    def muscle_forces(self) -> np.ndarray:
        """MTC tension (N, pulling) of each muscle, the value in its actuator's ``ctrl``."""
        return self._out[:, OUT_FORCE].copy()

    def muscle_stiffness(self) -> np.ndarray:
        """CE stiffness dF_CE/dl_CE (N/m); for Huxley the short-range stiffness of the bonds."""
        return self._out[:, _COL_STIFF].copy()

    def excitation(self) -> np.ndarray:
        """Excitation (0-1) currently held for each muscle."""
        return self._u.copy()

    def write_muscle_observations(self, out: np.ndarray, start: int) -> None:
        """Write :meth:`muscle_lengths`, :meth:`muscle_velocities`, :meth:`muscle_activations`,
        :meth:`muscle_forces`, :meth:`muscle_stiffness`, one after another, into ``out[start:]``
        (the same values and sums, without an array per accessor)."""
        tl, tv, off, tids, o = self._ten_length, self._ten_velocity, self._offsets, self._tendon_ids, self._out
        if tids.size == 1:  # one muscle: five floats
            t = tids.item(0)
            out[start:start + 5] = [off.item(0) + tl.item(t), tv.item(t), *o.take(self._obs_out_idx).tolist()]
            return
        nm = tids.size
        np.add(off, tl.take(tids), out=out[start:start + nm])
        tv.take(tids, out=out[start + nm:start + 2 * nm], mode="clip")  # valid indices: no buffered out
        o.take(self._obs_out_idx, out=out[start + 2 * nm:start + 5 * nm], mode="clip")

    def mean_excitation(self) -> float:
        """Mean of :meth:`excitation` (``np.mean``'s arithmetic: ``add.reduce / n``), without the copy."""
        u = self._u
        n = u.size
        if n <= 2:  # add.reduce of one or two values is the value, or their one sum: the same in floats
            return u.item(0) / 1 if n == 1 else (u.item(0) + u.item(1)) / 2
        return float(np.add.reduce(u) / n)
