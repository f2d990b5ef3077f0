"""The ``Task`` base of the musclesim dm_control domains: the action is one excitation per muscle,
the observation the task's own values and the muscles' (:data:`MUSCLE_OBSERVATIONS`), the reward a
weighted sum of terms in [0, 1]; :func:`make_environment` puts a task and its physics in a
``dm_control.rl.control.Environment``."""

from __future__ import annotations

import collections
from typing import Any, ClassVar, Mapping, Sequence

import numpy as np
from dm_control.rl import control
from dm_control.suite import base
from dm_env import specs

from .base import MusclePhysics

__all__ = ["MuscleTask", "MUSCLE_OBSERVATIONS", "make_environment"]

#: the muscle observations every task appends, one value per muscle each (in action order)
MUSCLE_OBSERVATIONS = ("muscle_length", "muscle_velocity", "muscle_activation", "muscle_force", "muscle_stiffness")


class MuscleTask(base.Task):
    """A dm_control suite task whose action is one excitation per muscle.

    Subclasses implement :meth:`initialize_pose` (set ``qpos``/``qvel`` with ``self.random``), their
    observations (:meth:`task_observation_sizes` + :meth:`task_observation_values`, the fast path:
    one array per step; or :meth:`task_observations`) and :meth:`reward_terms`; optionally
    :meth:`before_physics` (e.g. perturbations) and :meth:`get_termination`.

    Args:
        random: seed or ``numpy.random.RandomState`` (all randomness of the task goes through it).
        initial_activation: activation (0-1) of every muscle at the isometric equilibrium an episode
            starts from; also the excitation held until the first action.
    """

    #: reward term -> weight (weights sum to 1, each term is in [0, 1], so the reward is in [0, 1])
    REWARD_WEIGHTS: ClassVar[Mapping[str, float]] = {}
    _obs_plan: tuple | None = None

    def __init__(self, *, random: int | np.random.RandomState | None = None, initial_activation: float = 0.0):
        super().__init__(random=random)
        if not 0.0 <= float(initial_activation) <= 1.0:
            raise ValueError(f"initial_activation = {initial_activation!r}: must be in [0, 1]")
        self._initial_activation = float(initial_activation)
        self.last_reward_terms: dict[str, float] = {}

    # ---- dm_control Task API -------------------------------------------------------------------
    def action_spec(self, physics: MusclePhysics) -> specs.BoundedArray:
        """Excitation per muscle, float64, in [0, 1] (values outside are clipped)."""
        return specs.BoundedArray(shape=(physics.n_muscles,), dtype=np.float64, minimum=0.0, maximum=1.0,
                                  name="\t".join(physics.muscle_names))

    def initialize_episode(self, physics: MusclePhysics) -> None:
        self.initialize_pose(physics)
        physics.equilibrate_muscles(self.initial_activation(physics))
        self.last_reward_terms = {}
        super().initialize_episode(physics)

    def initial_activation(self, physics: MusclePhysics) -> float | np.ndarray:
        """Activation of every muscle (or one per muscle) at the equilibrium an episode starts from."""
        return self._initial_activation

    def before_step(self, action, physics: MusclePhysics) -> None:
        action = getattr(action, "continuous_actions", action)
        physics.set_excitation(action)
        self.before_physics(physics)

    def get_observation(self, physics: MusclePhysics) -> collections.OrderedDict:
        """:meth:`task_observations`, then :data:`MUSCLE_OBSERVATIONS` (one value per muscle each).

        Every call returns new arrays: the observation of a task that implements
        :meth:`task_observation_sizes` and :meth:`task_observation_values` is one new float64
        array of its values and the muscles' (:meth:`MusclePhysics.write_muscle_observations`),
        each key a 1-d view of it (nothing writes to it later); a task that overrides
        :meth:`task_observations` gets a copy of each of its values."""
        plan = self._obs_plan
        if plan is None or plan[0] is not physics:
            plan = self._plan_observation(physics)
        _, keys, slices, n_task, size = plan
        if keys is None:
            obs = collections.OrderedDict(
                (k, np.array(v, dtype=np.float64, copy=True)) for k, v in self.task_observations(physics).items())
            # new float64 arrays already
            obs["muscle_length"] = physics.muscle_lengths()
            obs["muscle_velocity"] = physics.muscle_velocities()
            obs["muscle_activation"] = physics.muscle_activations()
            obs["muscle_force"] = physics.muscle_forces()
            obs["muscle_stiffness"] = physics.muscle_stiffness()
            return obs
        buf = np.empty(size)
        buf[:n_task] = self.task_observation_values(physics)
        physics.write_muscle_observations(buf, n_task)
        if slices is None:  # every key one value: the rows of buf as (size, 1), views made in C
            return collections.OrderedDict(zip(keys, buf.reshape(size, 1)))
        return collections.OrderedDict(zip(keys, [buf[s] for s in slices]))

    def _plan_observation(self, physics: MusclePhysics) -> tuple:
        """(physics, keys, slices, task values, all values) of the observation; keys None where
        the task overrides :meth:`task_observations`, slices None where every key has one value."""
        cls = type(self)
        if (cls.task_observations is not MuscleTask.task_observations
                or cls.task_observation_sizes is MuscleTask.task_observation_sizes):
            plan = (physics, None, None, None, None)
        else:
            task_sizes = list(self.task_observation_sizes(physics))
            sizes = task_sizes + [(k, physics.n_muscles) for k in MUSCLE_OBSERVATIONS]
            ends = np.cumsum([n for _, n in sizes]).tolist()
            slices = tuple(slice(e - n, e) for (_, n), e in zip(sizes, ends))
            plan = (physics, tuple(k for k, _ in sizes), None if all(n == 1 for _, n in sizes) else slices,
                    sum(n for _, n in task_sizes), ends[-1])
        self._obs_plan = plan
        return plan

    def get_reward(self, physics: MusclePhysics) -> float:
        """Sum of the weighted :meth:`reward_terms` (also kept in :attr:`last_reward_terms`)."""
        terms = self._weigh(self.reward_terms(physics))
        self.last_reward_terms = terms  # a new dict each step
        return float(sum(terms.values()))

    def weighted_reward_terms(self, physics: MusclePhysics) -> dict[str, float]:
        """``{term: weight * value}``; their plain ``sum`` is :meth:`get_reward` exactly."""
        return self._weigh(self.reward_terms(physics))

    def _weigh(self, raw: Mapping[str, float]) -> dict[str, float]:
        weights = self.REWARD_WEIGHTS
        if raw.keys() != weights.keys():
            raise RuntimeError(f"{type(self).__name__}: reward terms {sorted(raw)} do not match the weights "
                               f"{sorted(weights)}")
        return {k: float(w * raw[k]) for k, w in weights.items()}

    # ---- to implement --------------------------------------------------------------------------
    def initialize_pose(self, physics: MusclePhysics) -> None:
        """Set the episode's start ``qpos``/``qvel`` (random draws through ``self.random`` only)."""
        raise NotImplementedError

    def before_physics(self, physics: MusclePhysics) -> None:
        """Hook run after the excitation is set, before the physics sub-steps of a control step."""

    def task_observations(self, physics: MusclePhysics) -> collections.OrderedDict:
        """The task's own observations (the muscle observations are appended by :meth:`get_observation`).

        A task gives them either as :meth:`task_observation_sizes` + :meth:`task_observation_values`
        (this method then splits the values; :meth:`get_observation` puts them and the muscles'
        values in one new array), or by overriding this method."""
        sizes = self.task_observation_sizes(physics)
        buf = np.array(self.task_observation_values(physics), dtype=np.float64)
        obs, i = collections.OrderedDict(), 0
        for key, n in sizes:
            obs[key], i = buf[i:i + n], i + n
        return obs

    def task_observation_sizes(self, physics: MusclePhysics) -> Sequence[tuple[str, int]]:
        """``((key, size), ...)``: the task's observations, each a float64 vector of ``size`` values."""
        raise NotImplementedError

    def task_observation_values(self, physics: MusclePhysics) -> list[float]:
        """The task's observation values as floats, concatenated in :meth:`task_observation_sizes`'s order."""
        raise NotImplementedError

    def reward_terms(self, physics: MusclePhysics) -> dict[str, float]:
        """``{term: value in [0, 1]}`` with the keys of ``REWARD_WEIGHTS``."""
        raise NotImplementedError


class MuscleEnvironment(control.Environment):
    """dm_control's ``control.Environment`` whose :meth:`close` frees the physics: its MuJoCo data and
    its musclesim simulation slot (dm_env's ``close()`` is a no-op, so 256 closed environments that
    were still referenced held every slot)."""

    def close(self) -> None:
        """Free the physics (MuJoCo data, the muscles' slot); the environment cannot step afterwards."""
        physics = getattr(self, "_physics", None)
        if physics is not None:
            physics.free()


def make_environment(physics: MusclePhysics, task: MuscleTask, *, time_limit: float, control_timestep: float,
                     environment_kwargs: Mapping[str, Any] | None) -> control.Environment:
    """``control.Environment`` with the domain's default control step unless overridden; the task
    is told the environment's actual control step (``task.control_timestep``, s)."""
    kwargs = dict(environment_kwargs or {})
    if "n_sub_steps" not in kwargs:
        kwargs.setdefault("control_timestep", control_timestep)
    env = MuscleEnvironment(physics, task, time_limit=time_limit, **kwargs)
    task.control_timestep = env.control_timestep()
    return env
