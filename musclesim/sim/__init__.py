"""MuJoCo coupling of the musclesim muscle models.

* :class:`Simulation` / :class:`MuscleSet` (``binding``): bind the muscles of a model's
  ``.muscles.toml`` to its fixed tendons and advance them once per ``mj_step``.
* ``callback``: the one process-wide MuJoCo control callback (native numba cfunc, or a chaining
  Python callable), keyed by ``MjData``.
* :mod:`.plugin`: the muscles as MuJoCo engine plugins (``musclesim.<kind>`` actuators on any tendon
  or joint), registered by ``import musclesim``; :class:`PluginSimulation` gives a plugin-muscle
  model the simulation API below.
* :func:`rollout`: step a simulation with an excitation schedule, events and a compiled recorder.
* ``batch``: many simulations per process -- :class:`SimBatch` steps N of them across a thread
  pool, :func:`parallel_map` runs independent runs on threads (docs/batch.md).
* ``errors``: :class:`ModelFileError`, :class:`SpecError`, :class:`MuscleError`.

See docs/coupling.md.
"""

from . import batch
from .batch import SimBatch, ThreadPool, parallel_map
from .binding import OUTPUT_NAMES, MuscleSet, Simulation, SimState, load_model, spec_path
from .callback import install, installed, mode, uninstall
from .errors import CallbackError, CouplingError, ModelFileError, MuscleError, SpecError
from .plugin_sim import PluginSimulation
from .rollout import Event, Recording, rollout
from .spec import JointPassiveSpec, ModelSpec, MuscleSpec, read_spec

__all__ = ["Simulation", "MuscleSet", "SimState", "load_model", "spec_path", "OUTPUT_NAMES", "rollout",
           "Recording", "Event", "read_spec", "ModelSpec", "MuscleSpec", "JointPassiveSpec", "install",
           "uninstall", "installed", "mode", "CouplingError", "ModelFileError", "SpecError", "MuscleError",
           "CallbackError", "batch", "SimBatch", "ThreadPool", "parallel_map", "PluginSimulation"]
