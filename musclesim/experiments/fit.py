"""Experiment 1b's fit: per segment, ``dF = k dl + b dv`` across the runs (thesis eq. 2.46, m = 0).

Every run is one small constant-velocity stretch (velocity ``v``, ``n`` steps) from a steady state.
The stretch is split into ``n_segments`` segments of equal length change; per segment and run the
increments over the segment are ``dl = l(end) - l(start)`` and ``dF = F(end) - F(start)``, and
``dv = v - v_before`` (the velocity step the stretch applied; constant within a run). For each
segment one least-squares fit over the runs gives ``k`` (N/m) and ``b`` (N s/m).

This is our reading of thesis 2.3.2 and the Fig. 3.2 caption: the segments are increments (a
stiffness that "trends to negative" as the force falls from its peak, Hill_simple negative in every
segment), and the first and last segments start and end ``edge_frames`` samples inside the movement
so that the instantaneous force-velocity jump of a Hill model is left out. The fit is linear in
``k`` and ``b``, so data that obey ``dF = k dl + b dv`` segment by segment give ``k`` and ``b`` back
exactly.
"""

from __future__ import annotations

import numpy as np

__all__ = ["segment_bounds", "segment_increments", "fit_kb"]


def segment_bounds(n: int, n_segments: int, edge_frames: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Start and end sample offsets (from the onset sample, ``0 .. n``) of each segment, shape ``(n_segments,)``.

    Edges are ``round(j n / n_segments)``; the first segment starts ``edge_frames`` samples after
    the onset and the last ends ``edge_frames`` samples before the end of the movement."""
    edges = np.rint(np.linspace(0.0, float(n), n_segments + 1)).astype(int)
    starts, ends = edges[:-1].copy(), edges[1:].copy()
    starts[0] += edge_frames
    ends[-1] -= edge_frames
    if np.any(ends <= starts):
        raise ValueError(f"a stretch of {n} samples cannot be split into {n_segments} segments "
                         f"(with {edge_frames} edge frame(s)); lower simulation.dt or analysis.n_segments")
    return starts, ends


def segment_increments(l: np.ndarray, F: np.ndarray, dv: float, n_segments: int, edge_frames: int = 1
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``dl``, ``dv``, ``dF`` per segment of one run.

    ``l`` (m) and ``F`` (N): shape ``(n + 1,)``, the samples from the onset of the stretch to its end;
    ``dv`` (m/s): the velocity step of the stretch. Returns three arrays of shape ``(n_segments,)``."""
    l = np.asarray(l, dtype=float)
    F = np.asarray(F, dtype=float)
    if l.ndim != 1 or l.shape != F.shape:
        raise ValueError("l and F must be 1-D arrays of the same length")
    a, b = segment_bounds(l.shape[0] - 1, n_segments, edge_frames)
    return l[b] - l[a], np.full(n_segments, float(dv)), F[b] - F[a]


def fit_kb(dl: np.ndarray, dv: np.ndarray, dF: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Least-squares ``k``, ``b`` per segment from ``(n_runs, n_segments)`` arrays of increments.

    Returns ``k`` (N/m), ``b`` (N s/m) and the RMS residual (N), each of shape ``(n_segments,)``."""
    dl, dv, dF = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (dl, dv, dF))
    if not dl.shape == dv.shape == dF.shape:
        raise ValueError("dl, dv and dF must have the same shape (n_runs, n_segments)")
    n_runs, n_seg = dl.shape
    if n_runs < 2:
        raise ValueError("the stiffness/damping fit needs at least two runs (velocities)")
    k = np.empty(n_seg)
    b = np.empty(n_seg)
    rms = np.empty(n_seg)
    for j in range(n_seg):
        A = np.column_stack([dl[:, j], dv[:, j]])
        # scale the columns so that metres and metres per second are conditioned alike
        scale = np.linalg.norm(A, axis=0)
        scale[scale == 0.0] = 1.0
        sol, _, rank, _ = np.linalg.lstsq(A / scale, dF[:, j], rcond=None)
        if rank < 2:
            raise ValueError(f"segment {j}: dl and dv are collinear across the runs; k and b cannot be separated")
        k[j], b[j] = sol / scale
        rms[j] = float(np.sqrt(np.mean((A @ np.array([k[j], b[j]]) - dF[:, j]) ** 2)))
    return k, b, rms
