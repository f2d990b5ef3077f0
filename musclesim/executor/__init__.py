"""Where tasks run: :mod:`.base` (the :class:`Executor` interface, the serial and local-process
engines, the errors, :class:`TaskRecord` and :func:`config_fingerprint`) and :mod:`.dask` (the Dask
distributed engine, the optional extra, imported only when asked for).

``from musclesim.executor import get_executor, TaskRecord`` keeps working: the names of
:mod:`.base` are re-exported here.
"""

from .base import (DASK_INSTALL, EXECUTORS, ClusterLost, Executor, ExecutorError, LocalExecutor, SerialExecutor,
                   TaskRecord, check_available, config_fingerprint, default_workers, get_executor)

__all__ = ["Executor", "SerialExecutor", "LocalExecutor", "get_executor", "TaskRecord", "config_fingerprint",
           "default_workers", "EXECUTORS", "ExecutorError", "ClusterLost", "DASK_INSTALL", "check_available"]
