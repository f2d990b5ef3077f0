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

__all__ = ["SCENES", "SCENE_MODELS", "Scene", "build", "names", "register", "env_names", "build_env"]


@dataclass(frozen=True)
class Scene:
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
POLICIES = ("random", "zero", "CONSTANT (a number in [0, 1])")


def _policy(policy: str, seed: int):
    if policy == "random":
        rng = np.random.default_rng(seed)
        return lambda spec: rng.uniform(spec.minimum, spec.maximum, size=spec.shape)
    if policy == "zero":
        return lambda spec: np.zeros(spec.shape)
    try:
        c = float(policy)
    except ValueError:
        c = float("nan")
    if not 0.0 <= c <= 1.0:
        raise UserError(f"--policy {policy!r}: use random, zero or a constant excitation in [0, 1]")
    return lambda spec: np.full(spec.shape, c)


def env_names() -> list[str]:
    """``DOMAIN-TASK`` of every environment, or [] when :mod:`musclesim.envs` is not installed."""
    try:
        from musclesim import envs
    except ImportError:
        return []
    return [f"{d}-{t}" for d, t in envs.ALL_TASKS]


def build_env(name: str, *, kind: str = "huxley", policy: str = "random", seed: int = 0,
              duration: float | None = None, quick: bool = False) -> Scene:
    """One episode of environment ``DOMAIN-TASK`` under ``policy``, one frame per control step
    recorded (pose, activations); the task's seed is ``seed``. Default duration: the episode, at
    most 3 s (0.2 s with ``quick``); the episode's end stops it earlier."""
    from musclesim import envs

    domain, _, task = name.partition("-")
    act = _policy(policy, seed)
    try:
        env = envs.load(domain, task, muscle=kind, task_kwargs={"random": seed})
    except ValueError as exc:
        raise UserError(str(exc)) from None
    spec = env.action_spec()
    ts = env.reset()
    physics = env.physics
    sim = physics.simulation
    limit = 0.2 if quick else 3.0
    span = duration if duration is not None else limit
    t, qpos, acts = [physics.data.time], [physics.data.qpos.copy()], [physics.muscle_activations().copy()]
    t_end = physics.data.time + span
    while not ts.last() and physics.data.time < t_end - 1e-9:
        ts = env.step(act(spec))
        t.append(physics.data.time)
        qpos.append(physics.data.qpos.copy())
        acts.append(physics.muscle_activations().copy())
    tendons = tuple(b.tendon for b in sim.muscles.muscles)
    model = getattr(physics.model, "ptr", physics.model)  # dm_control's wrapper -> mujoco.MjModel
    clip = Clip(model=model, t=np.array(t), qpos=np.array(qpos), values=np.array(acts), tendons=tendons,
                label=f"{domain}/{task}  {kind}  policy {policy}  seed {seed}", legend="activation")
    return Scene(clips=[clip], layout="sequence", camera=None,
                 description=f"environment {domain}/{task}, policy {policy}")
