"""Errors raised by the MuJoCo coupling. Each message names the file, the element or key, the value
and how to fix it."""

from __future__ import annotations

from musclesim.io import UserError

__all__ = ["CouplingError", "ModelFileError", "SpecError", "MuscleError", "CallbackError"]


class CouplingError(Exception):
    """Base class of every error of :mod:`musclesim.sim`."""


class ModelFileError(CouplingError, FileNotFoundError, UserError):
    """An MJCF model (or its companion muscle spec) is missing or does not compile (a user error:
    the command line prints it as one line)."""


class SpecError(CouplingError, ValueError, UserError):
    """A muscle spec (``<model>.muscles.toml``) or a Python override is invalid for its model (a
    user error: the command line prints it as one line)."""


class MuscleError(CouplingError, RuntimeError):
    """A muscle produced a non-finite value (or raised) during a step.

    Attributes: ``muscle`` (name), ``time`` (s, simulation time of the failing step), ``step``
    (MuJoCo step count). The simulation is left resettable: call ``Simulation.reset()``.
    """

    def __init__(self, message: str, *, muscle: str | None = None, time: float | None = None,
                 step: int | None = None):
        super().__init__(message)
        self.muscle = muscle
        self.time = time
        self.step = step


class CallbackError(CouplingError, RuntimeError):
    """The process-wide MuJoCo control callback is in a state the coupling cannot work with."""
