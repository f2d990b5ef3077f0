"""Impedance of cat soleus under stochastic length perturbation: Kirsch, Boskov & Rymer 1994
(``scenarios/kirsch1994.toml``; data ``data/cat_soleus/kirsch1994``; model card "Cat soleus").

Each model (the cat soleus unit of :mod:`.cat_soleus`) is held at the reference length with the
constant activation that gives a nominal force, then driven by a band-limited Gaussian length
perturbation (the first ``lead_in_s`` of it not analysed): white noise through a 2nd-order Butterworth low-pass at the bandwidth, scaled so that
its peak is the amplitude (:func:`perturbation`). The non-parametric frequency response
``H = S_xf / S_xx`` (Welch's averaged periodograms, Hann windows, half overlap; and the coherence)
is identified from the length change and the force, and a spring-damper ``K + j w B`` is fitted to it
over ``[fit_low_Hz, bandwidth]`` (:func:`identify`), with the variance of the force it accounts for
(VAF, time domain). Results per model: K and B against the steady force (Fig. 12), gain and phase at
5 N (Fig. 3: 1.6 mm at 90 and 15 Hz), each compared with the digitised data.

Protocol (:mod:`musclesim.experiments.protocol`): :func:`run`, :func:`analyse`, :func:`figures`, :func:`notes`.

The package (one experiment; docs/guide/experiments.md):

* ``config.py`` -- ``SCHEMA`` (the tables of its scenario file), ``THESIS_KEYS``, ``CLAIM_KEYS``, and
  :class:`~musclesim.experiments.kirsch1994.config.Kirsch1994Config`, the typed frozen view of a validated config (:func:`~musclesim.experiments.kirsch1994.config.of`)
* ``protocol.py`` -- ``run``: every simulation of the scenario
* ``analysis.py`` -- ``analyse`` (numbers and checks) and ``causes`` (why a check does not hold)
* ``report.py`` -- ``figures``, ``notes``
"""

from __future__ import annotations

from ..protocol import no_tables, no_scenes
from .config import SCHEMA, THESIS_KEYS, CLAIM_KEYS, Kirsch1994Config, of
from .protocol import run, preflight, perturbation, identify, task, linear_fit, data_reference
from .analysis import analyse, causes
from .report import figures, notes

__all__ = ["SCENARIOS", "TAKES_SPEC", "TAKES_MAX_SIMS", "WARM", "SCHEMA", "THESIS_KEYS", "CLAIM_KEYS", "Kirsch1994Config", "of", "run", "preflight", "analyse",
           "causes", "figures", "notes", "perturbation", "identify", "task", "linear_fit", "data_reference",
           "tables", "scenes"]

#: the scenario files it runs (``scenarios/<name>.toml``)
SCENARIOS = ('kirsch1994',)
#: ``--set spec.MUSCLE.PARAM`` reaches its muscles
TAKES_SPEC = False
#: it stops after ``--max-sims`` new simulations and resumes from its task record
TAKES_MAX_SIMS = False
#: warm-up functions of the layers above ``sim`` that its runs call, loaded before any run
#: (``"module:function"``: :func:`musclesim.sim.warm.warm_up`, ``extra``)
WARM: tuple[str, ...] = ()
tables = no_tables
scenes = no_scenes
