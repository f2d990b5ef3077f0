"""Representative runs to render, simulated directly with :mod:`musclesim.sim`.

One explicit registry, :data:`SCENES` (name -> builder). Each builder simulates a short run of a
shipped model and returns :class:`~musclesim.render.video.Clip` s plus how to lay them out. They do
not use the experiment protocols (Exp 2/3 and the wrist protocols are separate work), so their
numbers are *illustrations*, stated on each clip, not the experiments' results:

========  ====================  ==================================================================
name      model                 what is shown
========  ====================  ==================================================================
exp2a     arm_1dof_ball         both muscles at one constant co-contraction u, started in
                                isometric equilibrium, velocity kick 0.005·π rad/s at 0.25 s
                                (seed-notes reading). Left: the least u that holds, found here by a
                                7-step bisection on [0, 1] with the criterion "|α − π/2| < 0.05 rad
                                for both segments for the whole run"; right: 0.8·u, which falls.
exp2b     arm_2dof_ball         the same for all six muscles, kick on the elbow (the joint that
                                carries the ball).
exp3      arm_2dof_reach        an open-loop burst (flexors 0.5 / extensors 0.05 for 0.15 s, then
                                all 0.2): a movement of the reach arm, not the thesis's feedback
                                reach (Exp 3). Markers: the hand's start and end positions.
wrist     wrist_perturbator     ramp-and-hold extension of 0.15 rad at 1.30 rad/s from 0.1 s, wrist
                                flexor at activation 0.1 (≈ 100 N, ≈ 1.5 N·m at r = 0.015 m);
                                shown at 1/10 speed.
========  ====================  ==================================================================

``quick=True`` shortens every run (and skips the bisection) for tests.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from musclesim.io import UserError

from .video import Clip, clip_from_recording

__all__ = ["SCENES", "Scene", "build", "names", "threshold"]

HOLD_TOL = 0.05  # rad: |alpha - pi/2| bound of the "holds" criterion used to pick exp2 levels
KICK = 0.005 * math.pi  # rad/s


@dataclass(frozen=True)
class Scene:
    clips: list[Clip]
    layout: str = "side"
    speed: float = 1.0
    camera: str | None = None
    description: str = ""


def _holds(sim, joint: str, u: float, duration: float) -> tuple[bool, object]:
    from musclesim.sim import Event, rollout

    sim.reset(activation=u)
    rec = rollout(sim, duration, excitation=u, events=[Event(0.25, dqvel={joint: KICK})])
    # absolute segment angles (docs/coupling.md: qpos(elbow) is relative); the ball joint is free
    alpha = rec.qpos[:, :1]
    if "elbow" in rec.joint_names:
        alpha = np.column_stack([rec.joint("shoulder")[0], rec.joint("shoulder")[0] + rec.joint("elbow")[0]])
    ok = bool(np.all(np.isfinite(alpha)) and np.max(np.abs(alpha - math.pi / 2)) < HOLD_TOL)
    return ok, rec


def threshold(sim, joint: str, *, duration: float, iters: int = 7) -> float:
    """Least constant co-contraction in [0, 1] that holds the ball (criterion above), by bisection."""
    lo, hi = 0.0, 1.0
    if not _holds(sim, joint, hi, duration)[0]:
        raise UserError("the arm does not hold the ball even at excitation 1")
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if _holds(sim, joint, mid, duration)[0] else (mid, hi)
    return hi


def _exp2(model: str, joint: str, kind: str, quick: bool) -> Scene:
    from musclesim.sim import Simulation

    duration = 0.5 if quick else 2.0
    clips = []
    with Simulation.load(model, kind=kind) as sim:
        if quick:
            levels = [(0.6, ""), (0.05, "")]
        else:
            u = threshold(sim, joint, duration=duration)
            levels = [(u, "least u that holds (bisection)"), (0.8 * u, "0.8 x that u")]
        tendons = tuple(b.tendon for b in sim.muscles.muscles)
        for u, why in levels:
            ok, rec = _holds(sim, joint, u, duration)
            label = f"{kind}  u = {u:.3f}  {'holds' if ok else 'falls'}" + (f"  ({why})" if why else "")
            clips.append(clip_from_recording(rec, model=model, tendons=tendons, label=label))
    return Scene(clips=clips, layout="side", camera="side",
                 description=f"{model}: co-contraction that holds vs one that falls, kick {KICK:.4f} rad/s at 0.25 s")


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
    clip = clip_from_recording(rec, model="wrist_perturbator", colour_by="force",
                               label=f"{kind}  ramp 0.15 rad at 1.30 rad/s from 0.1 s")
    return Scene(clips=[clip], layout="sequence", speed=0.1, camera="oblique",
                 description="wrist_perturbator: ramp-and-hold extension, flexor coloured by force")


SCENES: dict[str, Callable[[str, bool], Scene]] = {
    "exp2a": lambda kind, quick: _exp2("arm_1dof_ball", "shoulder", kind, quick),
    "exp2b": lambda kind, quick: _exp2("arm_2dof_ball", "elbow", kind, quick),
    "exp3": _exp3,
    "wrist": _wrist,
}


#: scene -> its shipped model (cameras are checked against it before anything is simulated)
SCENE_MODELS: dict[str, str] = {"exp2a": "arm_1dof_ball", "exp2b": "arm_2dof_ball", "exp3": "arm_2dof_reach",
                                "wrist": "wrist_perturbator"}


def names() -> list[str]:
    return list(SCENES)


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
