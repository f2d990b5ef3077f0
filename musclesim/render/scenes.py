"""Representative runs to render, and the registry of scenes.

One explicit registry, :data:`SCENES` (name -> builder ``(kind, quick) -> Scene``), with each scene's
model in :data:`SCENE_MODELS` (its cameras are checked before anything is simulated). The scenes of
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
experiments layer (:mod:`musclesim.experiments.scenes`), which adds them here with :func:`register`
when it is imported (``musclesim.cli`` imports it before rendering).

``quick=True`` shortens every run for tests.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from musclesim.io import UserError

from .video import Clip, clip_from_recording

__all__ = ["SCENES", "SCENE_MODELS", "Scene", "build", "names", "register", "record_episode", "env_names",
           "build_env", "use_environments"]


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


def register(name: str, builder: Callable[[str, bool], Scene], model: str) -> None:
    """Add (or replace) scene ``name``: ``builder(kind, quick)`` returns its :class:`Scene`;
    ``model`` is the shipped model it renders."""
    SCENES[name] = builder
    SCENE_MODELS[name] = model


def names() -> list[str]:
    """The names of the registered scenes."""
    return sorted(SCENES)


def build(name: str, *, kind: str = "huxley", quick: bool = False) -> Scene:
    """Simulate scene ``name`` with muscles of ``kind``; unknown names list the scenes."""
    from musclesim.muscles import KINDS

    if name not in SCENES:
        raise UserError(f"no representative run to render for {name!r}; scenes: {', '.join(SCENES)} "
                        f"(or DOMAIN-TASK of an environment, or a saved .npz recording)")
    if kind not in KINDS:
        raise UserError(f"--muscle {kind!r}: use one of {', '.join(KINDS)}")
    return SCENES[name](kind, quick)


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


#: ``(ALL_TASKS, load)`` of :mod:`musclesim.envs`, handed over by the command layer through
#: :func:`use_environments` (render sits below envs in the layers: envs draws with render's drawer)
_ENVIRONMENTS: tuple[tuple[tuple[str, str], ...], Callable[..., Any]] | None = None


def use_environments(all_tasks, load: Callable[..., Any]) -> None:
    """Make the environments ``(domain, task)`` of ``all_tasks``, made by ``load(domain, task, ...)``,
    render targets ``DOMAIN-TASK`` (``musclesim render`` calls this with :mod:`musclesim.envs`)."""
    global _ENVIRONMENTS
    _ENVIRONMENTS = (tuple(all_tasks), load)


def env_names() -> list[str]:
    """``DOMAIN-TASK`` of every environment handed over by :func:`use_environments` ([] before)."""
    return [] if _ENVIRONMENTS is None else [f"{d}-{t}" for d, t in _ENVIRONMENTS[0]]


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
    tendons = tuple(b.tendon for b in physics.simulation.muscles.muscles)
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


def build_env(name: str, *, kind: str = "huxley", policy: Any = "random", seed: int = 0,
              duration: float | None = None, quick: bool = False) -> Scene:
    """One episode of environment ``DOMAIN-TASK`` under ``policy`` (:func:`make_policy`); the task's
    seed is ``seed``. Default duration: the episode, at most 3 s (0.2 s with ``quick``)."""
    if _ENVIRONMENTS is None:
        raise UserError(f"{name}: environment targets need musclesim.envs handed over first "
                        f"(render.scenes.use_environments(envs.ALL_TASKS, envs.load))")
    domain, _, task = name.partition("-")
    try:
        env = _ENVIRONMENTS[1](domain, task, muscle=kind, task_kwargs={"random": seed})
    except ValueError as exc:
        raise UserError(str(exc)) from None
    make_policy(policy, env.action_spec(), seed)  # a bad policy fails before anything runs
    span = duration if duration is not None else (0.2 if quick else 3.0)
    shown = policy if isinstance(policy, str) else getattr(policy, "__name__", "policy")
    clip = episode_clip(env, policy, seed=seed, duration=span,
                        label=f"{domain}/{task}  {kind}  policy {shown}  seed {seed}")
    return Scene(clips=[clip], layout="sequence", camera=None,
                 description=f"environment {domain}/{task}, policy {shown}")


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
