"""Results folders, series files and summary.json: the data every figure and report is made from.

A results folder is only ever complete or absent. :class:`ResultsDir` builds it under a hidden
temporary name beside the target (``.NAME.partial-<pid>``) and renames it into place when the run
has finished; an interrupted or failed run removes its temporary folder and leaves the target
untouched.

Layout of one scenario's folder::

    summary.json             scenario, models, parameters, results, thesis, checks, version, seed, wall_seconds
    series/<run id>.csv      one file per simulated run; units in the column names (t_s, force_N, ...)
    figures/*.png            made from the two above by :mod:`musclesim.report`
    report.md                made by :mod:`musclesim.report`
"""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
from pathlib import Path
from typing import Any, Mapping

import numpy as np

__all__ = ["UserError", "ResultsDir", "write_series", "read_series", "write_json", "read_json",
           "read_summary", "atomic_write_text", "SUMMARY_KEYS", "jsonable"]

#: keys every summary.json carries (other tools read them)
SUMMARY_KEYS = ("scenario", "models", "parameters", "results", "thesis", "checks", "version", "seed",
                "wall_seconds")


class UserError(Exception):
    """A mistake in the user's input (scenario, option, TOML, output folder).

    The command line prints its message as one line and exits non-zero, without a traceback."""


# ---- JSON -------------------------------------------------------------------------------------
def jsonable(obj: Any) -> Any:
    """``obj`` with numpy scalars/arrays turned into plain Python; NaN/inf become None."""
    if isinstance(obj, Mapping):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        v = float(obj)
        return v if math.isfinite(v) else None
    return obj


def atomic_write_text(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file in the same folder and a rename."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_json(path: Path, data: Any) -> None:
    atomic_write_text(path, json.dumps(jsonable(data), indent=2, allow_nan=False) + "\n")


def read_json(path: Path) -> Any:
    with open(path, encoding="utf-8") as fh:
        return json.load(fh)


def read_summary(folder: Path) -> dict[str, Any]:
    """The summary.json of a results folder; :class:`UserError` if it is missing or broken."""
    folder = Path(folder)
    path = folder / "summary.json"
    if not folder.is_dir():
        raise UserError(f"{folder}: no such results folder")
    if not path.is_file():
        raise UserError(f"{folder}: not a musclesim results folder (no summary.json); "
                        f"make one with 'musclesim run SCENARIO --out {folder}'")
    try:
        data = read_json(path)
    except (OSError, ValueError) as exc:
        raise UserError(f"{path}: cannot be read as JSON ({exc})") from None
    missing = [k for k in SUMMARY_KEYS if k not in data]
    if missing:
        raise UserError(f"{path}: missing key(s) {', '.join(missing)}; rerun the scenario")
    return data


# ---- series -----------------------------------------------------------------------------------
def write_series(path: Path, columns: Mapping[str, np.ndarray]) -> None:
    """One CSV, header = column names (with units), one row per sample, 12 significant digits."""
    names = list(columns)
    for n in names:
        if "," in n or not n:
            raise ValueError(f"bad column name {n!r}")
    data = np.column_stack([np.asarray(columns[n], dtype=float) for n in names])
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    np.savetxt(tmp, data, delimiter=",", header=",".join(names), comments="", fmt="%.12g")
    os.replace(tmp, path)


def read_series(path: Path) -> dict[str, np.ndarray]:
    """Columns of a series CSV written by :func:`write_series`, keyed by their header names."""
    path = Path(path)
    with open(path, encoding="utf-8") as fh:
        header = fh.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    if data.shape[1] != len(header):
        raise UserError(f"{path}: {data.shape[1]} columns but {len(header)} names in the header")
    return {name: data[:, i].copy() for i, name in enumerate(header)}


# ---- the results folder -----------------------------------------------------------------------
def _is_nonempty_dir(path: Path) -> bool:
    return path.is_dir() and any(path.iterdir())


class ResultsDir:
    """A results folder built atomically.

    Use as a context manager::

        with ResultsDir(target, force=False) as tmp:   # checks target before anything is written
            ...write into tmp...
        # on a clean exit tmp is renamed to target; on any exception (Ctrl-C included) it is removed

    ``target`` must be absent, an empty folder, or -- with ``force`` -- a previous musclesim results
    folder (one that holds a summary.json); anything else is refused with :class:`UserError`
    before anything is created.
    """

    def __init__(self, target: Path, *, force: bool = False):
        self.target = Path(target)
        self.force = force
        self.tmp: Path | None = None
        self.check()

    def check(self) -> None:
        t = self.target
        if t.exists() and not t.is_dir():
            raise UserError(f"--out {t}: exists and is not a folder; choose another --out")
        if _is_nonempty_dir(t):
            if not self.force:
                raise UserError(f"--out {t}: folder exists and is not empty; pass --force to replace it "
                                f"or choose another --out")
            if not (t / "summary.json").is_file():
                raise UserError(f"--out {t}: not a musclesim results folder (no summary.json); refusing to "
                                f"replace it even with --force")
        parent = t.parent if str(t.parent) else Path(".")
        probe = parent
        while not probe.exists():
            probe = probe.parent
        if not probe.is_dir() or not os.access(probe, os.W_OK | os.X_OK):
            raise UserError(f"--out {t}: cannot write in {probe} (permission denied); choose another --out")

    def __enter__(self) -> Path:
        parent = self.target.parent
        try:
            parent.mkdir(parents=True, exist_ok=True)
            self.tmp = Path(tempfile.mkdtemp(prefix=f".{self.target.name}.partial-{os.getpid()}-", dir=parent))
        except OSError as exc:
            raise UserError(f"--out {self.target}: cannot create it ({exc.strerror or exc}); "
                            f"choose another --out") from None
        return self.tmp

    def __exit__(self, exc_type, exc, tb) -> bool:
        assert self.tmp is not None
        if exc_type is not None:
            shutil.rmtree(self.tmp, ignore_errors=True)
            return False
        try:
            self._commit()
        except BaseException:
            shutil.rmtree(self.tmp, ignore_errors=True)
            raise
        return False

    def _commit(self) -> None:
        assert self.tmp is not None
        t = self.target
        self.check()  # the target may have changed while we ran
        old = None
        if t.exists():
            if _is_nonempty_dir(t):
                old = t.with_name(f".{t.name}.old-{os.getpid()}")
                os.replace(t, old)
            else:
                t.rmdir()
        os.replace(self.tmp, t)
        os.chmod(t, 0o755 & ~_umask())
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
