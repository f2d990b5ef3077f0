"""Dynamic stiffness at the Exp 1b operating point (``scenarios/exp1b_dynamic.toml``).

The thesis's Exp 1b fits ``dF = k dl + b dv`` per segment of a slow ramp; with a compliant tendon and
a force-velocity damper that fit mixes elastic stiffness and series viscosity. Here the complex
stiffness ``K(jw) = dF/dl`` is identified directly, per model and frequency, from small sinusoidal
MTC length changes (one frequency per simulation), at the MTC (force over MTC length) and at the CE
(CE force over CE length, the same runs). ``Re K`` is the elastic stiffness (N/m), ``Im K / w`` the
damping (N s/m). For Huxley's CE, ``Re K`` must rise to the short-range stiffness of the bound
bridges, ``a F_L C2 N0 / lambda``, isometrically ``2 a F_L F_max / (lambda h)``; a Hill CE's ``Re K``
is its force-length slope ``a F_max F_L'`` at every frequency (its F-V relation adds only damping).
Also the stiffness ``dF/dl`` at the end of a fast ramp of the Exp 1b stretch length vs the ramp duration.

Each model's history (scenario ``operating_point.scenario``: excitation step, 80 mm/s stretch, hold,
up to the onset of its small stretch) is simulated once per task; every perturbation starts from a
copy of that state, beside an unperturbed copy over the same time grid whose output is subtracted
(it removes the slow force drift after the hold exactly, in a linear response).

Protocol (:mod:`musclesim.experiments.protocol`): :func:`run` (tasks through :mod:`musclesim.executor`, recorded,
resumable), :func:`analyse`, :func:`figures`, :func:`notes`.

The package (one experiment; docs/guide/experiments.md):

* ``config.py`` -- ``SCHEMA`` (the tables of its scenario file), ``THESIS_KEYS``, ``CLAIM_KEYS``
* ``protocol.py`` -- ``run``: every simulation of the scenario
* ``analysis.py`` -- ``analyse`` (numbers and checks)
* ``report.py`` -- ``figures``, ``notes``
"""

from __future__ import annotations

from ..protocol import no_causes, no_tables, no_scenes
from .config import SCHEMA, THESIS_KEYS, CLAIM_KEYS, Exp1bDynamicConfig, of
from .protocol import run, task, task_args, identify
from .analysis import analyse
from .report import figures, notes

__all__ = ["SCENARIOS", "TAKES_SPEC", "TAKES_MAX_SIMS", "WARM", "SCHEMA", "THESIS_KEYS", "CLAIM_KEYS", "Exp1bDynamicConfig", "of", "run",
           "analyse", "figures", "notes", "task", "task_args", "identify", "causes", "tables", "scenes"]

#: the scenario files it runs (``scenarios/<name>.toml``)
SCENARIOS = ('exp1b_dynamic',)
#: ``--set spec.MUSCLE.PARAM`` reaches its muscles
TAKES_SPEC = True
#: it stops after ``--max-sims`` new simulations and resumes from its task record
TAKES_MAX_SIMS = False
#: warm-up functions of the layers above ``sim`` that its runs call, loaded before any run
#: (``"module:function"``: :func:`musclesim.sim.warm.warm_up`, ``extra``)
WARM: tuple[str, ...] = ()
causes = no_causes
tables = no_tables
scenes = no_scenes
