"""musclesim: Huxley cross-bridge and Hill-type muscle-tendon models for MuJoCo.

Subpackages:

* :mod:`musclesim.muscles` -- the muscle models (no MuJoCo needed).
* :mod:`musclesim.resources` -- the one way to find the shipped MJCF models and scenarios.
"""

__version__ = "0.1.0"
