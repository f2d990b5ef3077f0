"""Experiment 1b (thesis 2.3.2, Fig. 3.2): stiffness and damping of the small-stretch response.

After the 80 mm/s stretch into the negative flank and a hold, each model gets one small stretch of
fixed length at each of several velocities. Each response is split into segments of equal length
change, and per segment ``dF = k dl + b dv`` is fitted across the velocities (:mod:`.fit`).

The package (one experiment; docs/guide/experiments.md):

* ``config.py`` -- ``SCHEMA`` (the tables of its scenario file), ``THESIS_KEYS``, ``CLAIM_KEYS``, and
  :class:`~musclesim.experiments.exp1b.config.Exp1bConfig`, the typed frozen view of a validated config (:func:`~musclesim.experiments.exp1b.config.of`)
* ``protocol.py`` -- ``run``: every simulation of the scenario
* ``analysis.py`` -- ``analyse`` (numbers and checks) and ``causes`` (why a check does not hold)
* ``report.py`` -- ``figures``, ``notes``
"""

from __future__ import annotations

from ..protocol import no_tables, no_scenes
from .config import SCHEMA, THESIS_KEYS, CLAIM_KEYS, Exp1bConfig, of
from .protocol import run, plan
from .analysis import analyse, causes
from .report import figures, notes

__all__ = ["SCENARIOS", "TAKES_SPEC", "TAKES_MAX_SIMS", "WARM", "SCHEMA", "THESIS_KEYS", "CLAIM_KEYS", "Exp1bConfig", "of", "run", "analyse",
           "causes", "figures", "notes", "plan", "tables", "scenes"]

#: the scenario files it runs (``scenarios/<name>.toml``)
SCENARIOS = ('exp1b',)
#: ``--set spec.MUSCLE.PARAM`` reaches its muscles
TAKES_SPEC = True
#: it stops after ``--max-sims`` new simulations and resumes from its task record
TAKES_MAX_SIMS = False
#: warm-up functions of the layers above ``sim`` that its runs call, loaded before any run
#: (``"module:function"``: :func:`musclesim.sim.warm.warm_up`, ``extra``)
WARM: tuple[str, ...] = ()
tables = no_tables
scenes = no_scenes
