"""Force enhancement after active stretch of cat soleus: Herzog & Leonard 2002
(``scenarios/herzog_leonard2002.toml``; data ``data/cat_soleus/herzog_leonard2002``; model card "Cat soleus").

Every trial (isometric at 0 and 9 mm, active stretches from 6, 3 and 0 mm to 9 mm at 3, 9 and 27 mm/s,
a passive stretch) drives every model (the cat soleus unit of :mod:`.cat_soleus`) with its measured
length (zero-phase low-pass filtered, interpolated to the time step) and its stimulation timing,
read from its own force trace (:func:`stimulation`): full excitation from the onset of the steepest
force rise while the length is still at its start, off at the onset of the steepest fall after the
stretch. Compared: the RMS force error per trial, the isometric forces at 0 and 9 mm, the residual
force enhancement (force before deactivation minus the 9 mm isometric force of the same speed) per
stretch and speed, the passive force enhancement (force after deactivation minus the same).

Protocol (:mod:`musclesim.experiments.protocol`): :func:`run`, :func:`analyse`, :func:`figures`, :func:`notes`.

The package (one experiment; docs/guide/experiments.md):

* ``config.py`` -- ``SCHEMA`` (the tables of its scenario file), ``THESIS_KEYS``, ``CLAIM_KEYS``, and
  :class:`~musclesim.experiments.herzog_leonard2002.config.HerzogLeonard2002Config`, the typed frozen view of a validated config (:func:`~musclesim.experiments.herzog_leonard2002.config.of`)
* ``protocol.py`` -- ``run``: every simulation of the scenario
* ``analysis.py`` -- ``analyse`` (numbers and checks) and ``causes`` (why a check does not hold)
* ``report.py`` -- ``figures``, ``notes``
"""

from __future__ import annotations

from ..protocol import no_tables, no_scenes
from .config import SCHEMA, THESIS_KEYS, CLAIM_KEYS, HerzogLeonard2002Config, of
from .protocol import run, stimulation, task, trials
from .analysis import analyse, causes
from .report import figures, notes

__all__ = ["SCENARIOS", "TAKES_SPEC", "TAKES_MAX_SIMS", "WARM", "SCHEMA", "THESIS_KEYS", "CLAIM_KEYS", "HerzogLeonard2002Config", "of", "run", "analyse",
           "causes", "figures", "notes", "stimulation", "task", "trials", "tables", "scenes"]

#: the scenario files it runs (``scenarios/<name>.toml``)
SCENARIOS = ('herzog_leonard2002',)
#: ``--set spec.MUSCLE.PARAM`` reaches its muscles
TAKES_SPEC = False
#: it stops after ``--max-sims`` new simulations and resumes from its task record
TAKES_MAX_SIMS = False
#: warm-up functions of the layers above ``sim`` that its runs call, loaded before any run
#: (``"module:function"``: :func:`musclesim.sim.warm.warm_up`, ``extra``)
WARM: tuple[str, ...] = ()
tables = no_tables
scenes = no_scenes
