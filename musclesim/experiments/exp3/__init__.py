"""Experiment 3 (thesis §2.5, §3.3, Figs. 3.7/3.8): reaching with per-muscle feedback, optimisation of
the four shared feedback parameters, and their robustness -- over several reaches and restarts.

The 2-DoF arm of ``models/arm_2dof_reach.xml`` (horizontal plane, six muscles) follows a
minimum-jerk hand path (:mod:`musclesim.experiments.exp3.reach`) from the start pose in each direction x distance of
``[reach]`` under the feedback law of thesis eq. 2.48, applied to every muscle at every control
instant, optionally on errors delayed by ``controller.delay``::

    u_{i+1} = clip(a·(l − l_opt) + b·(v − v_opt) + c·u_i + d, 0.05, 1)

with ``l_opt(t)``, ``v_opt(t)`` the muscle lengths and velocities of the reference movement. The
vector (a, b, c, d) is optimised per muscle model, reach and restart with scipy's
``differential_evolution`` (seeded per reach and restart, the same seed for every model; one whole
optimisation per executor task), minimising eq. 2.49 (radial distance of the hand from the
shoulder); the plain Euclidean end-point error is reported beside it. Each parameter is then scaled
around each optimum (the others fixed) and the normalised cost change recorded; every conclusion is
judged per reach and restart and reported as the fraction of them in which it holds. A profile of
the cost along ``a`` (beyond the bounds) says whether the optimum is interior.

Unlike Exp 1, this protocol is not a list of prescribed-length runs: its ``run()`` drives
its own tasks (not :func:`musclesim.experiments.protocol.run_planned`), then the usual ``analyse``/``figures``.
Every number comes from ``scenarios/exp3.toml``; the model geometry from the MJCF. The reach
simulation is :mod:`musclesim.experiments.exp3.reach_sim`, the optimiser and the sweep on the executor :mod:`musclesim.experiments.exp3.optimiser`,
figures, notes and tables :mod:`musclesim.experiments.exp3.report`.

The package (one experiment; docs/guide/experiments.md):

* ``config.py`` -- ``SCHEMA`` (the tables of its scenario file), ``THESIS_KEYS``, ``CLAIM_KEYS``, and
  :class:`~musclesim.experiments.exp3.config.Exp3Config`, the typed frozen view of a validated config (:func:`~musclesim.experiments.exp3.config.of`)
* ``protocol.py`` -- ``run``: every simulation of the scenario
* ``analysis.py`` -- ``analyse`` (numbers and checks) and ``causes`` (why a check does not hold)
* ``report.py`` -- ``figures``, ``notes``, ``tables``
* ``reach.py`` -- the planar arm, the minimum-jerk reference and the costs (no MuJoCo)
* ``reach_sim.py`` -- one reach simulated on the MuJoCo arm
* ``optimiser.py`` -- differential evolution and the sensitivity sweeps on an executor
"""

from __future__ import annotations

from ..protocol import no_scenes
from .config import SCHEMA, THESIS_KEYS, CLAIM_KEYS, Exp3Config, of
from .protocol import run, restart_seed, fingerprint
from .analysis import analyse, causes
from .report import figures, notes, tables
from .reach_sim import PARAM_NAMES, ReachProblem, problem_for, reach_targets, simulate_reach, objective
from .optimiser import ExecutorMap, SimulationBudget, optimise, de_task, evaluate, sweep_points

__all__ = ["SCENARIOS", "TAKES_SPEC", "TAKES_MAX_SIMS", "WARM", "SCHEMA", "THESIS_KEYS", "CLAIM_KEYS", "Exp3Config", "of", "run", "analyse",
           "causes", "figures", "notes", "tables", "PARAM_NAMES", "ReachProblem", "problem_for", "reach_targets",
           "simulate_reach", "objective", "ExecutorMap", "SimulationBudget", "optimise", "de_task", "evaluate",
           "sweep_points", "restart_seed", "fingerprint", "scenes"]

#: the scenario files it runs (``scenarios/<name>.toml``)
SCENARIOS = ('exp3',)
#: ``--set spec.MUSCLE.PARAM`` reaches its muscles
TAKES_SPEC = False
#: it stops after ``--max-sims`` new simulations and resumes from its task record
TAKES_MAX_SIMS = True
#: warm-up functions of the layers above ``sim`` that its runs call, loaded before any run
#: (``"module:function"``: :func:`musclesim.sim.warm.warm_up`, ``extra``)
WARM: tuple[str, ...] = ()
scenes = no_scenes
