"""dm_control reinforcement-learning environments driven by musclesim muscles.

Layout as dm_control's suite: one module per domain (:mod:`.arm1dof`, :mod:`.arm2dof`,
:mod:`.wrist`), each with a ``Physics`` subclass with named accessors, ``Task`` subclasses and a
tagged registry ``SUITE``; shared pieces in :mod:`.base` (the ``Physics``), :mod:`.task` (the ``Task``
base), :mod:`.rewards` and :mod:`.arms`. Each module's docstring
is its documentation: a table of every action and observation with its MJCF name and unit.

    from musclesim import envs
    env = envs.load("arm2dof", "reach", muscle="hill_expanded", task_kwargs={"random": 0})
    ts = env.reset()
    ts = env.step(np.full(env.action_spec().shape, 0.1))   # excitation per muscle, [0, 1]

``muscle`` picks the model of every muscle (``"huxley"``, ``"hill_expanded"``, ``"hill_simple"``)
or, as ``{muscle name: kind}``, per muscle. The returned object is a plain
``dm_control.rl.control.Environment``; ``env.physics.render()`` draws the muscles too.

Gymnasium (``pip install "musclesim[gym]"``): importing the Gymnasium adapter :mod:`.gym` registers
the ids ``musclesim/<Domain><Task>-v0`` (importing this package does not), e.g.
``import musclesim.envs.gym`` then
``gymnasium.make("musclesim/Arm2dofReach-v0", muscle="hill_expanded", render_mode="rgb_array")``, or in
one call ``gymnasium.make("musclesim.envs.gym:musclesim/Arm2dofReach-v0", ...)`` (Gymnasium imports the
module before the ``:``); ``shimmy.DmControlCompatibilityV0(env)`` works as well.

Any MuJoCo model with musclesim plugin muscles, or MuJoCo muscles to convert (:mod:`.any_model`):
``envs.load_model("myoelbow", "pose", muscle="huxley")`` (an MJCF path, a ``myo_sim`` model name or an
``MjSpec``); Gymnasium id ``musclesim/MyoElbowPose-v0`` when ``myo-sim`` is installed.

Many environments at once (:mod:`.vector`, docs/batch.md): ``envs.load_vector("arm2dof", "reach",
8, seeds=0)`` steps 8 environments across a thread pool (next-step autoreset);
``gymnasium.make_vec("musclesim/Arm2dofReach-v0", num_envs=8, vectorization_mode="vector_entry_point")``
gives the same as a Gymnasium ``VectorEnv`` (:mod:`.gym_vector`).
"""

from __future__ import annotations

from musclesim.render import gl as _gl

# headless: EGL for dm_control (no GLFW "DISPLAY missing" warning) while it and mujoco pick their
# backend at their first import; MUJOCO_GL is not left set (render.gl.dm_control_backend)
with _gl.dm_control_backend():
    from .suite import (ALL_TASKS, BENCHMARKING, DOMAINS, KINDS, TASKS_BY_DOMAIN, MuscleKind,
                        MusclePhysics, MuscleTask, load)
    from .vector import VectorEnv, VectorTimeStep, load_vector
    from .any_model import PluginPhysics, PoseTask, load_model

__all__ = ["load", "load_vector", "VectorEnv", "VectorTimeStep", "ALL_TASKS", "BENCHMARKING", "TASKS_BY_DOMAIN",
           "DOMAINS", "MusclePhysics", "MuscleTask", "KINDS", "load_model", "PluginPhysics", "PoseTask"]
