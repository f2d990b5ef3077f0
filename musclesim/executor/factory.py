"""``get_executor``: the engine for ``--executor KIND --workers N [--address ...]``.

The Dask engine (:mod:`.dask`) is the optional extra ``musclesim[dask]``: it is imported inside
:func:`_dask_executor_class`, only when asked for, so that a missing extra becomes one line that says
how to install it (and ``--executor local`` never needs it).
"""

from __future__ import annotations

from .base import DASK_INSTALL, EXECUTORS, Executor, ExecutorError, LocalExecutor, SerialExecutor, default_workers

__all__ = ["get_executor", "check_available"]


def _dask_executor_class() -> type[Executor]:
    try:
        from .dask import DaskExecutor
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
