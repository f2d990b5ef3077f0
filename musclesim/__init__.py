"""musclesim: Huxley cross-bridge and Hill-type muscle-tendon models for MuJoCo.

Subpackages:

* :mod:`musclesim.muscles` -- the muscle models (no MuJoCo needed).
* :mod:`musclesim.sim` -- the MuJoCo coupling: engine plugins ``musclesim.<kind>``
  (:mod:`musclesim.sim.plugin`) and the control-callback :class:`~musclesim.sim.Simulation`.
* :mod:`musclesim.resources` -- the one way to find the shipped MJCF models and scenarios.

``import musclesim`` registers the engine plugins with MuJoCo (once per process, as ``import
mujoco`` registers MuJoCo's own), so that a plain ``mujoco.MjModel.from_xml_path`` compiles models
whose actuators are ``<plugin plugin="musclesim.huxley" .../>``. Set ``MUJOCO_GL`` before this
import if you render (it imports ``mujoco``).
"""

__version__ = "0.1.0"

from musclesim.sim.plugin import register as _register_plugins  # noqa: E402

_register_plugins()
