"""The environment registry: every domain's tasks and :func:`load` (re-exported by :mod:`musclesim.envs`).

Kept apart from the package's ``__init__`` so that :mod:`.gym` (which registers the Gymnasium ids)
can use it without an import cycle.
"""

from __future__ import annotations

from typing import Any, Mapping

from dm_control.rl import control

from musclesim.muscles import KINDS

from . import arm1dof, arm2dof, wrist
from .base import MuscleKind, MusclePhysics
from .task import MuscleTask

__all__ = ["load", "ALL_TASKS", "BENCHMARKING", "TASKS_BY_DOMAIN", "DOMAINS", "MusclePhysics", "MuscleTask",
           "MuscleKind", "KINDS"]

#: domain name -> module (each has a ``SUITE`` registry of task factories)
DOMAINS = {"arm1dof": arm1dof, "arm2dof": arm2dof, "wrist": wrist}

#: every ``(domain, task)`` pair
ALL_TASKS: tuple[tuple[str, str], ...] = tuple((d, t) for d, mod in DOMAINS.items() for t in mod.SUITE)
#: ``(domain, task)`` pairs tagged ``"benchmarking"``
BENCHMARKING: tuple[tuple[str, str], ...] = tuple(
    (d, t) for d, mod in DOMAINS.items() for t in mod.SUITE.tagged("benchmarking"))
#: domain -> its task names
TASKS_BY_DOMAIN: dict[str, tuple[str, ...]] = {d: tuple(mod.SUITE) for d, mod in DOMAINS.items()}


def load(domain_name: str, task_name: str, *, muscle: MuscleKind = "huxley",
         muscle_overrides: Mapping[str, Mapping[str, Any]] | None = None,
         task_kwargs: Mapping[str, Any] | None = None,
         environment_kwargs: Mapping[str, Any] | None = None) -> control.Environment:
    """A ``dm_control.rl.control.Environment`` for ``domain_name`` / ``task_name``.

    Args:
        domain_name, task_name: one of :data:`ALL_TASKS`.
        muscle: kind of every muscle (one of ``KINDS``), or ``{muscle name: kind}``.
        muscle_overrides: ``{muscle name or "*": {parameter: value}}`` on top of the model's
            ``.muscles.toml`` (e.g. ``{"*": {"n_bins": 150}}`` for a faster, coarser Huxley).
        task_kwargs: keyword arguments of the task factory: ``random`` (seed), ``time_limit`` (s),
            and the task's own options (see the domain module).
        environment_kwargs: keyword arguments of ``control.Environment`` (``control_timestep``,
            ``n_sub_steps``, ``flat_observation``, ``legacy_step``).

    Raises:
        ValueError: unknown domain, task or muscle kind (the message lists what exists).
    """
    if domain_name not in DOMAINS:
        raise ValueError(f"unknown domain {domain_name!r}; domains: {', '.join(DOMAINS)} "
                         f"(tasks: {', '.join(f'{d}/{t}' for d, t in ALL_TASKS)})")
    suite = DOMAINS[domain_name].SUITE
    if task_name not in suite:
        raise ValueError(f"unknown task {task_name!r} of domain {domain_name!r}; its tasks: {', '.join(suite)}")
    kinds = [muscle] if isinstance(muscle, str) else list(dict(muscle).values())
    bad = [k for k in kinds if k not in KINDS]
    if bad:
        raise ValueError(f"unknown muscle kind {bad[0]!r}; kinds: {', '.join(KINDS)} (or a mapping "
                         f"{{muscle name: kind}})")
    kwargs = dict(task_kwargs or {})
    for key in ("muscle", "muscle_overrides", "environment_kwargs"):
        if key in kwargs:
            raise ValueError(f"task_kwargs may not contain {key!r}; pass it to load() directly")
    return suite[task_name](muscle=muscle, muscle_overrides=muscle_overrides,
                            environment_kwargs=environment_kwargs, **kwargs)
