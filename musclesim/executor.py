"""One executor interface for every parallel piece (Exp 2 searches, Exp 3 optimisation and
sweeps, wrist fits), and the resumable record of finished tasks.

An executor runs *tasks*: a picklable, module-level function applied to picklable arguments. The
result of a task must depend only on its arguments (seeds travel inside the arguments, one per
task, never one per worker), so that 1 worker, N workers or a cluster give identical results.

    from musclesim.executor import get_executor, TaskRecord
    with get_executor(workers=4) as ex:
        for key, result in ex.map(simulate_one, {"huxley/r1/0.125": args1, ...}):
            record.add(key, result)      # JSON-able results, appended as they finish

``get_executor("local", workers=N)`` uses worker processes (``N = 1`` runs in this process);
``get_executor("dask", address="tcp://HOST:8786")`` runs the same tasks on a Dask distributed
cluster (:mod:`musclesim.executor_dask`; the optional extra ``pip install 'musclesim[dask]'``, imported
only when asked for). The engine decides nothing about results: it only decides where tasks run.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import hashlib
import json
import multiprocessing
import os
import signal
import threading
from pathlib import Path
from typing import Any, Callable, Iterator, Mapping

from .io import UserError

__all__ = ["Executor", "SerialExecutor", "LocalExecutor", "get_executor", "TaskRecord", "config_fingerprint",
           "default_workers", "EXECUTORS", "ExecutorError", "ClusterLost", "DASK_INSTALL", "check_available"]

#: the engines ``--executor`` accepts; "local" needs nothing beyond musclesim itself
EXECUTORS = ("local", "dask")
CONFIG_KEY = "__config__"  # the record entry that holds the configuration fingerprint
OPTIONS_KEY = "__options__"  # the options that gave it (for the message when they differ)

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
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=1)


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


class LocalExecutor(Executor):
    """Worker processes on this machine. Results are yielded as they complete.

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
        if not tasks:
            return
        with _signals_deferred():  # the first submit forks the workers
            pool = self._pool_for(len(tasks))
            futures = {pool.submit(fn, args): key for key, args in tasks.items()}
        done = False
        try:
            for fut in cf.as_completed(futures):
                yield futures[fut], fut.result()
            done = True
        finally:
            for fut in futures:
                fut.cancel()
            if not done:
                self._stop()

    def _stop(self) -> None:
        """Stop the workers now (their tasks' results are not wanted any more)."""
        pool, self._pool, self._size = self._pool, None, 0
        if pool is None:
            return
        procs = list(getattr(pool, "_processes", {}).values())  # the stdlib keeps them here since 3.2
        for p in procs:
            with contextlib.suppress(Exception):
                p.kill()
        with contextlib.suppress(RuntimeError):  # interrupted before the pool's manager thread started
            pool.shutdown(wait=True, cancel_futures=True)
        for p in procs:
            with contextlib.suppress(Exception):
                p.join(timeout=5)

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def __exit__(self, exc_type, *exc: Any) -> None:
        if exc_type is not None:
            self._stop()
        self.close()


def _dask_executor_class() -> type[Executor]:
    try:
        from .executor_dask import DaskExecutor
    except ImportError as exc:
        if (exc.name or "").startswith("musclesim"):
            raise  # a bug of ours, not a missing extra
        raise ExecutorError(f"--executor dask needs Dask distributed, which is not installed here "
                            f"(cannot import {exc.name or 'distributed'}); install it with: {DASK_INSTALL}") from None
    return DaskExecutor


def check_available(kind: str) -> None:
    """Raise :class:`ExecutorError` (saying how to install it) if engine ``kind`` cannot be imported;
    the command line calls it before anything runs."""
    if kind == "dask":
        _dask_executor_class()


def get_executor(kind: str = "local", *, workers: int | None = None, address: str | None = None,
                 timeout_s: float = 60.0) -> Executor:
    """The executor for ``--executor KIND --workers N [--address ...]``.

    ``local``: ``workers`` processes on this machine (default: all cores; 1 runs in this process);
    ``address`` must be ``None``. ``dask``: the Dask scheduler at ``address`` (``tcp://HOST:PORT``
    or the path of a ``--scheduler-file``); ``workers`` is how many Dask workers must have joined
    before tasks are sent (default 1), waited for at most ``timeout_s`` seconds. Raises
    :class:`ValueError` for a bad ``kind``/``workers`` and :class:`ExecutorError` when the engine
    cannot start (missing extra, unreachable scheduler)."""
    if kind not in EXECUTORS:
        raise ValueError(f"unknown executor {kind!r}; available: {', '.join(EXECUTORS)}")
    if workers is not None and int(workers) < 1:
        raise ValueError(f"--workers {workers}: must be >= 1")
    if kind == "dask":
        if not address:
            raise ExecutorError("--executor dask needs --address tcp://HOST:PORT of a running Dask scheduler "
                                "(start one with 'dask scheduler'; see README, 'Running sweeps on a cluster')")
        return _dask_executor_class()(address, min_workers=1 if workers is None else int(workers), timeout_s=timeout_s)
    if address is not None:
        raise ExecutorError(f"--address {address}: only --executor dask connects to a cluster; "
                            f"add --executor dask or drop --address")
    n = default_workers() if workers is None else int(workers)
    if n == 1:
        return SerialExecutor()
    return LocalExecutor(n)


def config_fingerprint(config: Any, files: tuple[str | os.PathLike, ...] = ()) -> str:
    """What :meth:`TaskRecord.bind_config` compares: the first 16 hex digits of the SHA-256 of
    ``config`` as key-sorted JSON, followed by the bytes of each of ``files`` (e.g. the input data)."""
    h = hashlib.sha256(json.dumps(config, sort_keys=True, default=str).encode())
    for f in files:
        with open(f, "rb") as fh:
            for chunk in iter(lambda: fh.read(1 << 20), b""):
                h.update(chunk)
    return h.hexdigest()[:16]


class TaskRecord:
    """Append-only record of finished tasks: one JSON line ``{"key": ..., "result": ...}`` each.

    Every line is flushed and fsync'ed as it is written, so a run killed at any moment keeps every
    task that finished; a torn last line (killed mid-write) is ignored on reading. Reopening the
    same file resumes: :meth:`done` holds everything recorded so far and nothing is redone.
    """

    def __init__(self, path: str | os.PathLike):
        self.path = Path(path)
        self._done: dict[str, Any] = {}
        if self.path.exists():
            with self.path.open("r", encoding="utf-8") as fh:
                for line in fh:
                    try:
                        row = json.loads(line)
                    except json.JSONDecodeError:
                        continue  # torn last line of a killed run
                    if isinstance(row, dict) and "key" in row:
                        self._done[str(row["key"])] = row.get("result")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        torn = self.path.exists() and self.path.stat().st_size > 0 and not self.path.read_bytes().endswith(b"\n")
        self._fh = self.path.open("a", encoding="utf-8")
        if torn:  # end the torn line so the next record starts on a line of its own
            self._fh.write("\n")

    @property
    def done(self) -> dict[str, Any]:
        return dict(self._done)

    def __contains__(self, key: str) -> bool:
        return key in self._done

    def __len__(self) -> int:
        return len(self._done)

    def add(self, key: str, result: Any) -> None:
        if key in self._done:
            return
        self._fh.write(json.dumps({"key": key, "result": result}, separators=(",", ":")) + "\n")
        self._fh.flush()
        os.fsync(self._fh.fileno())
        self._done[key] = result

    def bind_config(self, fingerprint: str, what: str, *, options: str | None = None) -> None:
        """Tie the record to a configuration: a record made with another fingerprint is refused
        (a user error naming ``what`` -- e.g. "configuration of exp2a.toml" -- and both
        fingerprints), so ``--resume`` never mixes results of two set-ups. ``options``: the
        command-line options that reproduce the configuration (e.g. ``--starts 1 --seed 0``); kept
        in the record so that a refusal can say which options the stopped run had."""
        old = self._done.get(CONFIG_KEY)
        if old is not None and old != fingerprint:
            from .io import UserError
            n = len([k for k in self._done if not k.startswith("__")])
            used = self._done.get(OPTIONS_KEY)
            how = (f"resume with the options of the stopped run ({used})" if used else
                   "resume with the options of the stopped run")
            raise UserError(f"--resume: the record {self.path} was made with another {what} "
                            f"(fingerprint {old}, now {fingerprint}); {how}, or rerun without --resume, which "
                            f"discards the {n} recorded task(s)")
        self.add(CONFIG_KEY, fingerprint)
        if options is not None:
            self.add(OPTIONS_KEY, options)

    def close(self) -> None:
        if not self._fh.closed:
            self._fh.close()

    def __enter__(self) -> "TaskRecord":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()
