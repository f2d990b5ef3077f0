"""Vector environments: n environments of one task stepped together across a thread pool.

    from musclesim import envs
    venv = envs.load_vector("arm2dof", "reach", 8, muscle="hill_expanded", seeds=0, threads=2)
    ts = venv.reset()                       # VectorTimeStep: arrays with a leading axis of 8
    ts = venv.step(np.full((8, 6), 0.1))    # one action row per environment
    ts.observation["hand_position"].shape   # (8, 2)

Each environment is a plain ``dm_control.rl.control.Environment`` (``venv.envs[i]``) with its own
physics, muscles (its own slot of the musclesim callback) and task random stream; :meth:`VectorEnv.step`
runs every environment's ``env.step(action_i)`` on a :class:`musclesim.sim.batch.ThreadPool`. The
MuJoCo steps and the muscle callback of the environments run in parallel (``mj_step`` releases the
GIL, the native callback needs none); their Python (task, observation, reward) takes turns. The
results are those of the n environments stepped one after another, bit for bit
(``tests/test_envs_vector.py``): threads change when, never what.

**Autoreset (next-step, as dm_control and Gymnasium's ``AutoresetMode.NEXT_STEP``).** When
environment i's episode ends (its ``step_type`` is ``LAST``), the next :meth:`VectorEnv.step`
resets it instead of stepping it: its action is ignored and it returns its first observation, with
``step_type`` ``FIRST``, reward 0 and discount 1 (dm_env has no reward or discount on a first
step; the arrays need a number). The other environments step as usual. :meth:`VectorEnv.reset`
resets every environment.

**Seeds.** ``seeds=s`` gives environment i the task seed ``s + i`` (Gymnasium's convention), a list
gives one seed each; the vector environment then equals ``envs.load(domain, task,
task_kwargs={"random": s + i})`` for each i, stepped with the same actions.
"""

from __future__ import annotations

from typing import Any, Mapping, NamedTuple, Sequence

import dm_env
import numpy as np
from dm_control.rl import control
from dm_env import specs

from musclesim.sim.batch import ThreadPool, default_threads
from musclesim.sim.native import MAX_SLOTS, free_slots

from .base import MuscleKind
from .suite import load

__all__ = ["VectorEnv", "VectorTimeStep", "load_vector", "seeds_for"]


class VectorTimeStep(NamedTuple):
    """One step of every environment: ``step_type`` ``(n,)`` (``dm_env.StepType`` values: 0 first,
    1 mid, 2 last), ``reward`` ``(n,)`` (0 on a first step), ``discount`` ``(n,)`` (1 on a first
    step), ``observation`` ``{key: (n, ...)}`` float64."""

    step_type: np.ndarray
    reward: np.ndarray
    discount: np.ndarray
    observation: dict[str, np.ndarray]

    def first(self) -> np.ndarray:
        """Boolean ``(n,)``: which environments' step type is FIRST."""
        return self.step_type == int(dm_env.StepType.FIRST)

    def mid(self) -> np.ndarray:
        """Boolean ``(n,)``: which environments' step type is MID."""
        return self.step_type == int(dm_env.StepType.MID)

    def last(self) -> np.ndarray:
        """Boolean ``(n,)``: which environments' step type is LAST."""
        return self.step_type == int(dm_env.StepType.LAST)


def _stack(tss: Sequence[dm_env.TimeStep]) -> VectorTimeStep:
    step_type = np.array([int(ts.step_type) for ts in tss], dtype=np.int64)
    reward = np.array([0.0 if ts.reward is None else float(ts.reward) for ts in tss])
    discount = np.array([1.0 if ts.discount is None else float(ts.discount) for ts in tss])
    obs = {k: np.stack([ts.observation[k] for ts in tss]) for k in tss[0].observation}
    return VectorTimeStep(step_type, reward, discount, obs)


class VectorEnv:
    """Step ``environments`` (same action and observation specs) together on ``threads`` threads.

    Args:
        environments: dm_control environments (e.g. from :func:`musclesim.envs.load`), distinct.
        threads: worker threads (default: all cores, at most one per environment); 1 steps them
            in the calling thread, one after another.
    Attributes: ``envs`` (the environments), ``num_envs``, ``timesteps`` (the latest
    ``dm_env.TimeStep`` of each environment)."""

    def __init__(self, environments: Sequence[control.Environment], *, threads: int | None = None):
        self.envs = list(environments)
        if not self.envs:
            raise ValueError("a vector environment needs at least one environment")
        if len({id(e) for e in self.envs}) != len(self.envs):
            raise ValueError("the same environment appears twice (each must be stepped by one thread)")
        a0, o0 = self.envs[0].action_spec(), self.envs[0].observation_spec()
        for i, e in enumerate(self.envs[1:], start=1):
            a, o = e.action_spec(), e.observation_spec()
            if a.shape != a0.shape or {k: v.shape for k, v in o.items()} != {k: v.shape for k, v in o0.items()}:
                raise ValueError(f"environment {i} has other action or observation shapes than environment 0; "
                                 f"a vector environment needs one task")
        self.num_envs = len(self.envs)
        if threads is not None and int(threads) < 1:
            raise ValueError(f"threads = {threads!r}: must be >= 1")
        self.pool = ThreadPool(min(self.num_envs, default_threads() if threads is None else int(threads)))
        self.timesteps: list[dm_env.TimeStep] = []

    # ---- specs -------------------------------------------------------------------------------------
    def action_spec(self) -> specs.BoundedArray:
        """``(num_envs, n_muscles)`` excitations in [0, 1]."""
        a = self.envs[0].action_spec()
        return specs.BoundedArray((self.num_envs,) + a.shape, a.dtype, minimum=a.minimum, maximum=a.maximum,
                                  name=a.name)

    def observation_spec(self) -> dict[str, specs.Array]:
        """Each observation's spec with a leading ``num_envs`` axis."""
        return {k: specs.Array((self.num_envs,) + v.shape, v.dtype, name=k)
                for k, v in self.envs[0].observation_spec().items()}

    # ---- stepping ----------------------------------------------------------------------------------
    def reset(self) -> VectorTimeStep:
        """Reset every environment (each continues its own task random stream)."""
        self.timesteps = self.pool.map(lambda e: e.reset(), self.envs)
        return _stack(self.timesteps)

    def step(self, actions: Any) -> VectorTimeStep:
        """``env_i.step(actions[i])`` for every i, in parallel; an environment whose last step
        ended its episode is reset instead (next-step autoreset, see the module docstring)."""
        a = np.asarray(actions, dtype=np.float64)
        shape = self.action_spec().shape
        if a.shape != shape:
            raise ValueError(f"actions have shape {a.shape}; expected {shape} (one row per environment)")
        finite = np.isfinite(a)
        if self.timesteps:  # a row of an environment that resets instead ignores its action (autoreset)
            finite[[i for i, ts in enumerate(self.timesteps) if ts.last()]] = True
        if not finite.all():  # checked for every row before any environment steps: the vector stays in step
            i, j = (int(x) for x in np.argwhere(~finite)[0])
            raise ValueError(f"actions[{i}, {j}] = {a[i, j]}: not finite (each value must be in [0, 1]); no "
                             f"environment was stepped")
        self.timesteps = self.pool.map(lambda i: self.envs[i].step(a[i]), range(self.num_envs))
        return _stack(self.timesteps)

    def close(self) -> None:
        """Close every environment (and the thread pool the vector owns)."""
        for e in self.envs:
            e.close()
        self.pool.close()

    def __enter__(self) -> "VectorEnv":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


def seeds_for(seeds: int | Sequence[int | None] | None, n: int) -> list[int | None]:
    """``s`` -> ``[s, s + 1, ..., s + n - 1]``; a list of n seeds as given; None -> n times None."""
    if seeds is None:
        return [None] * n
    if isinstance(seeds, (int, np.integer)):
        return [int(seeds) + i for i in range(n)]
    out = list(seeds)
    if len(out) != n:
        raise ValueError(f"seeds: {len(out)} given for {n} environments")
    return out


def load_vector(domain_name: str, task_name: str, n: int, *, muscle: MuscleKind = "huxley",
                muscle_overrides: Mapping[str, Mapping[str, Any]] | None = None,
                task_kwargs: Mapping[str, Any] | None = None,
                environment_kwargs: Mapping[str, Any] | None = None,
                seeds: int | Sequence[int | None] | None = None, threads: int | None = None) -> VectorEnv:
    """``n`` environments ``musclesim.envs.load(domain_name, task_name, ...)`` as one :class:`VectorEnv`.

    ``seeds``: environment i gets the task seed ``seeds + i`` (or ``seeds[i]``; None: unseeded);
    an int ``task_kwargs["random"]`` is taken as ``seeds`` (not both). ``threads``: see
    :class:`VectorEnv`. The other arguments are :func:`musclesim.envs.load`'s, the same for every
    environment."""
    if not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"n = {n!r}: the number of environments must be an integer >= 1")
    kwargs = dict(task_kwargs or {})
    if "random" in kwargs:
        if seeds is not None:
            raise ValueError("give the seeds either as seeds= or as task_kwargs['random'], not both")
        seeds = kwargs.pop("random")
        if seeds is not None and not isinstance(seeds, (int, np.integer)):
            raise ValueError("task_kwargs['random'] of a vector environment must be an int (environment i "
                             "gets random + i) or None; use seeds=[...] for other seeds")
    per = seeds_for(seeds, int(n))
    free = free_slots()
    if n > free:  # refused before any is made (each environment holds one simulation slot)
        raise ValueError(f"n = {n}: more environments than the {free} simulations that can still be live at "
                         f"once (at most {MAX_SLOTS}, {MAX_SLOTS - free} live now); close() others or use fewer")
    made: list[control.Environment] = []
    try:
        for s in per:
            made.append(load(domain_name, task_name, muscle=muscle, muscle_overrides=muscle_overrides,
                             task_kwargs={**kwargs, "random": s}, environment_kwargs=environment_kwargs))
        return VectorEnv(made, threads=threads)
    except BaseException:
        for e in made:
            e.close()
        raise
