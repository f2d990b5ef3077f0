"""What every musclesim plugin's Python callbacks share below :mod:`.plugin`: the raw readers of an
``mjModel`` given by address, the error message the compiled callbacks hand to ``mju_error``, and
the ``plugin_data`` block an instance's ``init`` installs (with the compiled entry points it needs).

:mod:`.plugin` (the muscles, the passive torques, registration) and :mod:`.plugin_sensor` both build
on it; neither imports the other's internals.
"""

from __future__ import annotations

import ctypes
import threading

import numpy as np

from . import plugin_abi as abi
from . import plugin_native as P

__all__ = ["ConfigError", "MSG", "fail", "i32_array", "count", "name_at", "actuator_name", "install",
           "ensure_entry_points"]


class ConfigError(Exception):
    """A plugin's config is wrong: the message (one line) fails the compile or the ``MjData``.
    ``index``: the value (0-based) of a per-actuator config key that is wrong, where one is, so that
    the message names that actuator."""

    def __init__(self, message: str, index: int | None = None):
        super().__init__(message)
        self.index = index


#: the message buffer the compiled callbacks pass to ``mju_error`` when a Python callback returns -1
MSG = ctypes.create_string_buffer(4096)
_LOCK = threading.Lock()
_ENTRY = [False]
_LIBC = ctypes.CDLL(None)
_LIBC.malloc.restype = ctypes.c_void_p
_LIBC.malloc.argtypes = [ctypes.c_size_t]


def fail(text: str) -> int:
    """Put ``text`` in :data:`MSG` (``%`` escaped: ``mju_error`` formats it) and return -1."""
    MSG.value = text.replace("%", "%%").encode("utf-8", "replace")[:4000]
    return -1


def count(m: int, name: str) -> int:
    """``mjModel.<name>`` (a size such as ``nu``) of the model at address ``m``."""
    return ctypes.c_int64.from_address(m + abi.offsets()[f"mjModel.{name}"]).value


def i32_array(base: int, off: int, n: int) -> np.ndarray:
    """The int32[n] array whose pointer sits at ``base + off`` (a view, no copy)."""
    ptr = ctypes.c_void_p.from_address(base + off).value
    return np.ctypeslib.as_array((ctypes.c_int * n).from_address(ptr)) if ptr and n else np.zeros(0, np.int32)


def name_at(m: int, adr_field: str, n_field: str, i: int) -> str:
    """The name of object ``i`` (``adr_field`` e.g. ``name_actuatoradr``, ``n_field`` its count, ``nu``);
    "" when it has none (or the names are not there yet, during a compile)."""
    try:
        o = abi.offsets()
        adr = int(i32_array(m, o[f"mjModel.{adr_field}"], count(m, n_field))[i])
        names = ctypes.c_void_p.from_address(m + o["mjModel.names"]).value
        return ctypes.string_at(names + adr).decode("utf-8", "replace") if names else ""
    except Exception:
        return ""


def actuator_name(m: int, act: int) -> str:
    """``'name'`` of actuator ``act`` (quoted), or ``#act`` for one without a name."""
    name = name_at(m, "name_actuatoradr", "nu", act)
    return f"'{name}'" if name else f"#{act}"


def ensure_entry_points() -> None:
    """Point the compiled callbacks at the kernels' ``compute`` / ``advance`` (loads them once)."""
    if not _ENTRY[0]:
        with _LOCK:
            if not _ENTRY[0]:
                from . import plugin_step
                compute, advance = plugin_step.entry_points()
                P.CONSTS[P.C_COMPUTE] = compute
                P.CONSTS[P.C_ADVANCE] = advance
                _ENTRY[0] = True


def install(d: int, instance: int, buf: np.ndarray) -> int:
    """Copy ``buf`` into a malloc'd block and hang it on ``d->plugin_data[instance]``."""
    ensure_entry_points()
    ptr = _LIBC.malloc(buf.nbytes)
    if not ptr:
        raise ConfigError(f"out of memory ({buf.nbytes} bytes)")
    ctypes.memmove(ptr, buf.ctypes.data, buf.nbytes)
    pdata = ctypes.c_void_p.from_address(d + abi.offsets()["mjData.plugin_data"]).value
    ctypes.c_uint64.from_address(pdata + 8 * instance).value = ptr
    return 0
