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
other engines (Dask, Ray) plug in behind the same ``map`` (issue: sweeps beyond one machine).
"""

from __future__ import annotations

import concurrent.futures as cf
import json
import multiprocessing
import os
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator, Mapping

__all__ = ["Executor", "SerialExecutor", "LocalExecutor", "get_executor", "TaskRecord", "default_workers",
           "EXECUTORS"]

EXECUTORS = ("local",)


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


class LocalExecutor(Executor):
    """Worker processes on this machine. Results are yielded as they complete."""

    def __init__(self, workers: int):
        self.workers = int(workers)
        # fork is fast and shares the already-loaded numba cache; it is the Linux default
        method = "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
        self._pool = cf.ProcessPoolExecutor(max_workers=self.workers,
                                            mp_context=multiprocessing.get_context(method))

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


def get_executor(kind: str = "local", *, workers: int | None = None, address: str | None = None) -> Executor:
    """The executor for ``--executor KIND --workers N [--address ...]``."""
    if kind not in EXECUTORS:
        raise ValueError(f"unknown executor {kind!r}; available: {', '.join(EXECUTORS)}")
    n = default_workers() if workers is None else int(workers)
    if n < 1:
        raise ValueError(f"--workers {n}: must be >= 1")
    if n == 1:
        return SerialExecutor()
    return LocalExecutor(n)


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

    def close(self) -> None:
        if not self._fh.closed:
            self._fh.close()

    def __enter__(self) -> "TaskRecord":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()
