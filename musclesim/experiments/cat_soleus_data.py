"""The cat soleus measurements shipped in ``data/cat_soleus/`` (provenance and licence in its README.md):
Kirsch, Boskov & Rymer 1994 (digitised curves) and Herzog & Leonard 2002 (force and length traces).

Every file is read through :func:`musclesim.io.read_text`; a file that is not the table it should be
raises :class:`CatSoleusDataError` (a :class:`~musclesim.io.UserError`) naming the file, the line
and what is wrong. :func:`classify` says what a Herzog & Leonard trial is from its own columns.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

import numpy as np

from ..io import UserError, read_text
from ..resources import data_path

__all__ = ["CatSoleusDataError", "Trial", "read_curves", "read_trials", "kirsch1994", "herzog_leonard2002",
           "classify", "KIRSCH_FILES", "HERZOG_FILES", "DATASET"]

#: the data set's folder under ``data/``
DATASET = "cat_soleus"
#: Kirsch et al. 1994: figure file -> what its two curves are
KIRSCH_FILES = {
    "fig3_gain": ("gain_N_per_mm", {"Curve1": "90Hz", "Curve2": "15Hz"}),
    "fig3_phase": ("phase_deg", {"Curve1": "90Hz", "Curve2": "15Hz"}),
    "fig3_coherence": ("coherence", {"Curve1": "90Hz", "Curve2": "15Hz"}),
    "fig12_k": ("K_N_per_mm", {"Curve1": "soleus", "Curve2": "gastrocnemius"}),
    "fig12_d": ("B_Ns_per_mm", {"Curve1": "soleus", "Curve2": "gastrocnemius"}),
}
#: Herzog & Leonard 2002: stretch speed (mm/s) -> file
HERZOG_FILES = {3.0: "figure6and7a", 9.0: "figure7b", 27.0: "figure7c"}


class CatSoleusDataError(UserError):
    """A shipped data file that cannot be used (unreadable, not the expected table)."""


@dataclass(frozen=True)
class Trial:
    """One Herzog & Leonard trial: ``t`` (s), ``force`` (N), ``length`` (mm, change from the reference
    length), uniformly sampled, no missing values."""

    id: str
    t: np.ndarray
    force: np.ndarray
    length: np.ndarray


def _number(path: Path, line: int, cell: str) -> float:
    try:
        v = float(cell)
    except ValueError:
        raise CatSoleusDataError(f"{path}: line {line}: {cell!r} is not a number") from None
    if not np.isfinite(v):
        raise CatSoleusDataError(f"{path}: line {line}: {cell!r} is not a finite number")
    return v


def read_curves(path: Path | str) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """The curves of a digitised figure: blocks ``x,<name>`` then ``x,y`` rows, separated by blank
    lines; ``{name: (x, y)}`` in file order."""
    path = Path(path)
    text = read_text(path, error=CatSoleusDataError)
    curves: dict[str, tuple[list[float], list[float]]] = {}
    name = None
    for i, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line:
            name = None
            continue
        cells = [c.strip() for c in line.split(",")]
        if len(cells) != 2:
            raise CatSoleusDataError(f"{path}: line {i}: expected 2 comma-separated cells, got {len(cells)}")
        if name is None:
            if cells[0] != "x" or not cells[1]:
                raise CatSoleusDataError(f"{path}: line {i}: expected a block header 'x,<curve name>', got {line!r}")
            name = cells[1]
            if name in curves:
                raise CatSoleusDataError(f"{path}: line {i}: curve {name!r} appears twice")
            curves[name] = ([], [])
            continue
        curves[name][0].append(_number(path, i, cells[0]))
        curves[name][1].append(_number(path, i, cells[1]))
    if not curves:
        raise CatSoleusDataError(f"{path}: no curves (expected blocks 'x,<curve name>' followed by x,y rows)")
    empty = [n for n, (x, _) in curves.items() if not x]
    if empty:
        raise CatSoleusDataError(f"{path}: curve {empty[0]!r} has no rows")
    return {n: (np.array(x), np.array(y)) for n, (x, y) in curves.items()}


def read_trials(path: Path | str) -> dict[str, Trial]:
    """The trials of a Herzog & Leonard table: header ``Time (s)``, then ``F<id> (N)``, ``L<id> (mm)``
    pairs. Rows without a time are left out; a trial that ends early has blank trailing cells (a blank
    cell followed by a value is an error)."""
    path = Path(path)
    text = read_text(path, error=CatSoleusDataError)
    lines = text.splitlines()
    if not lines:
        raise CatSoleusDataError(f"{path}: empty file")
    header = [h.strip() for h in lines[0].split(",")]
    if header[0] != "Time (s)" or len(header) < 3 or len(header) % 2 != 1:
        raise CatSoleusDataError(f"{path}: line 1: expected 'Time (s)' then pairs 'F<trial> (N),L<trial> (mm)', "
                                 f"got {', '.join(header[:5])}{' ...' if len(header) > 5 else ''}")
    ids = []
    for j in range(1, len(header), 2):
        f, l = header[j], header[j + 1]
        tid = f[1:-4] if f.startswith("F") and f.endswith(" (N)") else None
        if tid is None or not tid or l != f"L{tid} (mm)":
            raise CatSoleusDataError(f"{path}: line 1: columns {j + 1}-{j + 2} are {f!r}, {l!r}; expected "
                                     f"'F<trial> (N)', 'L<trial> (mm)' of one trial")
        ids.append(tid)
    t: list[float] = []
    cols: list[list[float]] = [[] for _ in range(len(header) - 1)]
    ended = [False] * len(cols)
    for i, raw in enumerate(lines[1:], start=2):
        cells = [c.strip() for c in raw.split(",")]
        if not cells or not cells[0]:
            continue  # a row without a time (trial 50's unused tail)
        if len(cells) > len(header):
            raise CatSoleusDataError(f"{path}: line {i}: {len(cells)} cells, the header names {len(header)}")
        cells += [""] * (len(header) - len(cells))
        t.append(_number(path, i, cells[0]))
        for j, c in enumerate(cells[1:]):
            if not c:
                ended[j] = True
                continue
            if ended[j]:
                raise CatSoleusDataError(f"{path}: line {i}: column {header[j + 1]!r} has a value after a blank cell "
                                         f"(a trial may only end early)")
            cols[j].append(_number(path, i, c))
    if len(t) < 2:
        raise CatSoleusDataError(f"{path}: fewer than 2 rows with a time")
    ta = np.array(t)
    dt = np.diff(ta)
    if np.any(dt <= 0) or np.ptp(dt) > 1e-6 * max(abs(float(np.mean(dt))), 1e-300):
        i = int(np.argmax(np.abs(dt - np.median(dt)))) if np.all(dt > 0) else int(np.flatnonzero(dt <= 0)[0])
        raise CatSoleusDataError(f"{path}: the time column is not uniformly increasing (rows {i + 2}-{i + 3}: "
                                 f"{ta[i]:g} s, {ta[i + 1]:g} s)")
    out = {}
    for k, tid in enumerate(ids):
        f, l = cols[2 * k], cols[2 * k + 1]
        n = min(len(f), len(l))
        if n < 2:
            raise CatSoleusDataError(f"{path}: trial {tid} has fewer than 2 samples")
        out[tid] = Trial(tid, ta[:n].copy(), np.array(f[:n]), np.array(l[:n]))
    return out


def _file(*parts: str) -> Path:
    try:
        return data_path(DATASET, *parts)
    except FileNotFoundError as exc:
        raise CatSoleusDataError(f"{exc}; the installation is incomplete: reinstall musclesim") from None


def kirsch1994() -> dict[str, dict[str, dict[str, np.ndarray]]]:
    """``{figure: {curve label: {"x": ..., "y": ...}}}`` of Kirsch et al. 1994 (:data:`KIRSCH_FILES`;
    labels ``90Hz``/``15Hz`` for Fig. 3, ``soleus``/``gastrocnemius`` for Fig. 12), sorted by x."""
    out = {}
    for fig, (_, labels) in KIRSCH_FILES.items():
        path = _file("kirsch1994", f"{fig}.csv")
        curves = read_curves(path)
        missing = sorted(set(labels) - set(curves))
        if missing:
            raise CatSoleusDataError(f"{path}: no curve {missing[0]!r} (has {', '.join(curves)})")
        out[fig] = {}
        for name, label in labels.items():
            x, y = curves[name]
            o = np.argsort(x, kind="stable")
            out[fig][label] = {"x": x[o], "y": y[o]}
    return out


def herzog_leonard2002() -> dict[float, dict[str, Trial]]:
    """``{stretch speed (mm/s): {trial id: Trial}}`` of Herzog & Leonard 2002."""
    return {v: read_trials(_file("herzog_leonard2002", f"{name}.csv")) for v, name in HERZOG_FILES.items()}


def classify(trial: Trial, *, baseline_s: float = 0.5, active_rise_N: float = 5.0,
             stretch_mm: float = 0.5) -> Mapping[str, float | str]:
    """What a trial is, from its own columns: ``start_mm`` and ``end_mm`` (median length over the first
    and last ``baseline_s``), ``kind`` = ``isometric`` (length changes by less than ``stretch_mm``),
    ``active_stretch`` or ``passive_stretch`` (active: while the length is still within ``stretch_mm`` of
    its start, the force rises more than ``active_rise_N`` above its first ``baseline_s``);
    ``passive_isometric`` for a trial with neither."""
    n = max(int(round(baseline_s / (trial.t[1] - trial.t[0]))), 1)
    start = float(np.median(trial.length[:n]))
    end = float(np.median(trial.length[-n:]))
    still = np.abs(trial.length - start) < stretch_mm  # before any stretch: a rise here is activation
    active = float(np.max(trial.force[still]) - np.median(trial.force[:n])) > active_rise_N
    if abs(end - start) < stretch_mm:
        kind = "isometric"
    else:
        kind = "active_stretch" if active else "passive_stretch"
    return {"kind": kind if (active or kind != "isometric") else "passive_isometric",
            "start_mm": start, "end_mm": end, "active": bool(active)}
