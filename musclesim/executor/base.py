"""One executor interface for every parallel piece (Exp 2 searches, Exp 3 optimisation and
sweeps, wrist fits): the interface, the serial and local-process engines and their errors (the
resumable record of finished tasks is in :mod:`.record`, the factory in :mod:`.factory`).

An executor runs *tasks*: a picklable, module-level function applied to picklable arguments. The
result of a task must depend only on its arguments (seeds travel inside the arguments, one per
task, never one per worker), so that 1 worker, N workers or a cluster give identical results.

    from musclesim.executor import get_executor, TaskRecord
    with get_executor(workers=4) as ex:
        for key, result in ex.map(simulate_one, {"huxley/r1/0.125": args1, ...}):
            record.add(key, result)      # JSON-able results, appended as they finish

``get_executor("local", workers=N)`` uses worker processes (``N = 1`` runs in this process);
``get_executor("dask", address="tcp://HOST:8786")`` runs the same tasks on a Dask distributed
cluster (:mod:`musclesim.executor.dask`; the optional extra ``pip install 'musclesim[dask]'``, imported
only when asked for). The engine decides nothing about results: it only decides where tasks run.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
import os
from typing import Any, Callable, Iterator, Mapping

from threadpoolctl import threadpool_limits

from ..io import UserError

__all__ = ["Executor", "SerialExecutor", "LocalExecutor", "default_workers", "EXECUTORS", "ExecutorError",
           "ClusterLost", "DASK_INSTALL"]

#: the engines ``--executor`` accepts; "local" needs nothing beyond musclesim itself
EXECUTORS = ("local", "dask")

#: the one command that installs the Dask engine (printed when it is missing)
DASK_INSTALL = "pip install 'musclesim[dask]'"


class ExecutorError(UserError):
    """The engine cannot run the tasks: missing extra, unreachable scheduler, no workers, a version
    mismatch on a worker. The command line prints it as one line (it is a :class:`UserError`)."""


class ClusterLost(ExecutorError):
    """The client lost its scheduler while tasks were running. Every task that had finished is
    already in the caller's :class:`TaskRecord`; rerunning with ``--resume`` redoes only the rest."""


def default_workers() -> int:
    """All cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


class Executor:
    """Runs ``fn(args)`` for each ``key -> args`` and yields ``(key, result)`` as tasks finish."""

    workers: int = 1

    def map(self, fn: Callable[[Any], Any], tasks: Mapping[str, Any]) -> Iterator[tuple[str, Any]]:
        raise NotImplementedError

    def close(self) -> None:
        pass

    def __enter__(self) -> "Executor":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


class SerialExecutor(Executor):
    """Everything in this process, in the order given (``--workers 1``)."""

    workers = 1

    def map(self, fn, tasks):
        for key, args in tasks.items():
            yield key, fn(args)


def _one_blas_thread() -> None:
    """Worker initialiser: one BLAS/OpenMP thread per worker process. The processes already use
    every core; each one's BLAS spinning up a thread per core as well oversubscribes the machine
    (measured: the wrist fit, whose least-squares steps are dense linear algebra, ran 4-5x slower
    per subject with two workers on two cores)."""
    threadpool_limits(limits=1)


class LocalExecutor(Executor):
    """Worker processes on this machine. Results are yielded as they complete."""

    def __init__(self, workers: int):
        self.workers = int(workers)
        # fork is fast and shares the already-loaded numba cache; it is the Linux default
        method = "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
        self._pool = cf.ProcessPoolExecutor(max_workers=self.workers, mp_context=multiprocessing.get_context(method),
                                            initializer=_one_blas_thread)

    def map(self, fn, tasks):
        futures = {self._pool.submit(fn, args): key for key, args in tasks.items()}
        try:
            for fut in cf.as_completed(futures):
                yield futures[fut], fut.result()
        finally:
            for fut in futures:
                fut.cancel()

    def close(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)
