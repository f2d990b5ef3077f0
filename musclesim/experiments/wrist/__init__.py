"""The Vardy et al. wrist scenario: ramp-and-hold extensions on the MuJoCo perturbator model, and
a demonstration of the Huxley parameter fit on synthetic recordings with known truth.

``musclesim run wrist`` (:func:`run`, the contract of :mod:`musclesim.experiments.protocol`):

1. the nominal subject (``[subject.nominal]``) in every condition: velocity x initial torque, the
   activation holding the initial torque (:func:`musclesim.wrist.model.activation_for`); series
   ``t_s, angle_rad, wrist_rad, torque_Nm, force_N, reference_rad`` per condition;
2. ``[demo]``: synthetic subjects drawn around the nominal, noisy recordings, fitted with
   :mod:`musclesim.wrist.fitting`; VAF against [V]'s 96.8 +- 1.2 %, parameter recovery, coverage.

``musclesim run wrist --subjects N --repetitions R --noise SIGMA --seed S`` additionally writes a
synthetic recording set (``recordings.csv``) and its ground truth (``truth.json``) into the results
folder (:mod:`musclesim.app.synthetic`); fit it with ``musclesim fit DIR/recordings.csv --out FIT``.

The package (one experiment; docs/guide/experiments.md):

* ``config.py`` -- ``SCHEMA`` (the tables of its scenario file), ``THESIS_KEYS``, ``CLAIM_KEYS``, and
  :class:`~musclesim.experiments.wrist.config.WristConfig`, the typed frozen view of a validated config (:func:`~musclesim.experiments.wrist.config.of`)
* ``protocol.py`` -- ``run``: every simulation of the scenario
* ``analysis.py`` -- ``analyse`` (numbers and checks)
* ``report.py`` -- ``figures``, ``notes``
"""

from __future__ import annotations

from ..protocol import no_causes, no_tables, no_scenes
from .config import SCHEMA, THESIS_KEYS, CLAIM_KEYS, WristConfig, of
from .protocol import run
from .analysis import analyse, fit_results
from .report import figures, notes
from ..wrist_common import synthetic_spec

__all__ = ["SCENARIOS", "TAKES_SPEC", "TAKES_MAX_SIMS", "WARM", "SCHEMA", "THESIS_KEYS", "CLAIM_KEYS", "WristConfig", "of", "run", "analyse",
           "figures", "notes", "fit_results", "synthetic_spec", "causes", "tables", "scenes"]

#: the scenario files it runs (``scenarios/<name>.toml``)
SCENARIOS = ('wrist',)
#: ``--set spec.MUSCLE.PARAM`` reaches its muscles
TAKES_SPEC = False
#: it stops after ``--max-sims`` new simulations and resumes from its task record
TAKES_MAX_SIMS = True
#: warm-up functions of the layers above ``sim`` that its runs call, loaded before any run
#: (``"module:function"``: :func:`musclesim.sim.warm.warm_up`, ``extra``)
WARM: tuple[str, ...] = ("musclesim.wrist.model:warm",)
causes = no_causes
tables = no_tables
scenes = no_scenes
