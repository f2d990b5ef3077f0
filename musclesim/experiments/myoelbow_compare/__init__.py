"""MyoSuite's myoElbow with MuJoCo's own muscles beside the same model converted to each musclesim
kind (``scenarios/myoelbow_compare.toml``; docs/guide/myoelbow_compare.md): the same excitation
pattern on the free elbow (joint angle, muscle forces), and a fast stretch of the flexors on the
held elbow (the short-range stiffness, where a cross-bridge and a Hill muscle differ).

One package per experiment: :mod:`.config` (schema), :mod:`.protocol` (the simulations),
:mod:`.analysis` (numbers and checks), :mod:`.report` (figures, notes), :mod:`.scene` (the video:
``render myoelbow_compare``, ``run myoelbow_compare --video``). This module is the
protocol the registry calls (:mod:`musclesim.experiments.protocol`). Needs ``myo-sim``
(``pip install --no-deps myo-sim==0.2.4``); without it ``run`` and ``preflight`` stop with that line.
"""

from __future__ import annotations

from ..protocol import no_tables
from .analysis import analyse, causes
from .config import CLAIM_KEYS, SCHEMA, THESIS_KEYS, MyoelbowCompareConfig, of
from .protocol import preflight, run
from .report import figures, notes
from .scene import scenes

__all__ = ["SCENARIOS", "TAKES_SPEC", "TAKES_MAX_SIMS", "WARM", "SCHEMA", "THESIS_KEYS", "CLAIM_KEYS", "MyoelbowCompareConfig", "of",
           "run", "analyse",
           "causes", "figures", "notes", "preflight", "tables", "scenes"]

#: the scenario files it runs (``scenarios/<name>.toml``)
SCENARIOS = ("myoelbow_compare",)
#: ``--set spec.MUSCLE.PARAM`` reaches its muscles (it builds its models by conversion, not from a spec)
TAKES_SPEC = False
#: it stops after ``--max-sims`` new simulations and resumes from its task record
TAKES_MAX_SIMS = False
#: warm-up functions of the layers above ``sim`` that its runs call, loaded before any run
#: (``"module:function"``: :func:`musclesim.sim.warm.warm_up`, ``extra``)
WARM: tuple[str, ...] = ()
tables = no_tables
