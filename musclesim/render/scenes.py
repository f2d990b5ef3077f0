"""Representative runs to render, and the targets a render command looks them up in.

This module's scenes are :data:`SCENES` (name -> builder ``(kind, quick) -> Scene``), with each
scene's model in :data:`SCENE_MODELS` (its cameras are checked before anything is simulated). The scenes of
this module simulate a short run of a shipped model with :mod:`musclesim.sim`; their numbers are
*illustrations*, stated on each clip, not the experiments' results:

========  ====================  ==================================================================
name      model                 what is shown
========  ====================  ==================================================================
exp3      arm_2dof_reach        an open-loop burst (flexors 0.5 / extensors 0.05 for 0.15 s, then
                                all 0.2): a movement of the reach arm, not the thesis's feedback
                                reach (Exp 3). Markers: the hand's start and end positions.
wrist     wrist_perturbator     ramp-and-hold extension of 0.15 rad at 1.30 rad/s from 0.1 s, wrist
                                flexor at activation 0.1 (≈ 100 N, ≈ 1.5 N·m at r = 0.015 m),
                                coloured by force over the run's range; shown at 1/10 speed.
========  ====================  ==================================================================

``exp2a`` and ``exp2b`` are the experiments' own set-up and verdict, so they are built in the
experiment's package (its ``scenes`` hook: :mod:`musclesim.experiments.exp2.scene`), and the
environments ``DOMAIN-TASK`` in :mod:`musclesim.envs`; both sit beside or above this layer, so nothing
is pushed in here: the caller hands a :class:`Targets` (this module's scenes plus those, made by
:func:`musclesim.experiments.registry.render_targets`) to the render command, which looks names up in it.

``quick=True`` shortens every run for tests.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Callable, Mapping, Sequence

from pathlib import Path

import numpy as np

from musclesim.io import UserError

from .video import Clip, clip_from_recording

__all__ = ["SCENES", "SCENE_MODELS", "Scene", "Targets", "targets", "build", "names", "record_episode",
           "episode_clip", "make_policy", "build_env",
           "build_model_env"]


@dataclass(frozen=True)
class Scene:
    """What a video shows: its clips, their layout (side by side or in sequence), the playback speed and the camera."""
    clips: list[Clip]
    layout: str = "side"
    speed: float = 1.0
    camera: str | None = None
    description: str = ""
    info: dict[str, Any] = field(default_factory=dict)  # numbers behind the scene (levels found, ...)


def _exp3(kind: str, quick: bool) -> Scene:
    from musclesim.sim import Simulation, rollout

    duration = 0.3 if quick else 1.0
    with Simulation.load("arm_2dof_reach", kind=kind, activation=0.2) as sim:
        names = sim.names
        flex = np.array(["flexor" in sim.muscles.muscles[i].tendon for i in range(len(names))])

        def u(t):
            return np.where(flex, 0.5, 0.05) if t < 0.15 else np.full(len(names), 0.2)

        rec = rollout(sim, duration, excitation=u)
    hand = rec.sites["hand"]
    markers = {"start": hand[0] + np.array([0, 0, 0.01]), "end": hand[-1] + np.array([0, 0, 0.01])}
    clip = clip_from_recording(rec, model="arm_2dof_reach", label=f"{kind}  open-loop burst (not the Exp 3 reach)",
                               markers=markers)
    return Scene(clips=[clip], layout="sequence", camera="top",
                 description="arm_2dof_reach: open-loop flexor burst then co-contraction; markers: hand start/end")


def _wrist(kind: str, quick: bool) -> Scene:
    from musclesim.sim import Simulation, rollout

    speed, amp, t_on = 1.30, 0.15, 0.1
    duration = 0.15 if quick else 0.4

    def ref_velocity(t):  # perturbator ctrl = reference velocity; extension stretches the flexor
        t = np.asarray(t)
        return np.where((t >= t_on) & (t < t_on + amp / speed), -speed, 0.0)

    with Simulation.load("wrist_perturbator", kind=kind, activation=0.1) as sim:
        rec = rollout(sim, duration, excitation=0.1, controls={"perturbator": ref_velocity})
    # the flexor holds ~100 N and the stretch adds tens of N: colour over the run's own range
    clip = clip_from_recording(rec, model="wrist_perturbator", colour_by="force", force_range="run",
                               label=f"{kind}  ramp 0.15 rad at 1.30 rad/s from 0.1 s")
    return Scene(clips=[clip], layout="sequence", speed=0.1, camera="oblique",
                 description="wrist_perturbator: ramp-and-hold extension, flexor coloured by force")


SCENES: dict[str, Callable[[str, bool], Scene]] = {"exp3": _exp3, "wrist": _wrist}

#: scene -> its shipped model (cameras are checked against it before anything is simulated)
SCENE_MODELS: dict[str, str] = {"exp3": "arm_2dof_reach", "wrist": "wrist_perturbator"}


@dataclass(frozen=True)
class Targets:
    """What a render command can render, looked up by name: ``scenes`` (name -> builder ``(kind,
    quick) -> Scene``) with their shipped ``models``, and the environments ``DOMAIN-TASK`` of
    ``environments`` (``(domain, task)`` pairs) made by ``load_env(domain, task, muscle=, task_kwargs=)``
    (``musclesim.envs.load``; none when it is not handed over), and the pose task of any MJCF model made
    by ``load_model(model, "pose", muscle=, task_kwargs=)`` (``musclesim.envs.load_model``)."""

    scenes: Mapping[str, Callable[[str, bool], Scene]]
    models: Mapping[str, Any]  # a shipped model name, or a function returning the scene's MjModel
    environments: tuple[tuple[str, str], ...] = ()
    load_env: Callable[..., Any] | None = None
    load_model: Callable[..., Any] | None = None  # musclesim.envs.load_model: the any-model pose task

    def names(self) -> list[str]:
        """The scene names, sorted."""
        return sorted(self.scenes)

    def env_names(self) -> list[str]:
        """``DOMAIN-TASK`` of every environment."""
        return [f"{d}-{t}" for d, t in self.environments]

    def build(self, name: str, *, kind: str = "huxley", quick: bool = False) -> Scene:
        """Simulate scene ``name`` with muscles of ``kind``; unknown names list the scenes."""
        from musclesim.muscles import KINDS

        if name not in self.scenes:
            raise UserError(f"no representative run to render for {name!r}; scenes: {', '.join(self.scenes)} "
                            f"(or DOMAIN-TASK of an environment, or a saved .npz recording)")
        if kind not in KINDS:
            raise UserError(f"--muscle {kind!r}: use one of {', '.join(KINDS)}")
        return self.scenes[name](kind, quick)

    def build_env(self, name: str, **kw: Any) -> Scene:
        """:func:`build_env` of environment ``name`` (``DOMAIN-TASK``) with this ``load_env``."""
        if self.load_env is None or name not in self.env_names():
            raise UserError(f"no environment {name!r} to render; environments: "
                            f"{', '.join(self.env_names()) or '(musclesim.envs not handed over)'}")
        return build_env(name, self.load_env, **kw)

    def build_model(self, model: str, **kw: Any) -> Scene:
        """:func:`build_model_env` of ``model`` (MJCF path or ``myo_sim`` name) with this ``load_model``."""
        if self.load_model is None:
            raise UserError("--model: musclesim.envs.load_model was not handed over to the render command")
        return build_model_env(model, self.load_model, **kw)


def targets(scenes: Mapping[str, tuple[Callable[[str, bool], Scene], Any]] | None = None,
            environments: Sequence[tuple[str, str]] = (), load_env: Callable[..., Any] | None = None,
            load_model: Callable[..., Any] | None = None) -> Targets:
    """:class:`Targets` of this module's scenes plus ``scenes`` (name -> ``(builder, model)``; a name
    here replaces this module's), and the environments (see :class:`Targets`)."""
    extra = dict(scenes or {})
    return Targets(scenes=MappingProxyType({**SCENES, **{k: b for k, (b, _) in extra.items()}}),
                   models=MappingProxyType({**SCENE_MODELS, **{k: m for k, (_, m) in extra.items()}}),
                   environments=tuple(environments), load_env=load_env, load_model=load_model)


def names() -> list[str]:
    """The names of this module's scenes."""
    return sorted(SCENES)


def build(name: str, *, kind: str = "huxley", quick: bool = False) -> Scene:
    """Simulate this module's scene ``name`` (:data:`SCENES`) with muscles of ``kind``."""
    return targets().build(name, kind=kind, quick=quick)


# ---- environments (musclesim.envs, dm_control) ------------------------------------------------
POLICIES = ("random", "zero", "CONSTANT (a number in [0, 1])", "MODULE:FUNCTION")


def _load_policy(ref: str):
    """``module:function`` -> the function, imported with the current folder on ``sys.path`` (as
    ``python -m`` does), so a policy file beside the user needs no installing."""
    import importlib
    import os
    import sys

    mod_name, _, fn_name = ref.partition(":")
    if not mod_name or not fn_name:
        raise UserError(f"--policy {ref!r}: give MODULE:FUNCTION (e.g. mypolicy:act)")
    cwd = os.getcwd()
    added = cwd not in sys.path
    if added:
        sys.path.insert(0, cwd)
    try:
        module = importlib.import_module(mod_name)
    except Exception as exc:  # ModuleNotFoundError, or an error inside the user's module
        raise UserError(f"--policy {ref!r}: cannot import module {mod_name!r} "
                        f"({type(exc).__name__}: {exc})") from None
    finally:
        if added:
            sys.path.remove(cwd)
    fn = getattr(module, fn_name, None)
    if not callable(fn):
        raise UserError(f"--policy {ref!r}: module {mod_name!r} has no function {fn_name!r}")
    return fn


def make_policy(policy: Any, spec, seed: int = 0) -> Callable[[Any], np.ndarray]:
    """A policy ``f(time_step) -> action`` (dm_control's viewer convention) from ``policy``: a
    callable (used as it is), ``"random"`` (uniform in the action bounds, seeded), ``"zero"``, a
    constant excitation in [0, 1] (a number or its string) or ``"module:function"``."""
    if callable(policy):
        return policy
    if isinstance(policy, str) and ":" in policy:
        return _load_policy(policy)
    if policy == "random":
        rng = np.random.default_rng(seed)
        return lambda ts: rng.uniform(spec.minimum, spec.maximum, size=spec.shape)
    if policy == "zero":
        return lambda ts: np.zeros(spec.shape)
    try:
        c = float(policy)
    except (TypeError, ValueError):
        c = float("nan")
    if not 0.0 <= c <= 1.0:
        raise UserError(f"--policy {policy!r}: use random, zero, a constant excitation in [0, 1] or "
                        f"MODULE:FUNCTION (a function of the time step returning the action)")
    return lambda ts: np.full(spec.shape, c)


def episode_clip(env, policy: Any = "random", *, seed: int = 0, duration: float | None = None,
                 label: str = "") -> Clip:
    """Reset ``env`` (a ``musclesim.envs`` environment) and run ``policy`` (see :func:`make_policy`)
    until the episode ends or ``duration`` s have passed; one frame per control step (pose,
    activations, and the reach target when the task has one)."""
    spec = env.action_spec()
    act = make_policy(policy, spec, seed)
    ts = env.reset()
    physics = env.physics
    t, qpos, acts = [physics.data.time], [physics.data.qpos.copy()], [physics.muscle_activations().copy()]
    t_end = physics.data.time + (duration if duration is not None else float("inf"))
    name = policy if isinstance(policy, str) else getattr(policy, "__name__", "policy")
    user = isinstance(policy, str) and ":" in policy  # --policy MODULE:FUNCTION: the user's code
    step = 0
    while not ts.last() and physics.data.time < t_end - 1e-9:
        action = _call_policy(act, ts, spec, policy, step) if user else act(ts)
        step += 1
        try:
            ts = env.step(action)
        except ValueError as exc:  # the action's shape or values (MusclePhysics.set_excitation says which)
            raise UserError(f"policy {name!r}: {exc}") from None
        t.append(physics.data.time)
        qpos.append(physics.data.qpos.copy())
        acts.append(physics.muscle_activations().copy())
    tendons = tuple(physics.muscle_tendons)  # fixed (bundled arms) or spatial (any model) tendons
    model = getattr(physics.model, "ptr", physics.model)  # dm_control's wrapper -> mujoco.MjModel
    return Clip(model=model, t=np.array(t), qpos=np.array(qpos), values=np.array(acts), tendons=tendons,
                label=label or f"policy {name}", legend="activation")


def _call_policy(act: Callable[[Any], Any], ts: Any, spec: Any, ref: str, step: int) -> np.ndarray:
    """The action of a ``--policy MODULE:FUNCTION`` for time step ``ts``: anything it raises, or an
    action that is not ``spec.shape`` numbers, is one line naming the policy and the step (the
    first observation checks its signature: ``os:system`` takes no time step)."""
    try:
        action = act(ts)
    except Exception as exc:
        first = str(exc).strip().splitlines()[0][:200] if str(exc).strip() else ""
        raise UserError(f"--policy {ref}: calling it on {'the first time step' if step == 0 else f'step {step}'} "
                        f"raised {type(exc).__name__}: {first} (a policy is a function f(time_step) -> action "
                        f"of {spec.shape[0]} excitations in [0, 1])") from None
    try:
        a = np.asarray(action, dtype=float)
    except (TypeError, ValueError):
        a = None
    if a is None or a.shape != tuple(spec.shape):
        got = type(action).__name__ if a is None else f"shape {a.shape}"
        raise UserError(f"--policy {ref}: returned {got} at step {step}; expected an action of shape "
                        f"{tuple(spec.shape)} (one excitation in [0, 1] per muscle)")
    return a


def build_env(name: str, load_env: Callable[..., Any], *, kind: str = "huxley", policy: Any = "random", seed: int = 0,
              duration: float | None = None, quick: bool = False) -> Scene:
    """One episode of environment ``DOMAIN-TASK`` (made by ``load_env``, ``musclesim.envs.load``) under
    ``policy`` (:func:`make_policy`); the task's seed is ``seed``. Default duration: the episode, at
    most 3 s (0.2 s with ``quick``)."""
    domain, _, task = name.partition("-")
    try:
        env = load_env(domain, task, muscle=kind, task_kwargs={"random": seed})
    except ValueError as exc:
        raise UserError(str(exc)) from None
    make_policy(policy, env.action_spec(), seed)  # a bad policy fails before anything runs
    span = duration if duration is not None else (0.2 if quick else 3.0)
    shown = policy if isinstance(policy, str) else getattr(policy, "__name__", "policy")
    clip = episode_clip(env, policy, seed=seed, duration=span,
                        label=f"{domain}/{task}  {kind}  policy {shown}  seed {seed}")
    return Scene(clips=[clip], layout="sequence", camera=None,
                 description=f"environment {domain}/{task}, policy {shown}")


#: default length (s) of a ``render --model`` episode (``quick``: the shorter)
MODEL_SECONDS, MODEL_SECONDS_QUICK = 2.0, 0.2


def build_model_env(model: str, load_model: Callable[..., Any], *, kind: str = "huxley", policy: Any = "random",
                    seed: int = 0, duration: float | None = None, quick: bool = False,
                    camera: str | int | None = None) -> Scene:
    """One episode of the pose task on any MJCF model (``load_model``: ``musclesim.envs.load_model``;
    ``model``: an MJCF path or a ``myo_sim`` name such as ``myoelbow``) with its MuJoCo muscles converted
    to ``kind``, under ``policy`` (:func:`make_policy`: ``"random"`` draws every muscle's excitation
    uniformly in [0, 1] at each control step, from ``seed``), the target drawn from ``seed``.
    ``duration`` (s): default 2 (0.2 with ``quick``); the episode's time limit is set to it. ``camera``
    is checked on the compiled model before anything is simulated (default ``None``: ``"muscles"``, a view
    framing the muscles, :data:`musclesim.render.paths.MUSCLE_VIEW`). The muscles are MuJoCo's spatial
    tendons, coloured by activation."""
    span = duration if duration is not None else (MODEL_SECONDS_QUICK if quick else MODEL_SECONDS)
    try:
        env = load_model(model, "pose", muscle=kind, task_kwargs={"random": seed, "time_limit": span})
    except ValueError as exc:  # convert's or the task's refusal, naming the model
        raise UserError(str(exc)) from None
    from .paths import MUSCLE_VIEW
    from .renderer import camera_id

    camera = MUSCLE_VIEW if camera is None else camera
    camera_id(env.physics.model.ptr, camera)
    make_policy(policy, env.action_spec(), seed)  # a bad policy fails before anything runs
    shown = policy if isinstance(policy, str) else getattr(policy, "__name__", "policy")
    name = Path(str(model)).stem
    clip = episode_clip(env, policy, seed=seed, duration=span,
                        label=f"{name} pose  {kind}  policy {shown}  seed {seed}")
    return Scene(clips=[clip], layout="sequence", camera=camera,
                 description=f"{name}: pose task, MuJoCo muscles converted to {kind}, policy {shown}")


def record_episode(env, path, policy: Any = "random", *, seed: int = 0, duration: float | None = None,
                   fps: float | None = None, width: int = 640, height: int = 480, camera: str | int | None = None,
                   label: str = "", force: bool = False, progress: bool = False):
    """Record one episode of a trained policy as a video with the muscles drawn.

    ``env``: a ``musclesim.envs.load(...)`` environment; ``policy``: ``f(time_step) -> action`` (or
    one of :func:`make_policy`'s names); ``path``: ``.mp4`` or ``.gif`` (existing: ``force=True``).
    ``fps`` defaults to one frame per control step. Returns the :class:`~.video.VideoResult`.

    Example::

        from musclesim import envs
        from musclesim.render.scenes import record_episode
        env = envs.load("arm2dof", "reach", muscle="hill_expanded", task_kwargs={"random": 0})
        record_episode(env, "reach.mp4", policy=lambda ts: agent.act(ts.observation))
    """
    from .video import check_output, write_clips

    check_output(path, force=force)
    clip = episode_clip(env, policy, seed=seed, duration=duration, label=label)
    rate = fps if fps is not None else min(60.0, 1.0 / env.control_timestep())
    return write_clips([clip], path, layout="sequence", fps=rate, width=width, height=height, camera=camera,
                       force=force, progress=progress)
