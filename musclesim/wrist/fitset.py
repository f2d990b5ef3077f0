"""Fitting a whole recording set: one executor task per subject, the group summary and the
identifiability of the parameters; the fit options from ``scenarios/wrist.toml``.

Used by the wrist scenario's demo fit (:mod:`musclesim.experiments.wrist`) and by the
``musclesim fit`` command (:mod:`musclesim.app.fitcmd`, which writes the results folder).
"""

from __future__ import annotations

import re
import time
from typing import Any, Mapping

import numpy as np

from musclesim.executor import get_executor
from musclesim.progress import bar

from .fitting import FitOptions, fit_subject_task, group_summary, identifiability
from .model import load_setup, warm
from .recordings import RecordingSet

__all__ = ["fit_set", "fit_options_from_config", "series_id"]


def fit_options_from_config(cfg: Mapping[str, Any], *, seed: int = 0, n_starts: int | None = None,
                            solver: str | None = None) -> FitOptions:
    """:class:`FitOptions` from the ``[fit]``, ``[simulation]`` and ``[subject.nominal]`` tables of
    ``scenarios/wrist.toml``."""
    f = cfg["fit"]
    return FitOptions(window=f["window"], savgol_window=f["savgol_window"], savgol_order=f["savgol_order"],
                      n_starts=f["n_starts"] if n_starts is None else int(n_starts), probe_nfev=f["probe_nfev"],
                      max_nfev=f["max_nfev"], start_spread=f["start_spread"], bound_factor=f["bound_factor"],
                      n_bins=cfg["simulation"]["n_bins"], nominal=dict(cfg["subject"]["nominal"]), seed=seed,
                      solver=solver or "trf")


def series_id(subject: str, condition: str, repetition: int) -> str:
    """The series file id of one fitted trial (characters outside ``[A-Za-z0-9_.-]`` replaced)."""
    raw = f"fit_{subject}_{condition}_rep{repetition}"
    return re.sub(r"[^A-Za-z0-9_.-]+", "-", raw)


def _to_record(res: Mapping[str, Any]) -> dict[str, Any]:
    """A subject's result with its series arrays as lists (JSON)."""
    out = dict(res)
    out["series"] = {k: {n: np.asarray(v).tolist() for n, v in cols.items()} for k, cols in res["series"].items()}
    return out


def _from_record(res: Mapping[str, Any]) -> dict[str, Any]:
    out = dict(res)
    out["series"] = {k: {n: np.asarray(v, dtype=float) for n, v in cols.items()} for k, cols in res["series"].items()}
    return out


def fit_set(recs: RecordingSet, opts: FitOptions, *, workers: int = 1, progress: bool = True,
            executor: str = "local", address: str | None = None, record: Any = None) -> dict[str, Any]:
    """Fit every subject of ``recs`` (one executor task per subject); returns the fit.json content
    (with ``series``: per trial arrays, removed before writing). ``record``: a
    :class:`~musclesim.executor.TaskRecord`; subjects in it are not fitted again, new ones are added."""
    t0 = time.perf_counter()
    subjects = recs.subjects
    load_setup(n_bins=opts.n_bins)  # compile the model once before forking workers (cached)
    results: dict[str, Any] = {}
    if record is not None:
        results = {s: _from_record(record.done[s]) for s in subjects if s in record}
    tasks = {s: (recs.of_subject(s), opts) for s in subjects if s not in results}
    if executor == "local" and min(workers, len(tasks)) > 1:
        # and the reduced model's loop: on a cold numba cache each forked worker would compile it
        # (~45 s on 2 cores), all at the same time
        warm()
    with bar(total=len(subjects), initial=len(results), desc="fit", unit="subject", enabled=progress) as pbar:
        if tasks:
            with get_executor(executor, workers=min(max(1, workers), len(tasks)), address=address) as ex:
                for key, res in ex.map(fit_subject_task, tasks):
                    results[key] = res
                    if record is not None:
                        record.add(key, _to_record(res))
                    pbar.set_postfix_str(f"{key}: VAF {np.mean([t['vaf'] for t in res['trials']]):.1f} %",
                                         refresh=False)
                    pbar.update(1)
    per_subject = [results[s] for s in subjects]
    series = {}
    for r in per_subject:
        for tr in r["trials"]:
            series[series_id(r["subject"], tr["condition"], tr["repetition"])] = (r["series"][tr["trial"]], tr)
        del r["series"]
    all_corr = [np.array(t["correlation"]) for r in per_subject for t in r["trials"]]
    return {
        "source": recs.source,
        "options": opts.to_json(),
        "subjects": {r["subject"]: r for r in per_subject},
        "skipped_trials": recs.skipped,
        "ignored_columns": recs.ignored_columns,
        "group": group_summary(per_subject),
        "identifiability": identifiability(all_corr),
        "wall_seconds": time.perf_counter() - t0,
        "series": series,
    }
