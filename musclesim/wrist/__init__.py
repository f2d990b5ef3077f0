"""Wrist perturbation experiments and Huxley parameter estimation (Vardy, de Vlugt & van der Helm,
*Parameter estimation of the Huxley cross-bridge muscle model in humans*, IEEE EMBS).

* :mod:`.recordings` -- the recording format (CSV / Parquet), reading with validation, writing.
* :mod:`.signal` -- Savitzky-Golay smoothing and perturbation-onset detection.
* :mod:`.model` -- the wrist model: a reduced standalone implementation for the fitting loop and the
  MuJoCo perturbator model (``models/wrist_perturbator.xml``) for synthetic data.
* :mod:`.synth` -- synthetic subjects and recordings with known ground truth.
* :mod:`.fitting` -- per-subject nonlinear least squares, standard errors, correlations, VAF.
* :mod:`musclesim.app.fitcmd` -- ``musclesim fit RECORDINGS --out DIR`` (the command layer).

Nothing here imports MuJoCo or compiles numba code at import time.
"""

from .recordings import RecordingError, RecordingSet, Trial, read_recordings, write_recordings

__all__ = ["RecordingError", "RecordingSet", "Trial", "read_recordings", "write_recordings"]
