"""musclesim: Huxley cross-bridge and Hill-type muscle-tendon models for MuJoCo.

Subpackages:

* :mod:`musclesim.muscles` -- the muscle models (no MuJoCo needed).
* :mod:`musclesim.sim` -- the MuJoCo coupling: engine plugins ``musclesim.<kind>``
  (:mod:`musclesim.sim.plugin`) and the control-callback :class:`~musclesim.sim.Simulation`.
* :mod:`musclesim.resources` -- the one way to find the shipped MJCF models and scenarios.

``import musclesim`` registers the engine plugins with MuJoCo (once per process, as ``import
mujoco`` registers MuJoCo's own), so that a plain ``mujoco.MjModel.from_xml_path`` compiles models
whose actuators are ``<plugin plugin="musclesim.huxley" .../>``. It imports ``mujoco``; musclesim's
own renderer picks its OpenGL backend when it is made (:mod:`musclesim.render.gl`), so ``MUJOCO_GL``
may be set before or after this import. An invalid ``MUJOCO_GL`` (which makes ``import mujoco``
itself fail) does not stop musclesim: rendering reports it when it is asked for.
"""

__version__ = "0.1.0"


#: a MUJOCO_GL value that mujoco refused at import (removed from os.environ, as dm_control would refuse
#: it too): commands that do not render work, and musclesim.render.gl reports it when something renders
_INVALID_MUJOCO_GL: str | None = None


def _import_mujoco() -> None:
    import os

    global _INVALID_MUJOCO_GL
    try:
        import mujoco  # noqa: F401
    except RuntimeError as exc:  # mujoco refuses to import with an invalid MUJOCO_GL
        if "MUJOCO_GL" not in str(exc) or "MUJOCO_GL" not in os.environ:
            raise
        _INVALID_MUJOCO_GL = os.environ.pop("MUJOCO_GL")
        import mujoco  # noqa: F401,F811


_import_mujoco()

from musclesim.sim.plugin import register as _register_plugins  # noqa: E402

_register_plugins()


def __getattr__(name: str):
    # musclesim.convert (musclesim.sim.convert.convert), imported on first use to keep `import musclesim` light
    if name == "convert":
        from musclesim.sim.convert import convert

        return convert
    raise AttributeError(f"module 'musclesim' has no attribute {name!r}")
