"""Where tasks run: :mod:`.base` (the :class:`Executor` interface, the serial and local-process
engines, the errors), :mod:`.factory` (:func:`get_executor`), :mod:`.record` (:class:`TaskRecord`,
:func:`config_fingerprint`), :mod:`.threads` (:class:`ThreadExecutor`: worker threads) and
:mod:`.dask` (the Dask distributed engine, the optional extra, imported only when asked for).

``from musclesim.executor import get_executor, TaskRecord`` is the public path: the names of the
modules above are re-exported here.
"""

from .base import (DASK_INSTALL, EXECUTORS, ClusterLost, Executor, ExecutorError, LocalExecutor, SerialExecutor,
                   default_workers)
from .factory import check_address, check_available, get_executor
from .record import RecordError, TaskRecord, config_fingerprint
from .threads import ThreadExecutor

__all__ = ["Executor", "SerialExecutor", "LocalExecutor", "ThreadExecutor", "get_executor", "TaskRecord", "RecordError",
           "config_fingerprint", "default_workers", "EXECUTORS", "ExecutorError", "ClusterLost", "DASK_INSTALL",
           "check_available", "check_address"]
