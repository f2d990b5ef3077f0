"""A Gymnasium ``VectorEnv`` over :class:`musclesim.envs.vector.VectorEnv` (``pip install "musclesim[gym]"``)::

    import gymnasium as gym
    import musclesim.envs.gym  # registers the ids, with this class as their vector entry point
    venv = gym.make_vec("musclesim/Arm2dofReach-v0", num_envs=8, vectorization_mode="vector_entry_point",
                        muscle="hill_expanded", threads=2)
    obs, info = venv.reset(seed=0)          # environment i seeded 0 + i
    obs, reward, terminated, truncated, info = venv.step(venv.action_space.sample())

or directly ``MuscleGymVectorEnv("arm2dof", "reach", 8, muscle=...)``. It gives what
``gymnasium.vector.SyncVectorEnv`` over n :class:`musclesim.envs.gym.MuscleGymEnv` gives --
observations, rewards, ``terminated``/``truncated``, infos, bit for bit (``tests/test_envs_vector.py``)
-- with the environments stepped on threads:

* ``metadata["autoreset_mode"]`` is ``AutoresetMode.NEXT_STEP``: the step after an environment's
  episode ended resets it (its action ignored; reward 0, not terminated, not truncated, its info
  empty) -- Gymnasium's default mode.
* ``single_action_space`` / ``single_observation_space`` are :class:`~musclesim.envs.gym.MuscleGymEnv`'s;
  ``action_space`` is ``Box(0, 1, (n, n_muscles))``, ``observation_space`` a ``Dict`` of
  ``(n, ...)`` boxes.
* ``reset(seed=s)``: environment i's task stream is reseeded with ``s + i`` (a list: one seed
  each); ``reset()`` continues the streams. ``info["reward_terms"]`` holds each term as an
  ``(n,)`` array with its ``_reward_terms`` mask, Gymnasium's info layout.
* ``render()`` (``render_mode="rgb_array"``) returns one frame per environment.
"""

from __future__ import annotations

from typing import Any, Mapping

import gymnasium
import numpy as np
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from .gym import MuscleGymEnv, _space
from .vector import VectorEnv, seeds_for
from .suite import load

__all__ = ["MuscleGymVectorEnv"]


class MuscleGymVectorEnv(gymnasium.vector.VectorEnv):
    """``num_envs`` musclesim environments of ``domain`` / ``task`` as one Gymnasium ``VectorEnv``."""

    def __init__(self, domain: str, task: str, num_envs: int, *, muscle: Any = "huxley",
                 muscle_overrides: Mapping[str, Mapping[str, Any]] | None = None,
                 task_kwargs: Mapping[str, Any] | None = None,
                 environment_kwargs: Mapping[str, Any] | None = None, threads: int | None = None,
                 render_mode: str | None = None, render_width: int = 320, render_height: int = 240,
                 camera_id: int | str = -1):
        if not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs = {num_envs!r}: must be an integer >= 1")
        if render_mode is not None and render_mode != "rgb_array":
            raise ValueError(f"render_mode {render_mode!r}: musclesim environments render 'rgb_array' (or None)")
        made = []
        try:
            for _ in range(int(num_envs)):
                made.append(load(domain, task, muscle=muscle, muscle_overrides=muscle_overrides,
                                 task_kwargs=task_kwargs, environment_kwargs=environment_kwargs))
            self.vector = VectorEnv(made, threads=threads)
        except BaseException:
            for e in made:
                e.close()
            raise
        self.domain, self.task_name = domain, task
        self.num_envs = int(num_envs)
        first = self.vector.envs[0]
        self.render_mode = render_mode
        self.render_size = (int(render_height), int(render_width))
        self.camera_id = camera_id
        self.metadata = {**MuscleGymEnv.metadata, "render_fps": round(1.0 / first.control_timestep()),
                         "autoreset_mode": AutoresetMode.NEXT_STEP}
        self.single_action_space = _space(first.action_spec())
        self.single_observation_space = gymnasium.spaces.Dict(
            {k: _space(v) for k, v in first.observation_spec().items()})
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)

    @property
    def envs(self):
        """The dm_control environments."""
        return self.vector.envs

    def reset(self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed if isinstance(seed, (int, np.integer)) else None)  # the vector's own RNG
        for env, s in zip(self.vector.envs, seeds_for(seed, self.num_envs)):
            if s is not None:
                env.task._random = np.random.RandomState(s)  # as MuscleGymEnv.reset(seed=s)
        ts = self.vector.reset()
        return ts.observation, {}

    def step(self, actions):
        ts = self.vector.step(actions)
        first = ts.first()
        last = ts.last()
        terminated = last & (ts.discount == 0.0)
        truncated = last & ~terminated
        reward = np.where(first, 0.0, ts.reward)
        infos: dict[str, Any] = {}
        for i, env in enumerate(self.vector.envs):
            if not first[i]:
                infos = self._add_info(infos, {"reward_terms": dict(env.task.last_reward_terms)}, i)
        return ts.observation, reward, terminated, truncated, infos

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        h, w = self.render_size
        return tuple(e.physics.render(height=h, width=w, camera_id=self.camera_id) for e in self.vector.envs)

    def close_extras(self, **kwargs: Any) -> None:
        vec = getattr(self, "vector", None)
        if vec is not None:
            vec.close()
            self.vector = None
