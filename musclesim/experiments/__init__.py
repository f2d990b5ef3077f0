"""The thesis's experiments (Exp 1a/1b/1c, 1b_dynamic, 2, 3, the wrist) and the validation ones,
one package each, and their registry.

Each experiment is a package (``exp3/``: ``config.py``, ``protocol.py``, ``analysis.py``,
``report.py``, ``scene.py`` where it has one; docs/guide/experiments.md) that reads its numbers from
``scenarios/<name>.toml`` (validated by :mod:`musclesim.experiments.config`) and provides the contract of :mod:`musclesim.experiments.protocol`;
:mod:`.registry` holds the one list of them, :data:`.registry.EXPERIMENTS`. No experiment package
imports another's: what they share is in the modules of this package (``base``, ``config``,
``protocol``, ``causes``, ``stability``, ...).
"""
