"""What the two cat soleus scenarios (``kirsch1994``, ``herzog_leonard2002``) share: running their
independent tasks through the executor with a resumable record, the muscle of a scenario model,
the activation that holds a force, and per-model checks."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any, Callable, Mapping

from . import cat_soleus
from .base import check
from .protocol import RunOptions
from .variants import VARIANTS

__all__ = ["run_tasks", "make_muscle", "activation_for_force", "model_check"]


def make_muscle(variant: str, extra: Mapping[str, Any] | None = None):
    """The cat soleus muscle of scenario model ``variant`` (:func:`.cat_soleus.overrides`, plus ``extra``)."""
    from musclesim.muscles import create

    return create(VARIANTS[variant].kind, **{**cat_soleus.overrides(variant), **(extra or {})})


def activation_for_force(muscle, l_mtc: float, force: float) -> float:
    """The constant activation whose isometric equilibrium at ``l_mtc`` (m) has MTC force ``force`` (N)
    (bisection on the model's own equilibrium; a ``ValueError`` naming the reachable range)."""
    from scipy.optimize import brentq

    from musclesim.muscles import OUT_FORCE

    def f(a: float) -> float:
        return float(muscle.evaluate(muscle.initial_state(l_mtc, a), l_mtc)[OUT_FORCE]) - force

    lo, hi = f(0.0), f(1.0)
    if not lo <= 0.0 <= hi:
        raise ValueError(f"a force of {force:g} N is outside what {muscle.kind} holds at this length "
                         f"({lo + force:.3g} to {hi + force:.3g} N)")
    return float(brentq(f, 0.0, 1.0, xtol=1e-10))


def run_tasks(cfg: Mapping[str, Any], tasks: dict[str, dict[str, Any]], fn: Callable[[Mapping[str, Any]], Any],
              opts: RunOptions) -> tuple[dict[str, Any], Path, float]:
    """Every task ``fn(args)`` not yet in ``opts.work/tasks.jsonl`` (resumable), on the executor ``opts``
    names; returns ``({key: result}, record path, wall seconds)``."""
    from musclesim.executor import TaskRecord, config_fingerprint, get_executor
    from musclesim.progress import bar

    work = Path(opts.work)
    work.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    record = TaskRecord(work / "tasks.jsonl")
    try:
        record.bind_config(config_fingerprint(tasks), f"configuration of {Path(cfg['file']).name}")
        todo = {k: a for k, a in tasks.items() if k not in record}
        with bar(total=len(todo), desc=Path(cfg["file"]).stem, unit="task", enabled=opts.progress) as pbar:
            with get_executor(opts.executor, workers=min(opts.workers, max(len(todo), 1)),
                              address=opts.address) as ex:
                for key, res in ex.map(fn, todo):
                    record.add(key, res)
                    pbar.update(1)
        done = {k: record.done[k] for k in tasks}
    finally:
        record.close()
    return done, work / "tasks.jsonl", time.perf_counter() - t0


def model_check(cfg: Mapping[str, Any], key: str, model: str, holds: bool, criterion: str,
                **numbers: Any) -> dict[str, Any]:
    """:func:`.base.check` for one model: the claim prefixed with the model's label, ``model`` set."""
    c = check(cfg, key, holds, criterion, **numbers)
    c["claim"] = f"{VARIANTS[model].label}: {c['claim']}"
    c["model"] = model
    return c
