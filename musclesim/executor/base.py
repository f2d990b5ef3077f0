"""One executor interface for every parallel piece (Exp 2 searches, Exp 3 optimisation and
sweeps, wrist fits): the interface, the serial and local-process engines and their errors (the
resumable record of finished tasks is in :mod:`.record`, the factory in :mod:`.factory`).

An executor runs *tasks*: a picklable, module-level function applied to picklable arguments. The
result of a task must depend only on its arguments (seeds travel inside the arguments, one per
task, never one per worker), so that 1 worker, N workers or a cluster give identical results::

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
import contextlib
import multiprocessing
import os
import signal
import threading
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
        """Run ``fn(args)`` for every ``{key: args}`` of ``tasks``; yields ``(key, result)`` as tasks finish."""
        raise NotImplementedError

    def close(self) -> None:
        """Release the executor's workers or connection."""
        pass

    def __enter__(self) -> "Executor":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


#: BLAS/OpenMP threads of every task, whichever engine runs it: a multithreaded BLAS sums in another
#: order than a single-threaded one, so results would depend on the worker count (the wrist fit's
#: k_hand differed in the 6th digit between --workers 1 and 2); one thread makes them identical
TASK_BLAS_THREADS = 1


class SerialExecutor(Executor):
    """Everything in this process, in the order given (``--workers 1``), with the tasks' BLAS
    pinned to :data:`TASK_BLAS_THREADS` as in a worker process."""

    workers = 1

    def map(self, fn, tasks):
        """:meth:`Executor.map` in this process, in task order."""
        for key, args in tasks.items():
            with threadpool_limits(limits=TASK_BLAS_THREADS):
                result = fn(args)
            yield key, result


def _die_with_parent() -> None:
    """Linux: the kernel sends this process SIGKILL when its parent dies, however the parent died
    (SIGKILL and the out-of-memory killer included): no worker outlives the run that made it."""
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        PR_SET_PDEATHSIG = 1
        libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    except (OSError, AttributeError):  # pragma: no cover - not Linux
        return


def _worker_init(parent: int) -> None:
    """Worker initialiser.

    * dies with the parent (:func:`_die_with_parent`; if the parent is already gone, now);
    * ignores Ctrl-C: the terminal sends SIGINT to the whole process group, and an idle worker
      would print a traceback of its own; the parent handles it and stops the workers;
    * one BLAS/OpenMP thread per worker process. The processes already use every core; each one's
      BLAS spinning up a thread per core as well oversubscribes the machine (measured: the wrist
      fit, whose least-squares steps are dense linear algebra, ran 4-5x slower per subject with two
      workers on two cores)."""
    _die_with_parent()
    if os.getppid() != parent:
        os._exit(1)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    threadpool_limits(limits=TASK_BLAS_THREADS)


@contextlib.contextmanager
def _signals_deferred() -> Iterator[None]:
    """Hold Ctrl-C and SIGTERM while worker processes are forked, then deliver them.

    A Python signal handler runs wherever the main thread is; during a fork that is inside the
    interpreter's at-fork callbacks, which swallow the exception (``Exception ignored in
    _releaseLock``) -- the interrupt would be lost and the run go on."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    got: list[int] = []
    sigs = (signal.SIGINT, signal.SIGTERM)
    saved = {s: signal.getsignal(s) for s in sigs}
    for s in sigs:
        if saved[s] not in (signal.SIG_IGN, None):
            signal.signal(s, lambda signum, frame: got.append(signum))
    try:
        yield
    finally:
        for s in sigs:
            if saved[s] is not None:
                signal.signal(s, saved[s])
        for s in dict.fromkeys(got):
            signal.raise_signal(s)


def _warm_kernels(fn: Callable[[Any], Any]) -> None:
    """Load (on a cold cache: compile) the numba kernels that ``fn`` calls in this process before its
    workers run it, so that they inherit them (or find them in the disk cache) instead of each
    compiling the same kernels at the same time (:func:`musclesim.sim.warm.warm_up`: the paths ``fn``
    declares, each once per process). Imported here, not at the top: the executor itself needs no
    simulator."""
    from ..sim.warm import paths_of, warm_up

    warm_up(paths_of(fn))


class LocalExecutor(Executor):
    """Worker processes on this machine. Results are yielded as they complete.

    Before a batch is handed out, the numba kernels its task function calls are loaded (on a cold
    cache: compiled) in this process, each once (:func:`musclesim.sim.warm.warm_up`): forked workers
    inherit them, and workers already running find them in the disk cache.

    At most ``workers`` processes, and never more than a batch has tasks: the pool is made (or
    enlarged) by :meth:`map` for the batch it runs. Workers die with the parent process, and when
    :meth:`map` is left by an exception (Ctrl-C, SIGTERM, a failed task) the running ones are
    stopped at once rather than waited for."""

    def __init__(self, workers: int):
        self.workers = int(workers)
        # fork is fast and shares the already-loaded numba cache; it is the Linux default
        self._method = "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
        self._pool: cf.ProcessPoolExecutor | None = None
        self._size = 0

    def _pool_for(self, n_tasks: int) -> cf.ProcessPoolExecutor:
        size = max(1, min(self.workers, n_tasks))
        if self._pool is None or size > self._size:
            if self._pool is not None:
                self._pool.shutdown(wait=True)
            self._pool = cf.ProcessPoolExecutor(max_workers=size, mp_context=multiprocessing.get_context(self._method),
                                                initializer=_worker_init, initargs=(os.getpid(),))
            self._size = size
        return self._pool

    def map(self, fn, tasks):
        """:meth:`Executor.map` on the local worker processes."""
        if not tasks:
            return
        # before the fork; workers already running load the kernels from the disk cache. Outside the
        # deferred block: a cold compile takes minutes, and Ctrl-C during it stops the run at once
        _warm_kernels(fn)
        with _signals_deferred():  # the first submit forks the workers
            pool = self._pool_for(len(tasks))
            futures = {pool.submit(fn, args): key for key, args in tasks.items()}
        done = False
        try:
            for fut in cf.as_completed(futures):
                yield futures[fut], fut.result()
            done = True
        finally:
            if not done:  # no future is cancelled here: the pool's own thread fails them (_stop)
                self._stop()

    def _stop(self) -> None:
        """Stop the workers now (their tasks' results are not wanted any more).

        The workers are killed, then the pool is let find them dead: its manager thread fails every
        pending future (``BrokenProcessPool``; nobody waits for them) and closes the task pipe.
        Cancelling those futures from here first, as one might, races with that thread: in
        CPython 3.11 its ``set_exception`` on a cancelled future raises, the thread dies before
        it closes the task pipe, and the thread that feeds tasks into the pipe stays blocked in a
        write that no process reads -- the interpreter's exit, which joins that thread, hangs."""
        pool, self._pool, self._size = self._pool, None, 0
        if pool is None:
            return
        procs = list(getattr(pool, "_processes", {}).values())  # the stdlib keeps them here since 3.2
        for p in procs:
            with contextlib.suppress(Exception):
                p.kill()
        for p in procs:
            with contextlib.suppress(Exception):
                p.join(timeout=5)
        # A worker killed while it was sending a result leaves half a message in the result pipe, and
        # the pool's manager thread, already reading it, waits for the rest for ever: this process
        # holds the pipe's last open write end (the dead workers' copies closed with them). Closing
        # it turns that wait into an end of file, which the pool handles as a broken pool; without
        # it, shutdown (or the interpreter's exit, which joins the same thread) hangs -- seen as a
        # Ctrl-C that never returned in about 1 of 10 tries with two workers.
        with contextlib.suppress(Exception):
            pool._result_queue._writer.close()
        with contextlib.suppress(RuntimeError):  # interrupted before the pool's manager thread started
            pool.shutdown(wait=True)

    def close(self) -> None:
        """Shut the worker processes down."""
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def __exit__(self, exc_type, *exc: Any) -> None:
        if exc_type is not None:
            self._stop()
        self.close()

