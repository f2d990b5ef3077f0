"""Run a scenario (or a suite of them) into a results folder: series, summary.json, figures, report.md.

The folder is written under a temporary name and renamed when complete (:class:`musclesim.io.ResultsDir`),
so an interrupted run leaves nothing that looks finished.
"""

from __future__ import annotations

import contextlib
import copy
import shutil
import time
from dataclasses import dataclass, replace
from datetime import datetime
from pathlib import Path
from typing import Any, Iterator

import musclesim

from . import options as opt
from . import report
from .. import resources
from ..experiments import ensemble as ens
from ..experiments import registry
from ..experiments.overrides import Overrides, check_spec
from ..experiments.protocol import RunOptions, preflight
from ..experiments.variants import MUSCLE_CHOICES, VARIANTS, select_variants
from ..executor import EXECUTORS, ClusterLost, TaskRecord
from ..sim import warm
from ..io import ResultsDir, UserError, results_lock, write_json, write_series

__all__ = ["RunRequest", "run", "run_scenario_into", "default_out", "ENSEMBLE_MAX", "check_parts", "check_resume"]

#: the largest --ensemble (a Wilson interval at n = 10 000 is +-1 %; more buys nothing here)
ENSEMBLE_MAX = 10_000


def default_out(name: str, *, now: datetime | None = None) -> Path:
    """``results/<name>-<YYYYmmdd-HHMMSS>`` under the current folder."""
    stamp = (now or datetime.now()).strftime("%Y%m%d-%H%M%S")
    return Path("results") / f"{name}-{stamp}"


@dataclass(frozen=True)
class RunRequest:
    """Everything ``musclesim run`` was told, once: the one argument of :func:`run`.

    ``name``: a scenario or a suite; ``muscle``: one kind or ``all``; ``out``: the results folder
    (default ``results/<name>-<timestamp>``); ``quick`` / ``full``: the scenario files' ``[quick]`` /
    ``[full]`` tables; ``seed``; ``workers``: local processes (with ``executor="dask"``: workers to wait
    for at ``address``); ``force``: replace ``out``; ``progress``: progress bars; ``resume``: continue
    the stopped run in ``out``; ``max_sims``: stop a searching scenario after that many new
    simulations; ``overrides``: ``--set`` (:mod:`musclesim.experiments.overrides`); ``ensemble``: N
    variants with drawn muscle parameters (:mod:`musclesim.experiments.ensemble`)."""

    name: str
    muscle: str = "all"
    out: Path | None = None
    quick: bool = False
    full: bool = False
    seed: int = 0
    workers: int = 1
    force: bool = False
    progress: bool = True
    resume: bool = False
    max_sims: int | None = None
    executor: str = "local"
    address: str | None = None
    overrides: Overrides | None = None
    ensemble: int | None = None


def run_scenario_into(folder: Path, name: str, req: RunRequest, *, work: Path | None = None,
                      cfg: dict[str, Any] | None = None) -> dict[str, Any]:
    """Simulate scenario ``name`` (``req.name`` or a part of that suite) as ``req`` says and write its
    series and summary.json into ``folder`` (which exists).

    ``cfg``: the scenario's config as :func:`check_parts` loaded it (loaded here when None: the file is
    read and validated once per run). ``req.ensemble``: then run that many variants with drawn muscle
    parameters (:mod:`musclesim.experiments.ensemble`, record ``work/<name>.ensemble/``); summary.json
    gets ``ensemble`` and every check ``ensemble = {fraction, ci95, n}``. ``req.overrides``: ``--set``
    (only for a single scenario), applied to the scenario file and its muscles, validated before
    anything runs and recorded in summary.json.

    Every experiment runs through the one contract of :mod:`musclesim.experiments.protocol`:
    ``run(cfg, variants, opts) -> Outcome``, then ``analyse(cfg, outcome)``, then its ``causes``.
    ``work``: folder for the resumable task records (``work/<name>/``) of protocols that keep one
    (exp2a/exp2b, exp3, wrist); ``req.max_sims``: stop such a protocol after that many new
    simulations (it resumes from ``work``); ``req.executor``/``req.address``: where the simulations
    run (:func:`musclesim.executor.get_executor`)."""
    t0 = time.perf_counter()
    mod = registry.protocol(name)
    overrides = req.overrides if name == req.name else None
    if cfg is None:
        cfg = registry.load(name, quick=req.quick, overrides=overrides, full=req.full)
    cfg = copy.deepcopy(cfg)
    cfg["seed"] = req.seed
    variants = select_variants(cfg["models"], req.muscle)
    if not variants:
        raise UserError(f"scenario {name!r} has no model of kind {req.muscle!r}; its models: {', '.join(cfg['models'])}")
    if overrides and overrides.spec:
        check_spec(overrides.spec, variants)
    warm.plan(VARIANTS[v].kind for v in variants)  # the kernels are loaded for these kinds only
    work = Path(work) if work is not None else folder / ".work"
    opts = RunOptions(scenario=name, work=work / name, workers=req.workers, max_sims=req.max_sims,
                      progress=req.progress, executor=req.executor, address=req.address, load=registry.load)
    outcome = mod.run(cfg, variants, opts)
    (folder / "series").mkdir(parents=True, exist_ok=True)
    for r in outcome.runs:
        write_series(folder / r["file"], outcome.series[r["id"]])
    if outcome.record is not None:
        (folder / "tasks").mkdir(exist_ok=True)
        shutil.copyfile(outcome.record, folder / "tasks" / f"{name}.jsonl")
    runs, muscles = outcome.runs, outcome.muscles
    results, checks = mod.analyse(cfg, outcome)
    ensemble_summary = None
    if req.ensemble:
        ensemble_summary = ens.run(name, req.ensemble, req.seed, variants=variants, quick=req.quick,
                                   sets=(overrides or Overrides()).given, work=work / f"{name}.ensemble",
                                   workers=req.workers, executor=req.executor, address=req.address,
                                   progress=req.progress)
        record = work / f"{name}.ensemble" / "tasks.jsonl"
        if record.is_file():
            (folder / "tasks").mkdir(exist_ok=True)
            shutil.copyfile(record, folder / "tasks" / f"{name}.ensemble.jsonl")
        for c in checks:
            e = ensemble_summary.get("checks", {}).get(c["id"])
            if e is not None:
                c["ensemble"] = {"fraction": e["fraction"], "ci95": e["ci95"], "n": e["n"]}
    tested = {c["id"] for c in checks}
    skipped = [{"id": k, "claim": c["claim"], "source": c["source"],
                "reason": f"needs models that did not run (ran: {', '.join(variants)})"}
               for k, c in cfg["claims"].items() if k not in tested]
    summary = {
        "scenario": name,
        "description": cfg["description"],
        "models": variants,
        "parameters": {"config": {k: v for k, v in cfg.items() if k not in ("thesis", "claims")},
                       "muscles": muscles,
                       "quick": req.quick, "full": cfg["full"], "workers": req.workers, "executor": req.executor,
                       "overrides": (overrides or Overrides()).record()},
        "results": results,
        "thesis": cfg["thesis"],
        "checks": checks,
        "checks_skipped": skipped,
        "version": musclesim.__version__,
        "versions": resources.package_versions(),
        "seed": req.seed,
        "wall_seconds": time.perf_counter() - t0,
        "runs": runs,
    }
    if ensemble_summary is not None:
        summary["ensemble"] = ensemble_summary
    registry.annotate({name: summary})
    write_json(folder / "summary.json", summary)
    return summary


@contextlib.contextmanager
def _resumable_on_cluster_loss(target: Path, work: Path) -> Iterator[None]:
    """Turn a lost cluster into one line that says what was kept and how to continue."""
    try:
        yield
    except ClusterLost as exc:
        if any(work.glob("*/tasks.jsonl")):
            raise ClusterLost(f"{exc}; the finished simulations are recorded in {work}: restart the cluster "
                              f"and continue with --resume {target}") from None
        raise ClusterLost(f"{exc}; this scenario keeps no task record: run it again when the cluster is back") from None


def work_dir(target: Path) -> Path:
    """Where an unfinished run into ``target`` keeps its task records: ``.<name>.tasks`` beside it."""
    target = Path(target)
    return target.parent / f".{target.name}.tasks"


def run(req: RunRequest) -> Path:
    """Run scenario or suite ``req.name`` as ``req`` says; returns the finished results folder.

    A suite writes one sub-folder per scenario, a summary.json of its own (``scenario`` = the suite,
    ``results``/``checks`` gathered per scenario) and one report.md.

    Protocols with a task record (exp2a/exp2b) record every finished simulation in
    ``.<out>.tasks/`` beside ``out`` while they run. ``req.resume``: continue from that record (or
    from the ``tasks/`` copy inside a finished ``out``), redoing nothing recorded; without it a stale
    record is discarded. ``req.max_sims``: stop after that many new simulations (resume later).
    ``req.executor``: ``local`` (``workers`` processes) or ``dask`` (the cluster at ``address``);
    losing the cluster leaves the task records for ``resume``. ``req.ensemble``: N more runs of each
    scenario with drawn muscle parameters (:mod:`musclesim.experiments.ensemble`; resumable the same
    way). Every option is checked against every scenario it runs before any work
    (:func:`check_parts`), and each scenario file is read once."""
    name = req.name
    if req.muscle not in MUSCLE_CHOICES:
        raise UserError(f"unknown muscle {req.muscle!r}; valid: {', '.join(MUSCLE_CHOICES)}")
    parts = registry.resolve(name)
    if req.overrides and name in registry.SUITES:
        raise UserError(f"--set changes one scenario: run the part of {name!r} you want to change "
                        f"({', '.join(parts)}) with --set, e.g. musclesim run {parts[0]} --set ...")
    if req.quick and req.full:
        raise UserError("--quick and --full exclude each other: give one")
    cfgs = check_parts(name, parts, muscle=req.muscle, quick=req.quick, full=req.full, overrides=req.overrides,
                       max_sims=req.max_sims)
    changes: dict[str, Any] = {"workers": opt.count(req.workers, "--workers"), "seed": opt.seed(req.seed)}
    if req.max_sims is not None:
        changes["max_sims"] = opt.count(req.max_sims, "--max-sims")
    if req.ensemble is not None:
        changes["ensemble"] = opt.count(req.ensemble, "--ensemble", hi=ENSEMBLE_MAX)
        ens.load_table()  # a malformed table fails here, before anything runs
    if req.executor not in EXECUTORS:
        raise UserError(f"unknown executor {req.executor!r}; valid: {', '.join(EXECUTORS)}")
    if req.resume and req.out is None:
        raise UserError("--resume needs the results folder of the run to continue")
    target = Path(req.out) if req.out is not None else default_out(name)
    req = replace(req, out=target, **changes)
    with results_lock(target):  # one run at a time into a folder and its task record
        _run_locked(req, parts, cfgs)
    return target


def check_parts(name: str, parts: list[str], *, muscle: str, quick: bool, full: bool,
                overrides: Overrides | None, max_sims: int | None) -> dict[str, dict[str, Any]]:
    """Every option checked against every scenario ``name`` runs, before any work (a suite checks all
    its parts first): each part's file and ``--set`` values load, each part has a model of kind
    ``muscle``, what each part can check without simulating holds (:func:`musclesim.experiments.protocol.preflight`: its
    runs' muscles and lengths, the joints it names), and ``--max-sims`` is refused where no part
    takes it. Returns every part's config (``{part: cfg}``), read once for the whole run."""
    missing = []
    cfgs: dict[str, dict[str, Any]] = {}
    chosen: dict[str, list[str]] = {}
    for part in parts:
        cfg = registry.load(part, quick=quick, overrides=overrides if name not in registry.SUITES else None,
                            full=full)
        cfgs[part] = cfg
        chosen[part] = select_variants(cfg["models"], muscle)
        if not chosen[part]:
            missing.append((part, cfg["models"]))
        elif overrides and overrides.spec:
            check_spec(overrides.spec, chosen[part])
    if missing:
        part, models = missing[0]
        having = [p for p in parts if p not in {m[0] for m in missing}]
        where = (f"; run a part that has it ({', '.join(having)})" if having else "")
        raise UserError(f"--muscle {muscle}: scenario {part!r}{f' (part of {name!r})' if part != name else ''} "
                        f"has no model of kind {muscle!r}; its models: {', '.join(models)}{where}")
    if max_sims is not None and not any(registry.protocol(p).TAKES_MAX_SIMS for p in parts):
        raise UserError(f"--max-sims {max_sims}: scenario {name!r} runs a fixed set of simulations; --max-sims "
                        f"applies to {', '.join(registry.taking('TAKES_MAX_SIMS'))}")
    # the kernels of every kind the run uses, before the pre-flight calls any: on a cold cache they are
    # compiled in a child process and loaded from the cache here, so that a first run computes with
    # the same machine code as every later one (musclesim.sim.warm)
    warm.warm_up(kinds=dict.fromkeys(VARIANTS[v].kind for vs in chosen.values() for v in vs),
                 extra=[f for part in parts for f in registry.protocol(part).WARM])
    for part in parts:  # its runs, muscles, joints: before any part runs
        preflight(registry.protocol(part), copy.deepcopy(cfgs[part]), chosen[part])
    return cfgs


def _records(work: Path) -> dict[str, int]:
    """The task records in ``work``: ``{record name: finished tasks}`` (``exp2a``, ``exp2a.ensemble``, ...)."""
    out = {}
    for rec in sorted(work.glob("*/tasks.jsonl")):
        with TaskRecord(rec, readonly=True) as r:
            out[rec.parent.name] = sum(not k.startswith("__") for k in r.done)
    return out


def check_resume(work: Path, target: Path, name: str, parts: list[str], ensemble: int | None) -> None:
    """``--resume`` never deletes a record it did not make: a record of another scenario, or an
    ensemble's record resumed without ``--ensemble``, is refused with the options that resume it."""
    for rec, n in _records(work).items():
        base, is_ens = (rec[:-len(".ensemble")], True) if rec.endswith(".ensemble") else (rec, False)
        if base not in parts:
            raise UserError(f"--resume {target}: its task record {work / rec} holds {n} finished task(s) of "
                            f"scenario {base!r}, not of {name!r}; resume it with 'musclesim run {base} "
                            f"--resume {target}' and the options of that run, or choose another --out")
        if is_ens and ensemble is None:
            raise UserError(f"--resume {target}: its task record {work / rec} holds {n} finished ensemble "
                            f"variant(s) of {base!r}; resume with --ensemble N (the N of the stopped run) "
                            f"and --resume {target}")


def _run_locked(req: RunRequest, parts: list[str], cfgs: dict[str, dict[str, Any]]) -> None:
    """:func:`run` once the folder's lock is held (``req.out`` set)."""
    name, target, force, resume = req.name, Path(req.out), req.force, req.resume
    work = work_dir(target)
    copied = False
    if resume:
        done_tasks = target / "tasks"
        if not work.is_dir() and not done_tasks.is_dir():
            raise UserError(f"--resume {target}: nothing to resume (no record in {work} or {done_tasks}); "
                            f"run without --resume")
        if not work.is_dir() and not force:
            raise UserError(f"--resume {target}: this run has finished (its record is in {done_tasks}); nothing "
                            f"to resume. To recompute it from that record, replacing the folder, add --force")
        if not work.is_dir():  # a finished run (with --force): start from its copy of the record
            copied = True
            work.mkdir(parents=True)
            for f in done_tasks.glob("*.jsonl"):
                (work / f.stem).mkdir()
                shutil.copyfile(f, work / f.stem / "tasks.jsonl")
                saved = target / f.stem / "series" if (target / f.stem).is_dir() else target / "series"
                if saved.is_dir():  # the example series the record refers to
                    shutil.copytree(saved, work / f.stem / "series")
    elif work.exists():
        shutil.rmtree(work)
    try:
        if resume:
            check_resume(work, target, name, parts, req.ensemble)
        _run_into(req, parts, cfgs, work)
    except BaseException:
        if copied:  # the finished folder keeps its own record: leave nothing beside it
            shutil.rmtree(work, ignore_errors=True)
        raise
    shutil.rmtree(work, ignore_errors=True)  # the result holds its own copy of every record


def _run_into(req: RunRequest, parts: list[str], cfgs: dict[str, dict[str, Any]], work: Path) -> None:
    name, target = req.name, Path(req.out)
    with _resumable_on_cluster_loss(target, work), ResultsDir(target, force=req.force) as tmp:
        if name in registry.SUITES:
            t0 = time.perf_counter()
            summaries = {}
            for part in parts:
                sub = tmp / part
                sub.mkdir()
                summaries[part] = run_scenario_into(sub, part, req, work=work, cfg=cfgs[part])
            # causes with evidence from the other parts (e.g. exp1b from exp1b_dynamic), rewritten
            registry.annotate(summaries)
            for part, s in summaries.items():
                write_json(tmp / part / "summary.json", s)
            models: list[str] = []
            for s in summaries.values():
                models += [m for m in s["models"] if m not in models]
            suite = {
                "scenario": name,
                "description": registry.SUITE_DESCRIPTIONS[name],
                "models": models,
                "parameters": {"parts": parts, "quick": req.quick, "full": req.full, "muscle": req.muscle,
                               "workers": req.workers, "executor": req.executor, "ensemble": req.ensemble},
                "results": {p: s["results"] for p, s in summaries.items()},
                "thesis": {p: s["thesis"] for p, s in summaries.items()},
                "checks": [{**c, "scenario": p} for p, s in summaries.items() for c in s["checks"]],
                "version": musclesim.__version__,
                "versions": resources.package_versions(),
                "seed": req.seed,
                "wall_seconds": time.perf_counter() - t0,
                "parts": {p: {"folder": p, "wall_seconds": s["wall_seconds"]} for p, s in summaries.items()},
            }
            write_json(tmp / "summary.json", suite)
        else:
            run_scenario_into(tmp, name, req, work=work, cfg=cfgs[name])
        report.build([tmp], tmp / "report.md", display_root=target)

