"""``get_executor``: the engine for ``--executor KIND --workers N [--address ...]``.

The Dask engine (:mod:`.dask`) is the optional extra ``musclesim[dask]``: it is imported inside
:func:`_dask_executor_class`, only when asked for, so that a missing extra becomes one line that says
how to install it (and ``--executor local`` never needs it).
"""

from __future__ import annotations

import json
import socket
from pathlib import Path
from urllib.parse import urlsplit

from .base import DASK_INSTALL, EXECUTORS, Executor, ExecutorError, LocalExecutor, SerialExecutor, default_workers

__all__ = ["get_executor", "check_available", "check_address"]

#: how long the up-front probe of a scheduler's port waits (a refused port answers at once)
PROBE_S = 5.0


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


def check_address(address: str) -> None:
    """Refuse a Dask ``--address`` that cannot be a scheduler, at once and before anything runs
    (``distributed`` would retry it for its whole timeout, 60 s): neither ``SCHEME://HOST:PORT`` nor
    an existing scheduler file, an unknown host, or a port where nothing listens (connection refused;
    a probe of at most :data:`PROBE_S` s)."""
    a = str(address)
    if "://" not in a:
        p = Path(a)
        if not p.is_file():
            if a.endswith(".json") or "/" in a:
                raise ExecutorError(f"--address {a}: no such scheduler file; give the file written by "
                                    f"'dask scheduler --scheduler-file FILE' or the scheduler's tcp://HOST:PORT")
            raise ExecutorError(f"--address {a}: not a scheduler address (tcp://HOST:PORT, as 'dask scheduler' "
                                f"prints it) nor an existing scheduler file")
        try:
            a = str(json.loads(p.read_text(encoding="utf-8"))["address"])
        except (OSError, ValueError, KeyError, TypeError):
            return  # the engine says what is wrong with the file
    parts = urlsplit(a)
    if parts.scheme not in ("tcp", "tls"):
        return  # inproc://, ucx://, ws://: left to distributed
    try:
        host, port = parts.hostname, parts.port
    except ValueError:
        host, port = None, None
    if not host or port is None:
        raise ExecutorError(f"--address {address}: give the scheduler's {parts.scheme}://HOST:PORT (host and port)")
    try:
        with socket.create_connection((host, port), timeout=PROBE_S):
            pass
    except ConnectionRefusedError:
        raise ExecutorError(f"--address {address}: nothing listens at {host}:{port} (connection refused); start "
                            f"the scheduler with 'dask scheduler' and give the address it prints") from None
    except socket.gaierror as exc:
        raise ExecutorError(f"--address {address}: unknown host {host!r} ({exc.strerror or exc})") from None
    except OSError:
        return  # slow or filtered: the engine waits for it with its own timeout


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
