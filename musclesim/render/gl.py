"""Choosing the OpenGL backend for offscreen rendering: EGL on headless machines.

MuJoCo's Python package reads ``MUJOCO_GL`` once, when ``mujoco`` is first imported, to pick the
class behind ``mujoco.Renderer``. On a machine without a display the default (GLFW) cannot open a
window, so headless rendering needs ``MUJOCO_GL=egl`` (a GPU's EGL, or Mesa's software EGL) or
``osmesa``. Two pieces handle that:

* :func:`configure` sets ``MUJOCO_GL=egl`` when there is no ``DISPLAY``/``WAYLAND_DISPLAY`` and the
  user has not chosen a backend. It only helps if it runs before ``mujoco`` is imported, so the
  command line calls it first thing (``musclesim.cli.main``); it never overrides the user's choice.
* :func:`configure_dm_control` does the same for dm_control, which picks *its* backend when
  ``dm_control._render`` is first imported (``from musclesim import envs`` imports it): with
  ``MUJOCO_GL`` unset it tries GLFW first, which prints GLFW's "DISPLAY environment variable is
  missing" warning on a headless machine. It sets ``egl`` (or ``osmesa``) only when that library is
  installed, so that dm_control's import cannot fail because of it.
* :func:`open_context` does not depend on that having worked: it imports the backend's
  ``GLContext`` class itself (``mujoco.egl``, ``mujoco.osmesa``, ``mujoco.glfw``) and tries the
  candidates of :func:`candidates` in order. When none works it raises :class:`GLBackendError`,
  which lists every backend tried, why it failed and what to install.

Backend order: ``MUJOCO_GL`` if the user set it (only that one); otherwise with a display
``glfw, egl, osmesa``, without one ``egl, osmesa``.
"""

from __future__ import annotations

import contextlib
import ctypes.util
import importlib
import os
import sys
import warnings
from dataclasses import dataclass
from typing import Any, Iterator, Mapping, Sequence

from musclesim.io import UserError

__all__ = ["BACKENDS", "GLBackendError", "configure", "configure_dm_control", "candidates", "open_context", "available",
           "has_display", "check_platform"]

#: backend name -> (module whose ``GLContext`` it is, what to install when it fails)
BACKENDS: dict[str, tuple[str, str]] = {
    "egl": ("mujoco.egl", "an EGL driver: on Debian/Ubuntu 'apt-get install libegl1 libgl1-mesa-dri' "
                          "(Mesa software EGL, CPU) or the NVIDIA driver (GPU); and 'pip install PyOpenGL'"),
    "osmesa": ("mujoco.osmesa", "OSMesa: 'apt-get install libosmesa6'; and 'pip install PyOpenGL'"),
    "glfw": ("mujoco.glfw", "a display (DISPLAY set, an X or Wayland server) and 'pip install glfw PyOpenGL'"),
}
_ALIASES = {"glx": "glfw", "enable": "glfw", "enabled": "glfw", "on": "glfw", "true": "glfw", "1": "glfw"}
_OFF = ("disable", "disabled", "off", "false", "0")


#: a MUJOCO_GL value that is no backend, set aside by configure() (None: none was)
_INVALID: str | None = None


class GLBackendError(UserError):
    """No OpenGL backend could create an offscreen context. The message lists each one tried."""


def has_display() -> bool:
    """Whether a display (X11 or Wayland) is available."""
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def _invalid() -> str | None:
    """The user's MUJOCO_GL that mujoco does not know, removed from the environment by :func:`configure`
    or by ``import musclesim`` (which imports mujoco first); None if there was none."""
    import musclesim

    return _INVALID if _INVALID is not None else getattr(musclesim, "_INVALID_MUJOCO_GL", None)


def configure() -> str | None:
    """Set ``MUJOCO_GL=egl`` if no display is set and the user chose no backend; returns the value
    set, or None when nothing was changed (the user's choice, a display, or ``mujoco`` already
    imported, where setting it would no longer matter)."""
    global _INVALID
    chosen = os.environ.get("MUJOCO_GL", "").strip().lower()
    if chosen and chosen not in BACKENDS and chosen not in _ALIASES and chosen not in _OFF \
            and "mujoco" not in sys.modules:
        # `import mujoco` raises on a value it does not know, and every command imports it: keep the
        # value for the renderer to refuse (candidates()), so that commands that do not render work
        _INVALID = os.environ.pop("MUJOCO_GL")
    if "MUJOCO_GL" in os.environ or has_display() or "mujoco" in sys.modules:
        return None
    os.environ["MUJOCO_GL"] = "egl"
    return "egl"


def configure_dm_control() -> str | None:
    """Before ``dm_control`` is imported: on a headless machine with no ``MUJOCO_GL`` choice, set
    ``MUJOCO_GL`` to the first of ``egl``, ``osmesa`` whose library is installed. Returns the value
    set, or None when nothing was changed (the user's choice, a display, dm_control's backend
    already chosen, or neither library found)."""
    if "MUJOCO_GL" in os.environ or has_display() or "dm_control._render" in sys.modules:
        return None
    for backend, library in (("egl", "EGL"), ("osmesa", "OSMesa")):
        if ctypes.util.find_library(library):
            os.environ["MUJOCO_GL"] = backend
            return backend
    return None


#: the variables the backend choice sets: ours, and the one dm_control's EGL/OSMesa renderer sets
#: for PyOpenGL (which reads it once, when OpenGL is first imported)
_GL_VARIABLES = ("MUJOCO_GL", "PYOPENGL_PLATFORM")


@contextlib.contextmanager
def dm_control_backend() -> Iterator[str | None]:
    """``with dm_control_backend(): import dm_control...``: :func:`configure_dm_control` for the
    block only (the import in which dm_control, PyOpenGL and ``mujoco`` pick their backend, each
    once), then the variables of :data:`_GL_VARIABLES` that were unset before and set in the block
    are removed again: the caller's environment, and that of the processes it starts, is left as it
    was. Yields the backend chosen (or None: nothing was changed)."""
    unset = [k for k in _GL_VARIABLES if k not in os.environ]
    chosen = configure_dm_control()
    try:
        yield chosen
    finally:
        if chosen is not None:
            for k in unset:
                os.environ.pop(k, None)


def candidates(env: dict[str, str] | None = None) -> list[str]:
    """Backends to try, in order (see the module docstring)."""
    if env is None and _invalid() is not None:  # the user's MUJOCO_GL that mujoco does not know (configure())
        return [_invalid()]
    env = os.environ if env is None else env
    chosen = env.get("MUJOCO_GL", "").strip().lower()
    if chosen in _OFF:
        return []
    if chosen:
        return [_ALIASES.get(chosen, chosen)]
    display = bool(env.get("DISPLAY") or env.get("WAYLAND_DISPLAY"))
    return ["glfw", "egl", "osmesa"] if display else ["egl", "osmesa"]


@dataclass
class _Tried:
    backend: str
    error: str


def check_platform(env: Mapping[str, str] | None = None) -> None:
    """:class:`GLBackendError` when ``PYOPENGL_PLATFORM`` names another platform than the
    ``MUJOCO_GL`` backend (``egl``/``osmesa``): PyOpenGL would load one library and MuJoCo's context
    the other, and importing dm_control fails with an ImportError. Checked before anything that
    renders imports dm_control (``musclesim render``, ``run --video``); likewise ``MUJOCO_GL=glfw``
    without a display."""
    env = os.environ if env is None else env
    chosen = env.get("MUJOCO_GL", "").strip().lower()
    platform = env.get("PYOPENGL_PLATFORM", "").strip().lower()
    if _ALIASES.get(chosen, chosen) == "glfw" and not has_display():  # dm_control would warn at import
        open_context(1, 1, backends=["glfw"])  # raises the GLBackendError that says why and what to do
    if chosen in ("egl", "osmesa") and platform and platform != chosen:
        raise GLBackendError(f"PYOPENGL_PLATFORM={platform!r} and MUJOCO_GL={chosen!r} disagree: PyOpenGL would "
                             f"load {platform} while MuJoCo renders with {chosen}; unset PYOPENGL_PLATFORM (or set "
                             f"both to the same backend)")


def _create(backend: str, width: int, height: int) -> Any:
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r} (MuJoCo on Linux knows: {', '.join(BACKENDS)})")
    if backend == "glfw" and not has_display():  # else glfw warns, makes no window, and MuJoCo aborts later
        raise RuntimeError("GLFW renders into a window and needs a display, but DISPLAY and WAYLAND_DISPLAY are "
                           "not set (on a headless machine use MUJOCO_GL=egl or osmesa)")
    module = importlib.import_module(BACKENDS[backend][0])
    if backend == "egl":
        _share_dm_control_display(module)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # glfw reports its failures as warnings and returns no window
        ctx = _quiet_context_class(module.GLContext)(width, height)
    if getattr(ctx, "_context", True) is None:
        raise RuntimeError(f"{backend} created no OpenGL context")
    ctx.make_current()
    return ctx


def _quiet_context_class(cls: type) -> type:
    """``cls`` whose ``__del__`` stays quiet on an object whose ``__init__`` failed (a missing OSMesa
    library): MuJoCo's own ``free()`` then reads attributes that were never set and printed an
    "Exception ignored in GLContext.__del__" traceback after our one-line error."""
    base_del = getattr(cls, "__del__", None)
    if base_del is None:
        return cls

    def __del__(self) -> None:
        try:
            base_del(self)
        except AttributeError:  # half-built: nothing to free
            pass
    return type(cls.__name__, (cls,), {"__del__": __del__, "__module__": cls.__module__})


def _share_dm_control_display(mujoco_egl: Any) -> None:
    """Use dm_control's EGL display when dm_control has one (``physics.render`` in the same process).

    Both open the same device's display; ``mujoco.egl`` terminates its copy at exit, and when it was
    initialised after dm_control's, that runs first and dm_control's own clean-up then fails with
    ``EGL_BAD_DISPLAY`` tracebacks at interpreter exit. Handing ``mujoco.egl`` dm_control's display
    (before ``mujoco.egl`` made one) leaves a single owner that terminates it last."""
    dm_egl = sys.modules.get("dm_control._render.pyopengl.egl_renderer")
    display = getattr(dm_egl, "EGL_DISPLAY", None)
    if display is not None and getattr(mujoco_egl, "EGL_DISPLAY", "missing") is None:
        mujoco_egl.EGL_DISPLAY = display


def open_context(width: int, height: int, *, backends: Sequence[str] | None = None) -> tuple[Any, str]:
    """An OpenGL context current on this thread, from the first backend that works.

    Returns ``(context, backend name)``; the caller frees the context (``context.free()``).
    Raises :class:`GLBackendError` naming every backend tried, its error and what to install.
    """
    order = list(backends) if backends is not None else candidates()
    tried: list[_Tried] = []
    for name in order:
        try:
            return _create(name, width, height), name
        except Exception as exc:  # ImportError, OSError (library missing), RuntimeError (no device)...
            first = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
            tried.append(_Tried(name, f"{type(exc).__name__}: {first}"))
    raise GLBackendError(_message(tried, _invalid() if _invalid() is not None else os.environ.get("MUJOCO_GL")))


def _message(tried: list[_Tried], chosen: str | None) -> str:
    if not tried:
        return (f"rendering is disabled (MUJOCO_GL={chosen!r}); unset it or set MUJOCO_GL=egl (headless) "
                f"or osmesa")
    parts = [f"{t.backend} ({t.error})" for t in tried]
    fixes = [f"for {t.backend}: {BACKENDS[t.backend][1]}" if t.backend in BACKENDS else
             f"MUJOCO_GL={t.backend!r} is not a backend MuJoCo knows; use egl, osmesa or glfw" for t in tried]
    how = (f" (MUJOCO_GL={chosen!r} was set, so only it was tried; unset it to try "
           f"egl then osmesa)" if chosen else "")
    return ("no usable OpenGL backend for offscreen rendering; tried " + "; ".join(parts) + how
            + ". To fix, install " + "; or ".join(fixes))


_AVAILABLE: dict[tuple[str, ...], str | None] = {}


def available() -> str | None:
    """The backend that works on this machine (probed once per candidate list), or None."""
    key = tuple(candidates())
    if key not in _AVAILABLE:
        try:
            ctx, name = open_context(8, 8)
            ctx.free()
            _AVAILABLE[key] = name
        except GLBackendError:
            _AVAILABLE[key] = None
    return _AVAILABLE[key]
