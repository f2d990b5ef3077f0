"""Gymnasium ids for every musclesim environment (``pip install "musclesim[gym]"``).

Importing this module (the Gymnasium adapter; not :mod:`musclesim.envs` itself) registers one id per
:data:`musclesim.envs.ALL_TASKS` pair, named ``musclesim/<Domain><Task>-v0`` (:func:`gym_id`:
``arm2dof`` / ``reach_fh`` -> ``musclesim/Arm2dofReachFh-v0``), the way Gymnasium 1.x packages do
(Gymnasium 1.x has no plugin entry points any more); :func:`register_all` does it explicitly and
again is a no-op. It also registers :data:`MODEL_IDS` (tasks on other packages' models, such as
``musclesim/MyoElbowPose-v0`` on MyoSuite's myoElbow, :mod:`.gym_model`) where that package is installed.

    import gymnasium as gym
    import musclesim.envs.gym       # registers the ids (gym.register_envs(musclesim.envs.gym) reads the same)
    env = gym.make("musclesim/Arm2dofReach-v0", muscle="hill_expanded", render_mode="rgb_array")
    obs, info = env.reset(seed=0)
    frame = env.render()            # (240, 320, 3) uint8, muscles drawn

Without importing musclesim first: ``gym.make("musclesim.envs.gym:musclesim/Arm2dofReach-v0")``
(Gymnasium imports the module before the ``:``).

:class:`MuscleGymEnv` is a plain ``gymnasium.Env`` around the dm_control environment:

* ``action_space``: ``Box(0, 1, (n_muscles,), float64)``, one excitation per muscle (clipped like
  the dm_control action); ``observation_space``: a ``Dict`` of ``Box`` es, one per observation key
  of the task (float64; :mod:`musclesim.envs` documents each key).
* ``reset(seed=s)`` reseeds the task's ``RandomState`` with ``s``, so the same seed gives the same
  episode (initial pose, target, kicks); ``reset()`` continues the current stream.
* ``step``: ``terminated`` when the dm_control episode ends with discount 0 (the ball fell),
  ``truncated`` when it ends by its time limit; ``info["reward_terms"]`` holds the weighted terms
  whose sum is the reward.
* ``gymnasium.make_vec(id, num_envs=n)`` makes a :class:`musclesim.envs.gym_vector.MuscleGymVectorEnv`
  (the registered vector entry point: n environments stepped on a thread pool, docs/batch.md).
* ``render_mode="rgb_array"``: ``render()`` returns ``physics.render(height, width, camera_id)``
  with the muscles drawn (:meth:`musclesim.envs.base.MusclePhysics.render`); ``render_width``,
  ``render_height``, ``camera_id`` set its size and camera.
"""

from __future__ import annotations

from typing import Any, Mapping

import gymnasium
import numpy as np
from gymnasium import spaces

from .suite import ALL_TASKS, load

__all__ = ["MuscleGymEnv", "gym_id", "register_all", "ids", "MODEL_IDS"]

NAMESPACE = "musclesim"
#: ids of tasks on other packages' models (:class:`musclesim.envs.gym_model.ModelGymEnv`), registered
#: when that package is installed: id -> (package, keyword arguments)
MODEL_IDS = {f"{NAMESPACE}/MyoElbowPose-v0": ("myo_sim", {"model": "myoelbow", "task": "pose"})}


def gym_id(domain: str, task: str) -> str:
    """``musclesim/<Domain><Task>-v0``: each ``_``-separated word capitalised."""
    camel = "".join(w[:1].upper() + w[1:] for w in f"{domain}_{task}".split("_") if w)
    return f"{NAMESPACE}/{camel}-v0"


def _space(spec) -> spaces.Box:
    lo = np.broadcast_to(np.asarray(getattr(spec, "minimum", -np.inf), dtype=np.float64), spec.shape)
    hi = np.broadcast_to(np.asarray(getattr(spec, "maximum", np.inf), dtype=np.float64), spec.shape)
    return spaces.Box(low=lo.copy(), high=hi.copy(), shape=spec.shape, dtype=np.float64)


class MuscleGymEnv(gymnasium.Env):
    """A Gymnasium view of ``musclesim.envs.load(domain, task, muscle=..., ...)``."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 100}

    def __init__(self, domain: str, task: str, *, muscle: Any = "huxley",
                 muscle_overrides: Mapping[str, Mapping[str, Any]] | None = None,
                 task_kwargs: Mapping[str, Any] | None = None,
                 environment_kwargs: Mapping[str, Any] | None = None, render_mode: str | None = None,
                 render_width: int = 320, render_height: int = 240, camera_id: int | str = -1):
        self._attach(lambda: load(domain, task, muscle=muscle, muscle_overrides=muscle_overrides,
                                  task_kwargs=task_kwargs, environment_kwargs=environment_kwargs),
                     domain, task, render_mode, render_width, render_height, camera_id)

    def _attach(self, make, domain: str, task: str, render_mode: str | None, render_width: int,
                render_height: int, camera_id: int | str) -> None:
        """Check ``render_mode``, then wrap the dm_control environment ``make()`` builds: its spaces,
        render settings and frame rate (every musclesim Gymnasium env, :mod:`.gym_model` too)."""
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode {render_mode!r}: musclesim environments render 'rgb_array' (or None)")
        self.env = make()
        self.domain, self.task_name = domain, task
        self.render_mode = render_mode
        self.render_size = (int(render_height), int(render_width))
        self.camera_id = camera_id
        self.metadata = {**self.metadata, "render_fps": round(1.0 / self.env.control_timestep())}
        self.action_space = _space(self.env.action_spec())
        self.observation_space = spaces.Dict({k: _space(v) for k, v in self.env.observation_spec().items()})

    @property
    def physics(self):
        """The environment's :class:`musclesim.envs.base.MusclePhysics`."""
        return self.env.physics

    def _obs(self, ts) -> dict[str, np.ndarray]:
        return {k: np.asarray(v, dtype=np.float64) for k, v in ts.observation.items()}

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Start an episode (``seed`` fixes it); ``(observation, info)``."""
        super().reset(seed=seed)
        if seed is not None:
            self.env.task._random = np.random.RandomState(seed)  # dm_control keeps the task's stream here
        ts = self.env.reset()
        return self._obs(ts), {}

    def step(self, action):
        """One control step with ``action`` (excitation per muscle, clipped to [0, 1]): ``(observation, reward, terminated, truncated, info)``; ``terminated``: the ball fell, ``truncated``: the time limit; ``info["reward_terms"]``: the weighted reward terms."""
        ts = self.env.step(np.asarray(action, dtype=np.float64))
        terminated = bool(ts.last() and ts.discount == 0.0)
        truncated = bool(ts.last() and not terminated)
        info = {"reward_terms": dict(self.env.task.last_reward_terms)}
        return self._obs(ts), float(ts.reward), terminated, truncated, info

    def render(self):
        """An RGB frame ``(height, width, 3)`` uint8 with the muscles drawn when ``render_mode="rgb_array"``, else None."""
        if self.render_mode != "rgb_array":
            return None
        h, w = self.render_size
        return self.env.physics.render(height=h, width=w, camera_id=self.camera_id)

    def close(self) -> None:
        env = getattr(self, "env", None)
        if env is not None:
            env.close()
            self.env = None


def ids() -> dict[str, tuple[str, str]]:
    """Gymnasium id -> ``(domain, task)`` for every musclesim environment."""
    return {gym_id(d, t): (d, t) for d, t in ALL_TASKS}


def register_all() -> list[str]:
    """Register every id not registered yet (idempotent); returns the ids registered now."""
    done = []
    for env_id, (domain, task) in ids().items():
        if env_id in gymnasium.registry:
            continue
        gymnasium.register(id=env_id, entry_point=f"{__name__}:MuscleGymEnv",
                           vector_entry_point=f"{__package__}.gym_vector:MuscleGymVectorEnv",
                           kwargs={"domain": domain, "task": task}, disable_env_checker=False)
        done.append(env_id)
    import importlib.util
    for env_id, (package, kwargs) in MODEL_IDS.items():
        if env_id not in gymnasium.registry and importlib.util.find_spec(package) is not None:
            gymnasium.register(id=env_id, entry_point=f"{__package__}.gym_model:ModelGymEnv", kwargs=dict(kwargs))
            done.append(env_id)
    return done


register_all()  # importing the adapter is the request for its ids (module docstring)
