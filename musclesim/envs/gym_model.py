"""Gymnasium view of :func:`musclesim.envs.load_model` (any plugin-muscle model): :class:`ModelGymEnv`.

    env = ModelGymEnv("path/to/model.xml", muscle=None)              # a model with plugin muscles
    env = gymnasium.make("musclesim/MyoElbowPose-v0", muscle="hill_expanded")   # with myo-sim installed

The registered ids (:data:`musclesim.envs.gym.MODEL_IDS`; :mod:`musclesim.envs.gym` registers each one
whose package is installed) are MyoSuite models with their MuJoCo muscles converted to ``muscle``
(default ``"huxley"``). Spaces, seeding, ``info["reward_terms"]`` and ``render_mode="rgb_array"``
are those of :class:`musclesim.envs.gym.MuscleGymEnv`; ``terminated`` is always False (the pose
task ends by its time limit: ``truncated``).
"""

from __future__ import annotations

import os
from typing import Any, Mapping

import mujoco

from .any_model import load_model
from .gym import MuscleGymEnv

__all__ = ["ModelGymEnv"]


class ModelGymEnv(MuscleGymEnv):
    """A Gymnasium env of ``load_model(model, task, muscle=..., ...)`` (arguments as there)."""

    def __init__(self, model: str | os.PathLike | mujoco.MjSpec, task: str = "pose", *, muscle: Any = "huxley",
                 muscle_overrides: Mapping[str, Mapping[str, Any]] | None = None,
                 task_kwargs: Mapping[str, Any] | None = None,
                 environment_kwargs: Mapping[str, Any] | None = None, render_mode: str | None = None,
                 render_width: int = 320, render_height: int = 240, camera_id: int | str = -1):
        self._attach(lambda: load_model(model, task, muscle=muscle, muscle_overrides=muscle_overrides,
                                        task_kwargs=task_kwargs, environment_kwargs=environment_kwargs),
                     str(model) if not isinstance(model, mujoco.MjSpec) else "MjSpec", task,
                     render_mode, render_width, render_height, camera_id)
