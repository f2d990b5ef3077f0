"""Experiments 2a and 2b (thesis 2.4, 3.2, Figs. 3.5/3.6, table A.3): the least symmetric
co-contraction that keeps an upright arm holding a ball stable, with no feedback.

(Size, ~540 lines: schema, one simulation, the resumable search driver, analysis and figures of one
protocol; the search itself is the state machine of :mod:`.stability`.)

One module serves both scenarios (``scenarios/exp2a.toml``: 1-DoF arm, two muscles;
``scenarios/exp2b.toml``: 2-DoF arm, six muscles); everything that differs is in the TOML.

Per (model, stiffness region) a :class:`~.stability.ThresholdSearch` looks for the least excitation
in [0, 1] that passes the criterion of :mod:`.stability`. Each simulation (:func:`simulate_task`):
the arm starts upright at rest with every muscle at its passive isometric equilibrium, all muscles
get the same excitation from ``excitation.t_on``, the joint named in ``[perturbation]`` gets an
angular-velocity kick at ``perturbation.time``, and the run goes to ``stability.t_end`` unless the
ball falls first. Searches run in parallel through :mod:`musclesim.executor`, every verdict is
recorded as it finishes (resumable). After the searches, the run at each threshold is simulated
once more with its series saved (the example time series of the figures).

The protocol contract (:mod:`musclesim.experiments.protocol`): :func:`run` drives the searches, then :func:`analyse`.

The package (one experiment; docs/guide/experiments.md):

* ``config.py`` -- ``SCHEMA`` (the tables of its scenario file), ``THESIS_KEYS``, ``CLAIM_KEYS``, and
  :class:`~musclesim.experiments.exp2.config.Exp2Config`, the typed frozen view of a validated config (:func:`~musclesim.experiments.exp2.config.of`)
* ``protocol.py`` -- ``run``: every simulation of the scenario
* ``analysis.py`` -- ``analyse`` (numbers and checks) and ``causes`` (why a check does not hold)
* ``report.py`` -- ``figures``, ``notes``
* ``scene.py`` -- ``scenes``: what ``musclesim render`` shows
"""

from __future__ import annotations

from ..protocol import no_tables
from .config import SCHEMA, THESIS_KEYS, CLAIM_KEYS, REGION_IDS, Exp2Config, of
from .protocol import (run, simulate_task, simulate_series, task_args, criterion, search_spec,
                       region_overrides, preflight, fingerprint, linear_spec, stable_thresholds)
from .analysis import analyse, causes, implied_percentages, on_bound, below_bound
from .report import figures, notes, linear_table
from .scene import scenes

__all__ = ["SCENARIOS", "TAKES_SPEC", "TAKES_MAX_SIMS", "WARM", "SCHEMA", "THESIS_KEYS", "CLAIM_KEYS", "Exp2Config", "of", "run", "analyse",
           "causes", "figures", "notes", "scenes", "REGION_IDS", "simulate_task", "simulate_series", "task_args",
           "criterion", "search_spec", "region_overrides", "preflight", "fingerprint", "implied_percentages",
           "on_bound", "below_bound", "linear_spec", "stable_thresholds", "linear_table", "tables"]

#: the scenario files it runs (``scenarios/<name>.toml``)
SCENARIOS = ('exp2a', 'exp2b')
#: ``--set spec.MUSCLE.PARAM`` reaches its muscles
TAKES_SPEC = True
#: it stops after ``--max-sims`` new simulations and resumes from its task record
TAKES_MAX_SIMS = True
#: warm-up functions of the layers above ``sim`` that its runs call, loaded before any run
#: (``"module:function"``: :func:`musclesim.sim.warm.warm_up`, ``extra``)
WARM: tuple[str, ...] = ()
tables = no_tables
