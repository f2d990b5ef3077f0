"""The wrist fit validated on data it did not generate (``musclesim run wrist_validation``).

The fit of :mod:`musclesim.experiments.wrist` (600-bin ``huxley``, the MJCF's moment arm) is applied to recordings made
by :mod:`musclesim.wrist.crossmodel`: ``huxley_thesis`` with 3 000 random bins, a moment arm 5 %
off, a torque sensor with finite bandwidth, handle inertia not removed exactly, 2 kHz sampling,
quantisation and pink noise at several levels ([V]'s VAF of 96.8 % is the 0.032 level). Reported:

* per noise level: VAF and the recovery of every parameter (condition means against the values the
  data were generated with), per condition as well;
* at the paper's noise level, for the profiled conditions: the profile-likelihood 95 % interval of
  each Huxley parameter (hand fixed at the subject's estimate), open where the data do not
  determine it.

Separate from ``wrist`` because it costs minutes, not seconds (``musclesim run thesis`` does not
run it). :func:`tables` renders the report's tables; ``scripts/wrist_validation_table.py`` writes
them into ``docs/data/wrist_validation.json`` for docs/models.md.

The package (one experiment; docs/guide/experiments.md):

* ``config.py`` -- ``SCHEMA`` (the tables of its scenario file), ``THESIS_KEYS``, ``CLAIM_KEYS``, and
  :class:`~musclesim.experiments.wrist_validation.config.WristValidationConfig`, the typed frozen view of a validated config (:func:`~musclesim.experiments.wrist_validation.config.of`)
* ``protocol.py`` -- ``run``: every simulation of the scenario
* ``analysis.py`` -- ``analyse`` (numbers and checks)
* ``report.py`` -- ``figures``, ``notes``, ``tables``
"""

from __future__ import annotations

from ..protocol import no_causes, no_scenes
from .config import SCHEMA, THESIS_KEYS, CLAIM_KEYS, WristValidationConfig, of
from .protocol import run, crossmodel_spec
from .analysis import analyse
from .report import figures, notes, tables

__all__ = ["SCENARIOS", "TAKES_SPEC", "TAKES_MAX_SIMS", "WARM", "SCHEMA", "THESIS_KEYS", "CLAIM_KEYS", "WristValidationConfig", "of", "run", "analyse",
           "figures", "notes", "tables", "crossmodel_spec", "causes", "scenes"]

#: the scenario files it runs (``scenarios/<name>.toml``)
SCENARIOS = ('wrist_validation',)
#: ``--set spec.MUSCLE.PARAM`` reaches its muscles
TAKES_SPEC = False
#: it stops after ``--max-sims`` new simulations and resumes from its task record
TAKES_MAX_SIMS = False
#: warm-up functions of the layers above ``sim`` that its runs call, loaded before any run
#: (``"module:function"``: :func:`musclesim.sim.warm.warm_up`, ``extra``)
WARM: tuple[str, ...] = ("musclesim.wrist.model:warm",)
causes = no_causes
scenes = no_scenes
