"""Experiment 1a (thesis 2.3.1, Fig. 3.1): forced stretch and shortening of one muscle.

Every model variant is excited 0 -> 1 and driven through the ``[[ramps]]`` of ``scenarios/exp1a.toml``:
an 80 mm/s stretch that takes the CE from the positive into the negative flank of its force-length
curve, a small 8 mm/s stretch there, then an 80 mm/s shortening and a stretch back. Tested: only
Huxley shows a force rise to the small stretch without an explicit force-velocity relation.

The package (one experiment; docs/guide/experiments.md):

* ``config.py`` -- ``SCHEMA`` (the tables of its scenario file), ``THESIS_KEYS``, ``CLAIM_KEYS``, and
  :class:`~musclesim.experiments.exp1a.config.Exp1aConfig`, the typed frozen view of a validated config (:func:`~musclesim.experiments.exp1a.config.of`)
* ``protocol.py`` -- ``run``: every simulation of the scenario
* ``analysis.py`` -- ``analyse`` (numbers and checks) and ``causes`` (why a check does not hold)
* ``report.py`` -- ``figures``, ``notes``
"""

from __future__ import annotations

from ..protocol import no_tables, no_scenes
from .config import SCHEMA, THESIS_KEYS, CLAIM_KEYS, Exp1aConfig, of
from .protocol import run, plan
from .analysis import analyse, causes
from .report import figures, notes

__all__ = ["SCENARIOS", "TAKES_SPEC", "TAKES_MAX_SIMS", "WARM", "SCHEMA", "THESIS_KEYS", "CLAIM_KEYS", "Exp1aConfig", "of", "run", "analyse",
           "causes", "figures", "notes", "plan", "tables", "scenes"]

#: the scenario files it runs (``scenarios/<name>.toml``)
SCENARIOS = ('exp1a',)
#: ``--set spec.MUSCLE.PARAM`` reaches its muscles
TAKES_SPEC = True
#: it stops after ``--max-sims`` new simulations and resumes from its task record
TAKES_MAX_SIMS = False
#: warm-up functions of the layers above ``sim`` that its runs call, loaded before any run
#: (``"module:function"``: :func:`musclesim.sim.warm.warm_up`, ``extra``)
WARM: tuple[str, ...] = ()
tables = no_tables
scenes = no_scenes
