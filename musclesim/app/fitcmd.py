"""``musclesim fit RECORDINGS --out DIR``: fit every subject of a recording file and write the results.

The folder (built atomically, :class:`musclesim.io.ResultsDir`) holds::

    fit.json              per subject x condition {h, f1, g1, g3, vaf, stderr, ...}, the shared hand
                          parameters, per-trial fits with correlation matrices, the skipped trials, the
                          group summary (mean +- sd per torque level and velocity, VAF beside [V]'s)
    summary.json          the same numbers in the scenario-results layout, so 'musclesim report DIR'
                          rebuilds figures and report.md from the saved files
    series/fit_*.csv      per trial: t_from_onset_s, torque_smoothed_Nm, torque_raw_Nm, torque_fit_Nm
    figures/*.png, report.md

While it runs, every finished subject is appended to a task record ``.<DIR>.tasks/fit.jsonl``
beside the folder (:class:`musclesim.executor.TaskRecord`); a stopped fit (Ctrl-C, lost cluster,
killed machine) continues with ``--resume`` and fits only the subjects not recorded. The record is
tied to the recording file's content and the fit options, and removed once the folder is written.
"""

from __future__ import annotations

import shutil
import sys
from pathlib import Path
from typing import Any, Callable, Mapping

import musclesim

from ..executor import TaskRecord, config_fingerprint
from ..experiments import registry
from ..experiments import wrist as protocol
from ..io import ResultsDir, UserError, refuse_input_as_output, results_lock, shorten, write_json, write_series
from ..wrist.fitting import SOLVERS, split_holdable
from ..wrist.fitset import fit_options_from_config, fit_set
from ..wrist.model import load_setup
from ..wrist.recordings import read_recordings
from . import options as opt
from . import report
from .runner import work_dir

__all__ = ["fit_recordings", "write_fit"]


def write_fit(folder: Path, fit: dict[str, Any], *, cfg: Mapping[str, Any], seed: int, workers: int) -> dict[str, Any]:
    """Write fit.json, the series and summary.json into ``folder``; returns the summary."""
    series = fit.pop("series")
    (folder / "series").mkdir(parents=True, exist_ok=True)
    runs = []
    for sid, (cols, tr) in series.items():
        write_series(folder / "series" / f"{sid}.csv", cols)
        runs.append({"id": sid, "file": f"series/{sid}.csv", "kind": "fit", "subject": tr["trial"].split("/")[0],
                     "condition": tr["condition"], "velocity": tr["velocity"], "initial_torque": tr["initial_torque"],
                     "repetition": tr["repetition"]})
    write_json(folder / "fit.json", fit)
    results, checks = protocol.fit_results(cfg, fit)
    summary = {
        "scenario": "wrist", "kind": "fit",
        "description": f"Huxley parameter fit of {fit['source']} ([V] III)",
        "models": ["huxley"],
        "parameters": {"config": {"source": cfg["source"], "recordings": fit["source"], "fit": fit["options"]},
                       "workers": workers, "quick": False},
        "results": results, "thesis": cfg["thesis"], "checks": checks, "checks_skipped": [],
        "version": musclesim.__version__, "seed": seed, "wall_seconds": fit["wall_seconds"], "runs": runs,
    }
    write_json(folder / "summary.json", summary)
    return summary


def fit_recordings(recordings: Path, out: Path, *, workers: int = 1, seed: int = 0, n_starts: int | None = None,
                   force: bool = False, progress: bool = True, log: Callable[[str], None] | None = None,
                   executor: str = "local", address: str | None = None, resume: bool = False,
                   solver: str | None = None) -> Path:
    """The ``musclesim fit`` command: read, validate, fit, write ``out``; returns ``out``.

    ``resume``: continue from the task record of a stopped fit into ``out`` (module docstring);
    without it an old record is discarded."""
    log = log or (lambda msg: print(msg, file=sys.stderr))
    refuse_input_as_output(Path(out), [Path(recordings)], "--out")  # before anything is read or removed
    workers = opt.count(workers, "--workers")
    seed = opt.seed(seed)
    if n_starts is not None:
        n_starts = opt.count(n_starts, "--starts")
    cfg = registry.load("wrist")
    if solver not in (None, *SOLVERS):
        raise UserError(f"--solver {solver}: must be one of {', '.join(SOLVERS)}")
    opts = fit_options_from_config(cfg, seed=seed, n_starts=n_starts, solver=solver)
    recs = read_recordings(recordings, window=opts.window, baseline=opts.baseline, strict=False)
    recs = split_holdable(recs, opts, load_setup(n_bins=opts.n_bins))
    if not recs.trials:
        raise UserError(f"{recordings}: no trial can be fitted; " + "; ".join(s["reason"] for s in recs.skipped[:3]))
    for s in recs.skipped:
        log(f"musclesim fit: skipped trial {s['trial']}: {s['reason']}")
    if recs.ignored_columns:
        log(f"musclesim fit: columns not used: {shorten(recs.ignored_columns)}")
    with results_lock(out):  # one run at a time into a folder and its task record
        work = work_dir(Path(out))
        if resume and not (work / "fit.jsonl").is_file():
            raise UserError(f"--resume: nothing to resume for --out {out} (no record {work / 'fit.jsonl'}); "
                            f"run without --resume")
        if not resume and work.exists():
            shutil.rmtree(work)
        with ResultsDir(out, force=force, inputs=[recordings]) as tmp:
            with TaskRecord(work / "fit.jsonl") as record:
                # the options, then the recording file's bytes: a record of other data or options is refused
                options = f"--starts {opts.n_starts} --seed {seed} --solver {opts.solver}"
                record.bind_config(config_fingerprint(opts.to_json(), files=(recordings,)),
                                   f"recording file or fit options ({recordings})", options=options)

                def n_fitted() -> int:
                    return sum(s in record for s in recs.subjects)

                if resume:
                    log(f"musclesim fit: resuming, {n_fitted()} of {len(recs.subjects)} subject(s) already fitted")
                try:
                    fit = fit_set(recs, opts, workers=workers, progress=progress, executor=executor, address=address,
                                  record=record)
                except BaseException:
                    kept = n_fitted()
                    if kept:
                        again = f"musclesim fit {recordings} --out {out} {options}"
                        if executor != "local":
                            again += f" --executor {executor} --address {address}"
                        log(f"musclesim fit: {kept} fitted subject(s) are kept in {work}; continue with "
                            f"'{again} --resume'")
                    raise
            write_fit(tmp, fit, cfg=cfg, seed=seed, workers=workers)
            report.build([tmp], tmp / "report.md", display_root=out)
        shutil.rmtree(work, ignore_errors=True)
    return Path(out)
