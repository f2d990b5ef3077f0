"""Experiment 1c (thesis 2.3.3, Fig. 3.3): force-length-velocity curves.

For every speed each model, fully excited, starts in the negative flank (l_CE0 > l_CE,opt), is stretched
by ``cycle.stretch_up``, shortened through l_CE,opt to ``cycle.shorten_below`` under the start, and
stretched back to the start, all at that speed (durations scale with 1/speed, lengths stay equal).

The package (one experiment; docs/guide/experiments.md):

* ``config.py`` -- ``SCHEMA`` (the tables of its scenario file), ``THESIS_KEYS``, ``CLAIM_KEYS``, and
  :class:`~musclesim.experiments.exp1c.config.Exp1cConfig`, the typed frozen view of a validated config (:func:`~musclesim.experiments.exp1c.config.of`)
* ``protocol.py`` -- ``run``: every simulation of the scenario
* ``analysis.py`` -- ``analyse`` (numbers and checks) and ``causes`` (why a check does not hold)
* ``report.py`` -- ``figures``, ``notes``
"""

from __future__ import annotations

from ..protocol import no_tables, no_scenes
from .config import SCHEMA, THESIS_KEYS, CLAIM_KEYS, Exp1cConfig, of
from .protocol import run, plan
from .analysis import analyse, causes
from .report import figures, notes

__all__ = ["SCENARIOS", "TAKES_SPEC", "TAKES_MAX_SIMS", "WARM", "SCHEMA", "THESIS_KEYS", "CLAIM_KEYS", "Exp1cConfig", "of", "run", "analyse",
           "causes", "figures", "notes", "plan", "tables", "scenes"]

#: the scenario files it runs (``scenarios/<name>.toml``)
SCENARIOS = ('exp1c',)
#: ``--set spec.MUSCLE.PARAM`` reaches its muscles
TAKES_SPEC = True
#: it stops after ``--max-sims`` new simulations and resumes from its task record
TAKES_MAX_SIMS = False
#: warm-up functions of the layers above ``sim`` that its runs call, loaded before any run
#: (``"module:function"``: :func:`musclesim.sim.warm.warm_up`, ``extra``)
WARM: tuple[str, ...] = ()
tables = no_tables
scenes = no_scenes
