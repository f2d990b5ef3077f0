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
from gymnasium import spaces

from .any_model import load_model
from .gym import MuscleGymEnv, _space

__all__ = ["ModelGymEnv"]


class ModelGymEnv(MuscleGymEnv):
    """A Gymnasium env of ``load_model(model, task, muscle=..., ...)`` (arguments as there)."""

    def __init__(self, model: str | os.PathLike | mujoco.MjSpec, task: str = "pose", *, muscle: Any = "huxley",
                 muscle_overrides: Mapping[str, Mapping[str, Any]] | None = None,
                 task_kwargs: Mapping[str, Any] | None = None,
                 environment_kwargs: Mapping[str, Any] | None = None, render_mode: str | None = None,
                 render_width: int = 320, render_height: int = 240, camera_id: int | str = -1):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode {render_mode!r}: musclesim environments render 'rgb_array' (or None)")
        self.env = load_model(model, task, muscle=muscle, muscle_overrides=muscle_overrides,
                              task_kwargs=task_kwargs, environment_kwargs=environment_kwargs)
        self.domain, self.task_name = str(model) if not isinstance(model, mujoco.MjSpec) else "MjSpec", task
        self.render_mode = render_mode
        self.render_size = (int(render_height), int(render_width))
        self.camera_id = camera_id
        self.metadata = {**self.metadata, "render_fps": round(1.0 / self.env.control_timestep())}
        self.action_space = _space(self.env.action_spec())
        self.observation_space = spaces.Dict({k: _space(v) for k, v in self.env.observation_spec().items()})
