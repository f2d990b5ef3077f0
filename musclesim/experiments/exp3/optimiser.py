"""scipy's ``differential_evolution`` on the musclesim executor (:mod:`musclesim.experiments.exp3`): :class:`ExecutorMap`
(scipy's ``workers=`` map, resumable through a task record, deterministic for any worker count),
:class:`SimulationBudget` (``--max-sims``), :func:`optimise`; :func:`de_task` (one whole optimisation as
one executor task), :func:`evaluate` (single simulations as tasks) and the robustness
:func:`sweep_points`.
"""

from __future__ import annotations

import time
from typing import Any, Iterable, Mapping

import inspect
import numpy as np
from scipy.optimize import differential_evolution

from musclesim.io import UserError

from .reach_sim import PARAM_NAMES, ReachProblem, simulate_reach


# ---- scipy's workers= on the musclesim executor -------------------------------------------------------
class SimulationBudget:
    """Counts new simulations against ``max_new`` (``--max-sims``); raises a :class:`UserError` that
    says how to resume once the limit is reached (everything finished is already recorded)."""

    def __init__(self, max_new: int | None = None):
        self.max_new = max_new
        self.new = 0
        self.reused = 0

    def room(self) -> int | None:
        """How many new simulations may still run (None: no limit)."""
        return None if self.max_new is None else max(self.max_new - self.new, 0)

    def stop(self) -> None:
        """Raise the :class:`~musclesim.io.UserError` that says the limit is reached and how to resume."""
        raise UserError(f"stopped after {self.new} new simulations (limit {self.max_new}); every finished one is "
                        f"recorded, resume with --resume")


def _xkey(x: Iterable[float]) -> str:
    """Exact text key of a parameter vector (float.hex: no rounding)."""
    return ",".join(float(v).hex() for v in x)


class ExecutorMap:
    """A map-like callable for ``differential_evolution(workers=...)`` that runs through a
    :class:`musclesim.executor.Executor`: ``self(func, iterable) -> list`` in input order.

    The executor yields results as they finish; they are put back in order, so the optimiser sees
    exactly what a serial map would give (identical results for any worker count). With a
    :class:`~musclesim.executor.TaskRecord`, every evaluation is recorded under ``prefix + x`` and a
    rerun of the same seeded optimisation takes recorded values instead of simulating (resume).
    Counts ``calls``, ``evaluations`` (all) and, in ``budget``, new and reused ones."""

    def __init__(self, executor, *, record=None, prefix: str = "", budget: SimulationBudget | None = None):
        self.executor = executor
        self.record = record
        self.prefix = prefix
        self.budget = budget or SimulationBudget()
        self.calls = 0
        self.evaluations = 0

    def __call__(self, func, iterable):
        xs = list(iterable)
        out: list[Any] = [None] * len(xs)
        tasks = {}
        for i, x in enumerate(xs):
            key = self.prefix + _xkey(x)
            if self.record is not None and key in self.record:
                out[i] = self.record.done[key]
                self.budget.reused += 1
            else:
                tasks[str(i)] = x
        room = self.budget.room()
        if room is not None and len(tasks) > room:
            tasks = dict(list(tasks.items())[:room])
            stop = True
        else:
            stop = False
        for key, res in self.executor.map(func, tasks):
            i = int(key)
            out[i] = res
            self.budget.new += 1
            if self.record is not None:
                self.record.add(self.prefix + _xkey(xs[i]), res)
        if stop:
            self.budget.stop()
        self.calls += 1
        self.evaluations += len(xs)
        return out


def _rng_kw(seed: int) -> dict[str, Any]:
    """scipy >= 1.15 seeds differential_evolution with ``rng`` (a numpy Generator); older ones with ``seed``."""


    name = "rng" if "rng" in inspect.signature(differential_evolution).parameters else "seed"
    return {name: int(seed)}


def optimise(func, bounds: list[tuple[float, float]], opt: Mapping[str, Any], *, executor, seed: int,
             args: tuple = (), callback=None, record=None, prefix: str = "",
             budget: SimulationBudget | None = None) -> dict[str, Any]:
    """``scipy.optimize.differential_evolution`` of ``func(x, *args)`` with the ``[optimiser]`` settings
    (``strategy``, ``popsize``, ``maxiter``, ``tol``, ``mutation``, ``recombination``, ``polish``), seeded,
    ``updating='deferred'``, evaluations through ``executor`` (:class:`ExecutorMap`; ``record``/``prefix``
    make it resumable). Identical results for any worker count. Returns the optimum ``x``, ``fun`` (the
    value of ``func`` there) and the run's bookkeeping (JSON-able)."""

    mapper = ExecutorMap(executor, record=record, prefix=prefix, budget=budget)
    t0 = time.perf_counter()
    res = differential_evolution(func, bounds, args=args, strategy=opt["strategy"], maxiter=int(opt["maxiter"]),
                                 popsize=int(opt["popsize"]), tol=float(opt["tol"]),
                                 mutation=tuple(opt["mutation"][:2]), recombination=float(opt["recombination"]),
                                 polish=bool(opt["polish"]), init="latinhypercube", updating="deferred",
                                 workers=mapper, callback=callback, **_rng_kw(seed))
    wall = time.perf_counter() - t0
    return {"x": [float(v) for v in res.x], "fun": float(res.fun), "nfev": int(res.nfev), "nit": int(res.nit),
            "success": bool(res.success), "message": str(res.message), "wall_seconds": wall,
            "map_calls": mapper.calls, "population": int(opt["popsize"]) * len(bounds)}


def de_task(args: tuple[ReachProblem, list[tuple[float, float]], Mapping[str, Any], int]) -> dict[str, Any]:
    """One whole differential evolution as one executor task (module level: it is pickled): serial
    inside the worker (the same result on any worker or machine), then the costs at its optimum.
    ``args`` = (problem, bounds, ``[optimiser]`` settings, seed). JSON-able result."""
    from musclesim.executor import SerialExecutor

    from .reach_sim import objective

    p, bounds, opt, seed = args
    res = optimise(objective, [tuple(b) for b in bounds], opt, executor=SerialExecutor(), seed=seed, args=(p,))
    r = simulate_reach(p, res["x"])
    res.update({k: r[k] for k in ("cost_radial", "cost_euclidean", "endpoint_error", "failed", "error")})
    res["seed"] = int(seed)
    return res


def _evaluate_task(args: tuple[ReachProblem, tuple[float, ...]]) -> dict[str, Any]:
    p, x = args
    r = simulate_reach(p, x)
    return {k: r[k] for k in ("cost_radial", "cost_euclidean", "endpoint_error", "failed")}


def evaluate(points: Mapping[str, tuple[ReachProblem, tuple[float, ...]]], *, executor, record=None,
             budget: SimulationBudget | None = None) -> dict[str, dict[str, Any]]:
    """Cost of each ``key -> (problem, x)`` (one simulation each, one executor map, recorded under
    ``key`` and resumable with ``record``); ``{key: costs}`` in the order of ``points``."""
    budget = budget or SimulationBudget()
    done = {k: record.done[k] for k in points if record is not None and k in record}
    budget.reused += len(done)
    todo = {k: v for k, v in points.items() if k not in done}
    room = budget.room()
    stop = room is not None and len(todo) > room
    if stop:
        todo = dict(list(todo.items())[:room])
    for key, res in executor.map(_evaluate_task, todo):
        done[key] = res
        budget.new += 1
        if record is not None:
            record.add(key, res)
    if stop:
        budget.stop()
    return {k: done[k] for k in points}


def sweep_points(name: str, p: ReachProblem, x_opt: Iterable[float], scales_percent: list[float]
                 ) -> dict[str, tuple[ReachProblem, tuple[float, ...]]]:
    """The robustness sweep of [T] 2.5.2 around ``x_opt``: each parameter scaled by ``1 + s/100``,
    the others fixed; keys ``sweep/<name>/<param>/<s>/<x>`` (:func:`evaluate`)."""
    x0 = np.asarray(list(x_opt), dtype=float)
    out = {}
    for j, pname in enumerate(PARAM_NAMES):
        for s in scales_percent:
            x = x0.copy()
            x[j] = x0[j] * (1.0 + s / 100.0)
            out[f"sweep/{name}/{pname}/{s:g}/{_xkey(x)}"] = (p, tuple(float(v) for v in x))
    return out
