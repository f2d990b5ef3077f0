"""The Dask distributed engine behind :class:`musclesim.executor.Executor` (``--executor dask``).

Imported only when asked for (``get_executor("dask", address=...)``); needs the optional extra
``pip install 'musclesim[dask]'``. The client runs here; tasks run on the workers of an existing
Dask scheduler (``dask scheduler`` / ``dask worker``, dask-jobqueue's ``SLURMCluster``, ...).

What travels with a task: the function *by reference* (its module and name: the same musclesim
must be installed on every worker, with its models/ and scenarios/) and its arguments, pickled.
What comes back: the task's result, pickled. Nothing else: no files, no environment variables;
a task that writes a file writes it on the worker's disk (a folder every machine shares, or none).

Faults: a worker that dies mid-task has its task rerun on another worker by the scheduler (the
client sees one result per task whichever worker produced it); the scheduler gives a task up
after ``distributed.scheduler.allowed-failures`` (default 3) workers died running it. A client
that loses its scheduler raises :class:`~musclesim.executor.ClusterLost`; what had finished is in
the caller's :class:`~musclesim.executor.TaskRecord`.
"""

from __future__ import annotations

import hashlib
import logging
import os
import threading
import time
import uuid
from pathlib import Path
from typing import Any, Callable, Iterator, Mapping

import distributed  # the optional extra: musclesim.executor turns its absence into an install hint
from threadpoolctl import threadpool_limits

from .. import resources
from .base import TASK_BLAS_THREADS, ClusterLost, Executor, ExecutorError

__all__ = ["DaskExecutor", "NoWorkers", "worker_versions", "package_fingerprint"]

#: packages whose versions decide a simulation's numbers: client and every worker must agree
_VERSIONED = ("musclesim", "mujoco", "numba", "numpy", "scipy")

#: one musclesim task at a time per worker process: a simulation installs MuJoCo's process-global
#: control callback and caches built models per process, so two threads of one worker must not
#: step simulations at once. Workers should be started with ``--nthreads 1`` (README).
_ONE_AT_A_TIME = threading.Lock()


class _Args:
    """Holds a task's arguments so Dask passes them through untouched (it would otherwise walk
    tuples, lists and dicts looking for futures and tasks)."""

    __slots__ = ("value",)

    def __init__(self, value: Any):
        self.value = value

    def __getstate__(self):
        return self.value

    def __setstate__(self, value):
        self.value = value


class _Task:
    """``fn(args)`` on a worker, serialised per process by :data:`_ONE_AT_A_TIME`."""

    __slots__ = ("fn",)

    def __init__(self, fn: Callable[[Any], Any]):
        self.fn = fn

    def __getstate__(self):
        return self.fn

    def __setstate__(self, fn):
        self.fn = fn

    def __call__(self, boxed: _Args) -> Any:
        with _ONE_AT_A_TIME, threadpool_limits(limits=TASK_BLAS_THREADS):  # as the local engines: same numbers
            return self.fn(boxed.value)


def package_fingerprint() -> str:
    """SHA-256 (16 hex digits) of musclesim's installed files: its code, models/ and scenarios/
    (what a worker reads when it builds a simulation), without caches."""


    h = hashlib.sha256()
    code = Path(__file__).resolve().parent
    for what, root, pattern in (("code", code, "*.py"), ("models", resources.models_dir(), "*"),
                                ("scenarios", resources.scenarios_dir(), "*")):
        for f in sorted(root.rglob(pattern)):
            if not f.is_file() or "__pycache__" in f.parts or f.suffix in (".pyc", ".nbi", ".nbc"):
                continue
            h.update(f"{what}:{f.relative_to(root).as_posix()}\0".encode())
            h.update(f.read_bytes())
    return h.hexdigest()[:16]


def worker_versions() -> dict[str, str]:
    """Versions of :data:`_VERSIONED` and the musclesim :func:`package_fingerprint` in this process
    (run on every worker at connect)."""
    out = resources.package_versions(_VERSIONED, python=False)
    out["musclesim files"] = package_fingerprint()
    return out


class NoWorkers(ClusterLost):
    """Every Dask worker left (killed, or its allocation ended) while a batch waited: the batch is
    given up after ``no_worker_s`` seconds, the finished tasks are in the caller's record."""


class DaskExecutor(Executor):
    """Tasks on the Dask scheduler at ``address``; results are yielded as tasks finish.

    ``address``: ``tcp://HOST:PORT`` (what ``dask scheduler`` prints) or the path of the JSON file
    written by ``dask scheduler --scheduler-file FILE``. ``min_workers``: wait until that many
    workers have joined, at most ``timeout_s`` seconds (also the limit for reaching the scheduler).
    :attr:`workers` is the number of worker processes when connected."""

    #: a batch with no worker connected for this long is given up (:class:`NoWorkers`); __init__ sets it
    no_worker_s: float = 60.0

    def __init__(self, address: str, *, min_workers: int = 1, timeout_s: float = 60.0,
                 no_worker_s: float | None = None):
        self.address = str(address)
        self.no_worker_s = float(no_worker_s if no_worker_s is not None else
                                 os.environ.get("MUSCLESIM_DASK_NO_WORKER_S", timeout_s))
        as_file = "://" not in self.address and Path(self.address).is_file()
        if "://" not in self.address and not as_file and (self.address.endswith(".json") or "/" in self.address):
            raise ExecutorError(f"--address {self.address}: no such scheduler file; give the file written by "
                                f"'dask scheduler --scheduler-file FILE' or the scheduler's tcp://HOST:PORT")
        self._quiet = _QuietClientLogs()
        try:
            if as_file:
                self._client = distributed.Client(scheduler_file=self.address, timeout=timeout_s,
                                                  set_as_default=False)
            else:
                self._client = distributed.Client(self.address, timeout=timeout_s, set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:
            self._quiet.restore()
            what = "scheduler file" if as_file else "address"
            raise ExecutorError(f"--address {self.address}: cannot reach a Dask scheduler at this {what} within "
                                f"{timeout_s:g} s ({type(exc).__name__}: {_first_line(exc)}); start one with "
                                f"'dask scheduler' and give the address it prints") from None
        try:
            try:
                self._client.wait_for_workers(min_workers, timeout=timeout_s)
            except (TimeoutError, distributed.TimeoutError):
                n = len(self._client.scheduler_info().get("workers", {}))
                raise ExecutorError(f"--address {self.address}: {n} of the {min_workers} Dask worker(s) asked for "
                                    f"(--workers) joined within {timeout_s:g} s; start workers with 'dask worker "
                                    f"{self.address} --nthreads 1' or ask for fewer") from None
            self._check_workers()
        except BaseException:
            self.close()
            raise

    # ---- connect-time checks ----------------------------------------------------------------------
    def _check_workers(self) -> None:
        info = self._client.scheduler_info()
        workers = info.get("workers", {})
        self.workers = max(1, len(workers))
        self.threads = sum(int(w.get("nthreads", 1)) for w in workers.values())
        here = worker_versions()
        there: dict[str, dict[str, str]] = {}
        for where, ask in (("the scheduler", self._client.run_on_scheduler), ("a worker", self._client.run)):
            try:
                got = ask(worker_versions)
            except Exception as exc:  # musclesim missing there: the function cannot even be unpickled
                raise ExecutorError(f"--address {self.address}: {where} of the Dask cluster cannot run musclesim "
                                    f"({type(exc).__name__}: {_first_line(exc)}); install the same musclesim "
                                    f"({here['musclesim']}) where the scheduler and every worker run: pip install "
                                    f"'musclesim[dask]'") from None
            there.update({"scheduler": got} if where == "the scheduler" else got)
        for addr, versions in sorted(there.items()):
            differ = [f"{k} {versions.get(k)} (here {v})" for k, v in here.items() if versions.get(k) != v]
            if differ:
                raise ExecutorError(f"--address {self.address}: {addr} has {', '.join(differ)}; results must "
                                    f"not depend on which worker ran a task: install the same musclesim and "
                                    f"versions on every worker (and restart workers after changing them)")

    # ---- Executor ---------------------------------------------------------------------------------
    def map(self, fn: Callable[[Any], Any], tasks: Mapping[str, Any]) -> Iterator[tuple[str, Any]]:
        """:meth:`~musclesim.executor.base.Executor.map` on the Dask cluster."""
        if not tasks:
            return
        batch = uuid.uuid4().hex[:8]
        name = getattr(fn, "__name__", "task")
        task = _Task(fn)
        try:
            futures = {self._client.submit(task, _Args(args), key=f"{name}-{key}-{batch}", pure=False): key
                       for key, args in tasks.items()}
        except (OSError, distributed.CancelledError) as exc:
            raise self._lost(len(tasks), len(tasks), exc) from None
        pending = set(futures)
        stop = threading.Event()
        starved: list[float] = []
        watch = threading.Thread(target=self._watch_workers, args=(futures, stop, starved), daemon=True,
                                 name="musclesim-dask-workers")
        watch.start()
        try:
            for fut in distributed.as_completed(list(futures), loop=self._client.loop):
                pending.discard(fut)
                if fut.status == "cancelled" and starved:
                    raise NoWorkers(f"no Dask worker was connected to the scheduler at {self.address} for "
                                    f"{starved[0]:g} s, with {len(pending) + 1} of {len(tasks)} tasks of the batch "
                                    f"unfinished; start workers ('dask worker {self.address} --nthreads 1')")
                if fut.status == "cancelled":
                    raise self._lost(len(pending) + 1, len(tasks), None)
                try:
                    result = fut.result()
                except distributed.KilledWorker as exc:
                    raise ExecutorError(f"task {futures[fut]!r} was given up after the Dask workers running it "
                                        f"died ({_first_line(exc)}); are the workers out of memory or crashing?") from None
                except (distributed.CancelledError, OSError) as exc:  # OSError: CommClosedError & co.
                    raise self._lost(len(pending) + 1, len(tasks), exc) from None
                yield futures[fut], result
        except OSError as exc:  # the connection dropped while waiting for the next result
            raise self._lost(len(pending), len(tasks), exc) from None
        finally:
            stop.set()
            if pending:
                try:
                    self._client.cancel(list(pending))
                except Exception:  # the scheduler is gone: nothing left to cancel
                    pass

    def _watch_workers(self, futures: Mapping[Any, str], stop: threading.Event, starved: list[float]) -> None:
        """While a batch runs: when no worker has been connected for :attr:`no_worker_s` seconds (the
        last one was killed, the allocation ended), cancel the batch, so that :meth:`map` stops with
        one line instead of waiting forever for a worker that will not come."""
        since = None
        while not stop.wait(min(1.0, self.no_worker_s / 4)):
            try:
                n = len(self._client.nthreads())
            except Exception:  # the scheduler is gone: map() reports that itself
                return
            if n:
                since = None
                continue
            since = time.monotonic() if since is None else since
            if time.monotonic() - since >= self.no_worker_s:
                starved.append(self.no_worker_s)
                try:
                    self._client.cancel(list(futures))
                except Exception:
                    pass
                return

    def _lost(self, unfinished: int, total: int, exc: BaseException | None) -> ClusterLost:
        why = f" ({_first_line(exc)})" if exc is not None and str(exc) else ""
        return ClusterLost(f"lost the Dask scheduler at {self.address} with {unfinished} of {total} tasks of the "
                           f"batch unfinished{why}")

    def close(self) -> None:
        """Close the connection to the Dask cluster."""
        client = getattr(self, "_client", None)
        if client is not None:
            try:
                client.close(timeout=10)
            except Exception:  # closing a client whose scheduler died: nothing to tidy
                pass
            self._client = None
        self._quiet.restore()


class _QuietClientLogs:
    """While an executor is open, Dask's client-side loggers are silenced: losing the scheduler
    would otherwise print a page of reconnect attempts and tracebacks, where :class:`ClusterLost`
    says it in one line. Errors of the tasks themselves still reach the caller as exceptions."""

    _NAMES = ("distributed.client", "distributed.core", "distributed.comm", "distributed.batched")

    def __init__(self):
        self._saved = {n: logging.getLogger(n).level for n in self._NAMES}
        for n in self._NAMES:
            logging.getLogger(n).setLevel(logging.CRITICAL)

    def restore(self) -> None:
        for n, level in self._saved.items():
            logging.getLogger(n).setLevel(level)
        self._saved = {}


def _first_line(exc: BaseException | None) -> str:
    text = str(exc) if exc is not None else ""
    return text.strip().splitlines()[0] if text.strip() else type(exc).__name__
