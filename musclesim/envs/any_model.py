"""An environment for any MuJoCo model whose muscles are musclesim engine plugins (or MuJoCo
``<muscle>`` s, converted on load): :func:`load_model`.

    from musclesim import envs
    env = envs.load_model("myoelbow", muscle="huxley", task_kwargs={"random": 0})   # a myo_sim name,
    ts = env.reset()                                                               # an MJCF path or an MjSpec
    ts = env.step(np.full(env.action_spec().shape, 0.2))

The model: an MJCF path, a ``myo_sim`` model name (MyoSuite's models, when ``myo-sim`` is
installed; :func:`musclesim.sim.convert.source_spec`) or a ``mujoco.MjSpec``. With ``muscle=KIND``
(or ``{muscle name: KIND}``) its MuJoCo muscles are first converted by
:func:`musclesim.sim.convert.convert` (``muscle_overrides`` are convert's ``overrides``); with
``muscle=None`` the model must already have ``musclesim.<kind>`` plugin actuators. The model's own
timestep is kept (the plugin's muscle sub-steps give the accuracy, docs/coupling.md).

Task ``pose`` (:class:`PoseTask`): bring the limited hinge and slide joints to a target pose drawn
uniformly from their ranges with the task's seed; the episode starts at the model's reference pose
(``qpos0``, clipped into the ranges; ``start="random"``: drawn from the ranges too) with every muscle
at its isometric state there (activation ``initial_activation`` of the plugin, held as the
excitation until the first action).

Action (``BoundedArray`` (n_muscles,), float64, [0, 1], named by the muscles' actuators, tab
separated): the excitation of each plugin muscle, by the rule of :mod:`musclesim.sim.excitation`
(values outside [0, 1] clipped, NaN refused), held over the control step's physics steps. Other
actuators of the model keep ``ctrl`` = 0.

Observations (all float64; :data:`UNITS` gives each key's unit, :meth:`PluginPhysics.observation_names`
the element of each value):

===================== =========== ======= ==================================================
key                   shape       unit    what
===================== =========== ======= ==================================================
``joint_position``    (n_joints,) rad / m ``qpos`` of every hinge (rad) and slide (m) joint
``joint_velocity``    (n_joints,) rad/s,  ``qvel`` of the same joints
                                  m/s
``target``            (n_pose,)   rad / m the target of each limited hinge / slide joint
``muscle_length``     (n_muscles) m       MTC length (actuator length + the plugin's length_offset)
``muscle_velocity``   (n_muscles) m/s     MTC velocity, positive = lengthening
``muscle_activation`` (n_muscles) 1       activation, 0-1
``muscle_force``      (n_muscles) N       MTC tension (positive = pulling)
``muscle_stiffness``  (n_muscles) N/m     CE stiffness dF_CE/dl_CE (Huxley: short-range stiffness)
===================== =========== ======= ==================================================

Reward (in [0, 1]): ``0.8 pose + 0.2 effort``; ``pose`` = 1 while the RMS joint error, each joint's
error divided by its range, is within ``tolerance`` (default 0.02), falling as a Gaussian to 0.1 at
``tolerance + margin`` (margin default 0.2); ``effort`` = 1 - (mean excitation)^2.

Drawing: :meth:`PluginPhysics.render` colours each muscle's spatial tendon (which MuJoCo draws,
wrapping included) by its activation, grey 0 to red 1 (:func:`musclesim.render.paths.colour_plugin_muscles`);
:func:`write_video` records an episode.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import mujoco
import numpy as np
from dm_control import mujoco as dm_mujoco
from dm_control.mujoco import wrapper
from dm_control.rl import control

from musclesim.muscles import OUTPUT_NAMES
from musclesim.render.paths import MUSCLE_VIEW, MUSCLE_VIEW_AZIMUTH, MUSCLE_VIEW_ELEVATION, colour, tendon_framing
from musclesim.sim import excitation as excitation_rule
from musclesim.sim.errors import ModelFileError, MuscleError, SpecError
from musclesim.sim.plugin import check as check_plugins
from musclesim.sim.plugin import register
from musclesim.sim.plugin_sim import PluginMuscles

from .rewards import Tolerance, effort_term, norm
from .task import MuscleTask, make_environment

__all__ = ["PluginPhysics", "PoseTask", "load_model", "write_video", "UNITS", "TASKS"]

#: observation key -> unit (joint keys: rad for hinges, m for slides, as listed in the module doc)
UNITS = {"joint_position": "rad | m", "joint_velocity": "rad/s | m/s", "target": "rad | m",
         "muscle_length": "m", "muscle_velocity": "m/s", "muscle_activation": "1", "muscle_force": "N",
         "muscle_stiffness": "N/m"}
_SCALAR_JOINTS = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))
_COLS = [OUTPUT_NAMES.index(n) for n in ("activation", "force", "stiffness")]
_DSBL_ACTUATION = int(mujoco.mjtDisableBit.mjDSBL_ACTUATION)
#: default control step (s) when the model's timestep does not divide it: 10 physics steps at least 1
CONTROL_TIMESTEP = 0.02
TIME_LIMIT = 2.0


def _compile(model: str | os.PathLike | mujoco.MjSpec, muscle: Any, overrides: Any) -> tuple[mujoco.MjModel, str]:
    """The compiled model and a name for messages; MuJoCo muscles converted when ``muscle`` is given."""
    from musclesim.sim.convert import convert, source_spec

    register()
    if isinstance(model, mujoco.MjSpec):
        spec, label = model, "the MjSpec"
    else:
        spec, label = source_spec(model), str(model)
    if muscle is not None:
        try:
            spec = convert(spec, muscle, overrides)
        except SpecError as exc:
            raise ValueError(f"{label}: {exc}") from None
    elif overrides:
        raise ValueError(f"{label}: muscle_overrides are convert()'s overrides; give muscle=KIND to convert")
    try:
        return spec.compile(), label
    except ValueError as exc:
        raise ModelFileError(f"{label}: the model does not compile: {' '.join(str(exc).split())}") from None


class PluginPhysics(dm_mujoco.Physics):
    """``dm_control.mujoco.Physics`` of a model with musclesim plugin muscles (:meth:`load`).

    The muscle state is in ``data.plugin_state``, which dm_control's ``get_state`` / ``set_state``
    and ``copy`` already carry. Named accessors, ``(n_muscles,)`` in actuator order:
    :meth:`muscle_lengths` (m), :meth:`muscle_velocities` (m/s), :meth:`muscle_activations`,
    :meth:`muscle_forces` (N), :meth:`muscle_stiffness` (N/m), :meth:`excitation`;
    :meth:`joint_positions` / :meth:`joint_velocities` of the hinge and slide joints.
    """

    _muscles: PluginMuscles | None = None

    @classmethod
    def load(cls, model: str | os.PathLike | mujoco.MjSpec, *, muscle: Any = None,
             muscle_overrides: Mapping[str, Mapping[str, Any]] | None = None) -> "PluginPhysics":
        """Compile ``model`` (path, ``myo_sim`` name or ``MjSpec``; MuJoCo muscles converted to ``muscle``
        when given) and find its plugin muscles. Raises ``ValueError`` / ``ModelFileError`` naming the model."""
        m, label = _compile(model, muscle, muscle_overrides)
        physics = cls.from_model(wrapper.MjModel(m))
        try:
            physics._bind()
        except ModelFileError as exc:
            raise ModelFileError(f"{label}: {exc}; convert its MuJoCo muscles with muscle=KIND") from None
        physics.label = label
        return physics

    def _bind(self) -> None:
        m = self.model.ptr
        self._muscles = mus = PluginMuscles(m)
        self._act = mus.actuator_ids.copy()
        self._names = mus.names
        self._u = np.zeros(len(mus.names))
        self._out_idx = mus.out_index[:, _COLS].T.ravel().copy()  # activation, force, stiffness rows
        self._lv_idx = mus.lv_index.T.ravel().copy()              # length, velocity rows
        self._err_idx = mus.err_index.copy()
        tendon = int(mujoco.mjtTrn.mjTRN_TENDON)
        self._tendons = np.array([m.actuator_trnid[a, 0] if m.actuator_trntype[a] == tendon else -1
                                  for a in self._act], dtype=np.intp)
        self._rgba0 = m.tendon_rgba.copy()
        self._joints = np.array([j for j in range(m.njnt) if int(m.jnt_type[j]) in _SCALAR_JOINTS], dtype=np.intp)
        self._qadr = m.jnt_qposadr[self._joints].astype(np.intp)
        self._vadr = m.jnt_dofadr[self._joints].astype(np.intp)
        limited = np.array([bool(m.jnt_limited[j]) for j in self._joints], dtype=bool)
        self._pose = np.flatnonzero(limited)  # indices into the scalar joints
        self._range = m.jnt_range[self._joints[self._pose]].copy()

    # ---- names -----------------------------------------------------------------------------------
    @property
    def muscle_names(self) -> tuple[str, ...]:
        """The plugin muscles' actuator names, in actuator (action) order."""
        return self._names

    @property
    def muscle_kinds(self) -> tuple[str, ...]:
        """The musclesim kind of each muscle."""
        return self._muscles.kinds

    @property
    def muscle_tendons(self) -> tuple[str, ...]:
        """The tendon each muscle pulls on (``""`` for a muscle on a joint or another transmission), in
        actuator order: what a video colours (:func:`musclesim.render.scenes.episode_clip`)."""
        m = self.model.ptr
        return tuple(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_TENDON, int(t)) or "" if t >= 0 else ""
                     for t in self._tendons)

    @property
    def n_muscles(self) -> int:
        """Number of plugin muscles (the action's length)."""
        return len(self._names)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """The hinge and slide joints observed, in model order."""
        return tuple(mujoco.mj_id2name(self.model.ptr, mujoco.mjtObj.mjOBJ_JOINT, int(j)) or f"joint {j}"
                     for j in self._joints)

    @property
    def pose_joint_names(self) -> tuple[str, ...]:
        """The limited hinge and slide joints (those a pose target is drawn for)."""
        names = self.joint_names
        return tuple(names[i] for i in self._pose)

    @property
    def pose_ranges(self) -> np.ndarray:
        """``(n_pose, 2)`` range of each pose joint (rad or m)."""
        return self._range.copy()

    def observation_names(self) -> dict[str, tuple[str, ...]]:
        """Observation key -> the element (joint or muscle) of each of its values."""
        j, p, mu = self.joint_names, self.pose_joint_names, self._names
        return {"joint_position": j, "joint_velocity": j, "target": p, **{k: mu for k in (
            "muscle_length", "muscle_velocity", "muscle_activation", "muscle_force", "muscle_stiffness")}}

    # ---- control and stepping -------------------------------------------------------------------
    def set_excitation(self, excitation: Sequence[float] | np.ndarray) -> None:
        """Excitation per muscle (shape ``(n_muscles,)``), by :mod:`musclesim.sim.excitation`'s rule
        (clipped to [0, 1], NaN / inf refused), written into the muscles' ``ctrl``."""
        u = np.asarray(excitation, dtype=np.float64)
        if u.shape != self._u.shape:
            raise ValueError(f"excitation has shape {u.shape}; expected ({self.n_muscles},), one value per "
                             f"muscle {', '.join(self._names)}")
        excitation_rule.hold(u, self._u, self._names)
        self.data.ptr.ctrl[self._act] = self._u

    def set_control(self, control: Sequence[float] | np.ndarray) -> None:
        """The action is excitation: :meth:`set_excitation` (never a raw copy into ``ctrl``)."""
        self.set_excitation(control)

    def excitation(self) -> np.ndarray:
        """The excitation (0-1) held for each muscle."""
        return self._u.copy()

    def mean_excitation(self) -> float:
        """Mean held excitation (the effort term's argument)."""
        return float(np.mean(self._u))

    def step(self, nstep: int = 1) -> None:
        """``mj_step`` x ``nstep`` then ``mj_forward`` (which completes the last step's muscle advance,
        docs/coupling.md); dm_control's invalid-state check, and a stopped muscle as ``PhysicsError``."""
        m, d = self.model.ptr, self.data.ptr
        with self.check_invalid_state():
            mujoco.mj_step(m, d, nstep)
            mujoco.mj_forward(m, d)
        if np.any(d.plugin_state[self._err_idx] != 0):
            try:
                check_plugins(m, d)
            except MuscleError as exc:
                raise control.PhysicsError(str(exc)) from exc

    def equilibrate_muscles(self, activation: float | Sequence[float] | None = None) -> None:
        """Build every muscle's isometric state at the current pose (``qpos``), after a reset: the plugin
        does it at the first evaluation after ``mj_resetData``, at its ``initial_activation``, which is
        then held as the excitation. ``activation``, if given, must be that value (convert with
        ``overrides={"*": {"initial_activation": a}}`` for another)."""
        m, d = self.model.ptr, self.data.ptr
        mujoco.mj_forward(m, d)
        a = self.muscle_activations()
        if activation is not None and not np.allclose(a, np.broadcast_to(activation, a.shape), rtol=0, atol=1e-12):
            raise ValueError(f"activation = {activation!r}: the plugin muscles start at their initial_activation "
                             f"{a.tolist()} (convert with overrides={{'*': {{'initial_activation': a}}}})")
        self.set_excitation(a)

    # ---- observations ---------------------------------------------------------------------------
    def joint_positions(self) -> np.ndarray:
        """``qpos`` of the hinge (rad) and slide (m) joints."""
        return self.data.ptr.qpos[self._qadr]

    def joint_velocities(self) -> np.ndarray:
        """``qvel`` of the hinge (rad/s) and slide (m/s) joints."""
        return self.data.ptr.qvel[self._vadr]

    def pose_positions(self) -> np.ndarray:
        """``qpos`` of the limited (pose) joints."""
        return self.data.ptr.qpos[self._qadr[self._pose]]

    def set_pose(self, q: np.ndarray) -> None:
        """Put the pose joints at ``q`` (other coordinates unchanged), velocities zero."""
        d = self.data.ptr
        d.qpos[self._qadr[self._pose]] = q
        d.qvel[:] = 0.0

    def _col(self, i: int) -> np.ndarray:
        n = self.n_muscles
        return self.data.ptr.plugin_state[self._out_idx[i * n:(i + 1) * n]]

    def muscle_lengths(self) -> np.ndarray:
        """MTC length (m) of each muscle, as the muscle last used it."""
        return self.data.ptr.plugin_state[self._lv_idx[:self.n_muscles]]

    def muscle_velocities(self) -> np.ndarray:
        """MTC velocity (m/s, positive = lengthening) of each muscle."""
        return self.data.ptr.plugin_state[self._lv_idx[self.n_muscles:]]

    def muscle_activations(self) -> np.ndarray:
        """Activation (0-1) of each muscle."""
        return self._col(0)

    def muscle_forces(self) -> np.ndarray:
        """MTC tension (N, pulling) of each muscle."""
        return self._col(1)

    def muscle_stiffness(self) -> np.ndarray:
        """CE stiffness dF_CE/dl_CE (N/m) of each muscle."""
        return self._col(2)

    def write_muscle_observations(self, out: np.ndarray, start: int) -> None:
        """The five muscle observations (length, velocity, activation, force, stiffness), one after
        another, into ``out[start:]``."""
        n, ps = self.n_muscles, self.data.ptr.plugin_state
        out[start:start + 2 * n] = ps[self._lv_idx]
        out[start + 2 * n:start + 5 * n] = ps[self._out_idx]

    # ---- drawing --------------------------------------------------------------------------------
    def colour_muscles(self) -> None:
        """Set each muscle's tendon colour (``model.tendon_rgba``) from its activation (visual only)."""
        rgba = self.model.ptr.tendon_rgba
        for t, a in zip(self._tendons.tolist(), self.muscle_activations().tolist()):
            if t >= 0:
                rgba[t] = colour(a)

    def muscle_view(self) -> tuple[np.ndarray, float]:
        """``(lookat, distance)`` (m) of a camera that frames the muscles' tendon paths (their points'
        centre, 1.5x their largest extent, at least 0.3 m: :func:`musclesim.render.paths.tendon_framing`)."""
        return tendon_framing(self.data.ptr, self._tendons.tolist())

    def render(self, height: int = 240, width: int = 320, camera_id: int | str = -1, *args, muscles: bool = True,
               **kwargs) -> np.ndarray:
        """dm_control's ``render`` with the muscles' tendons coloured by activation (``muscles=False``: the
        model's own colours). ``camera_id="muscles"``: a camera framing the muscles (:meth:`muscle_view`),
        from the side (azimuth 90 deg, elevation -10 deg)."""
        if muscles:
            self.colour_muscles()
        else:
            self.model.ptr.tendon_rgba[:] = self._rgba0
        if camera_id == MUSCLE_VIEW and mujoco.mj_name2id(self.model.ptr, mujoco.mjtObj.mjOBJ_CAMERA, MUSCLE_VIEW) < 0:
            from dm_control.mujoco.engine import MovableCamera

            cam = MovableCamera(self, height, width)
            lookat, distance = self.muscle_view()
            cam.set_pose(lookat, distance, MUSCLE_VIEW_AZIMUTH, MUSCLE_VIEW_ELEVATION)
            return cam.render(*args, **kwargs)
        return super().render(height, width, camera_id, *args, **kwargs)

    def copy(self, share_model: bool = False) -> "PluginPhysics":
        """An independent copy (own ``MjData``, the muscle state with it)."""
        new = super().copy(share_model=share_model)
        new._bind()
        new.label = getattr(self, "label", "")
        new._u[:] = self._u
        return new

    def reset(self, keyframe_id: int | None = None) -> None:
        """``mj_resetData`` (or the keyframe) and a forward pass with actuation disabled: the muscles are
        built at the first evaluation with actuation, at the pose the task then sets."""
        m, d = self.model.ptr, self.data.ptr
        if keyframe_id is None:
            mujoco.mj_resetData(m, d)
        else:
            mujoco.mj_resetDataKeyframe(m, d, keyframe_id)
        old = m.opt.disableflags
        m.opt.disableflags = old | _DSBL_ACTUATION
        try:
            mujoco.mj_forward(m, d)
        finally:
            m.opt.disableflags = old
        self._u[:] = 0.0


class PoseTask(MuscleTask):
    """Reach a target pose of the limited hinge / slide joints (module docstring).

    Args:
        random: seed or ``RandomState`` (the target, and the start where ``start="random"``).
        start: ``"default"`` (``qpos0`` clipped into the ranges) or ``"random"`` (uniform in the ranges).
        tolerance: RMS joint error (each joint's error / its range) at which ``pose`` is still 1.
        margin: beyond the tolerance, where ``pose`` has fallen to 0.1 (Gaussian).
    """

    REWARD_WEIGHTS = {"pose": 0.8, "effort": 0.2}

    def __init__(self, *, random=None, start: str = "default", tolerance: float = 0.02, margin: float = 0.2):
        super().__init__(random=random)
        if start not in ("default", "random"):
            raise ValueError(f"start = {start!r}: allowed 'default' or 'random'")
        if not (0.0 <= tolerance and margin > 0):
            raise ValueError(f"tolerance = {tolerance!r}, margin = {margin!r}: need tolerance >= 0, margin > 0")
        self._start = start
        self._tol = Tolerance((0.0, float(tolerance)), float(margin), "gaussian")
        self.target = np.zeros(0)

    def initial_activation(self, physics: PluginPhysics) -> None:
        return None  # the plugin's initial_activation (PluginPhysics.equilibrate_muscles)

    def initialize_pose(self, physics: PluginPhysics) -> None:
        lo, hi = physics.pose_ranges.T
        if lo.size == 0:
            raise ValueError(f"{physics.label}: no limited hinge or slide joint to draw a target pose from")
        self.target = lo + self.random.uniform(size=lo.shape) * (hi - lo)
        if self._start == "random":
            q = lo + self.random.uniform(size=lo.shape) * (hi - lo)
        else:
            q = np.clip(physics.model.ptr.qpos0[physics._qadr[physics._pose]], lo, hi)
        physics.set_pose(q)

    def task_observation_sizes(self, physics: PluginPhysics):
        nj = len(physics.joint_names)
        return (("joint_position", nj), ("joint_velocity", nj), ("target", len(physics.pose_joint_names)))

    def task_observation_values(self, physics: PluginPhysics) -> list[float]:
        if self.target.size != len(physics.pose_joint_names):  # before the first episode: the ranges' middles
            self.target = physics.pose_ranges.mean(axis=1)
        return [*physics.joint_positions().tolist(), *physics.joint_velocities().tolist(), *self.target.tolist()]

    def pose_error(self, physics: PluginPhysics) -> float:
        """RMS over the pose joints of (joint position - target) / joint range (dimensionless)."""
        lo, hi = physics.pose_ranges.T
        e = (physics.pose_positions() - self.target) / np.where(hi > lo, hi - lo, 1.0)
        return norm(e) / np.sqrt(e.size)

    def reward_terms(self, physics: PluginPhysics) -> dict[str, float]:
        """``pose`` (tolerance of :meth:`pose_error`) and ``effort``."""
        return {"pose": self._tol(self.pose_error(physics)), "effort": effort_term(physics)}


#: task name -> task class of :func:`load_model`
TASKS = {"pose": PoseTask}


def load_model(model: str | os.PathLike | mujoco.MjSpec, task: str = "pose", *, muscle: Any = None,
               muscle_overrides: Mapping[str, Mapping[str, Any]] | None = None,
               task_kwargs: Mapping[str, Any] | None = None,
               environment_kwargs: Mapping[str, Any] | None = None) -> control.Environment:
    """A ``dm_control.rl.control.Environment`` of ``task`` on any plugin-muscle model (module docstring).

    Args:
        model: MJCF path, ``myo_sim`` model name, or ``mujoco.MjSpec``.
        task: ``"pose"``.
        muscle: ``None`` (the model has plugin muscles) or a kind / ``{muscle: kind}`` to convert its
            MuJoCo muscles to (:func:`musclesim.sim.convert.convert`).
        muscle_overrides: convert's ``overrides`` (e.g. ``{"*": {"n_bins": 150}}``).
        task_kwargs: ``random`` (seed), ``time_limit`` (s, default 2), and :class:`PoseTask`'s options.
        environment_kwargs: ``control.Environment``'s (``control_timestep``, ``n_sub_steps``, ...);
            default control step: the multiple of the model's timestep nearest 20 ms.
    """
    if task not in TASKS:
        raise ValueError(f"unknown task {task!r} of load_model; tasks: {', '.join(TASKS)}")
    kwargs = dict(task_kwargs or {})
    time_limit = float(kwargs.pop("time_limit", TIME_LIMIT))
    physics = PluginPhysics.load(model, muscle=muscle, muscle_overrides=muscle_overrides)
    dt = physics.model.ptr.opt.timestep
    step = max(1, round(CONTROL_TIMESTEP / dt)) * dt
    env = make_environment(physics, TASKS[task](**kwargs), time_limit=time_limit, control_timestep=step,
                           environment_kwargs=environment_kwargs)
    env.task.observation_units = dict(UNITS)
    return env


def write_video(env: control.Environment, path: str | os.PathLike, *,
                policy: Callable[[Any], np.ndarray] | str = "random", duration: float | None = None,
                fps: float = 30.0, width: int = 480, height: int = 360, camera_id: int | str = "muscles",
                seed: int = 0, force: bool = False) -> Path:
    """Record one episode of ``env`` (``.mp4`` or ``.gif``) with the muscles coloured by activation.

    ``policy``: ``"random"`` (uniform excitations from ``seed``, held 0.2 s each), ``"zero"``, or a
    function of the ``TimeStep`` returning the action. ``duration`` (s): default the episode.
    ``camera_id``: default ``"muscles"`` (framing the muscles, :meth:`PluginPhysics.render`). Frames
    are taken at ``fps`` of simulated time. The file is written atomically; an existing one is refused
    unless ``force``."""
    from musclesim.render.video import check_output, write_frames

    out = check_output(path, force=force)
    rng = np.random.default_rng(seed)
    n = env.action_spec().shape[0]
    hold = max(1, round(0.2 / env.control_timestep()))
    state = {"u": np.zeros(n), "k": 0}

    def act(ts):
        if callable(policy):
            return np.asarray(policy(ts), dtype=float)
        if policy == "zero":
            return np.zeros(n)
        if state["k"] % hold == 0:
            state["u"] = rng.uniform(0.0, 1.0, n)
        state["k"] += 1
        return state["u"]

    if not callable(policy) and policy not in ("random", "zero"):
        raise ValueError(f"policy = {policy!r}: 'random', 'zero' or a function of the TimeStep")

    def frames():
        ts = env.reset()
        t_end = duration if duration is not None else float("inf")
        t0, next_frame = env.physics.time(), 0.0
        while True:
            t = env.physics.time() - t0
            if t + 1e-12 >= next_frame:
                yield env.physics.render(height=height, width=width, camera_id=camera_id)
                next_frame += 1.0 / fps
            if ts.last() or t >= t_end:
                return
            ts = env.step(act(ts))

    return write_frames(frames(), out, fps=fps, width=width, height=height)
