"""The one contract between the runner and an experiment package (``exp1a/`` ... ``wrist/``).

An experiment is a package under ``musclesim/experiments/`` entered in the one list
:data:`.registry.EXPERIMENTS`; its ``__init__`` provides :class:`Protocol`:

* ``SCENARIOS`` -- the scenario names it runs (one ``scenarios/<name>.toml`` each; Exp 2 runs two);
  ``TAKES_SPEC`` -- whether ``--set spec.MUSCLE.PARAM`` reaches its muscles; ``TAKES_MAX_SIMS`` --
  whether it stops after ``--max-sims`` new simulations (and resumes from its task record);
  ``WARM`` -- the warm-up functions (``"module:function"``) of the layers above ``sim`` whose numba
  code its runs call, which the runner loads with the kernels before any run
  (:func:`musclesim.sim.warm.warm_up`: on a cold cache compiled in a child process).
* ``SCHEMA`` -- its TOML tables (see :mod:`musclesim.experiments.config`); ``THESIS_KEYS``, ``CLAIM_KEYS`` -- the names of
  the published values and conclusions its TOML must give.
* ``run(cfg, variants, opts) -> Outcome`` -- every simulation of the scenario, on the executor that
  ``opts`` names. Protocols made of independent prescribed-input runs (Exp 1) plan
  :class:`~.base.RunSpec` lists and hand them to :func:`run_planned`; searching or optimising
  protocols (Exp 2, Exp 3, the wrist) drive their own tasks and keep a resumable task record.
* ``analyse(cfg, outcome) -> (results, checks)`` -- numbers and conclusions from the outcome
  (``outcome.series[run id]`` = the columns written to ``series/<id>.csv``).
* ``causes(cid, summary, check, summaries) -> dict`` -- why the published conclusion ``cid`` does
  not hold (:mod:`.causes`: ``cause``, ``also``, ``why``, ``evidence``; ``{}`` for no analysis).
* ``figures(folder, summary, series) -> list[str]`` -- PNGs (paths relative to ``folder``), made
  from saved results only; ``notes(summary) -> str`` -- prose for report.md ("" for none);
  ``tables(summary) -> dict[str, str]`` -- markdown tables for the docs pages (``scripts/*_tables.py``).
* ``scenes() -> dict[str, (build, model)]`` -- what ``musclesim render NAME`` shows of it
  (:func:`musclesim.render.scenes.targets`); ``{}`` for none.

The runner (:mod:`musclesim.app.runner`) calls exactly these, the same way for every experiment.
Defaults for an experiment without causes, tables or scenes: :func:`no_causes`, :func:`no_tables`,
:func:`no_scenes`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, Protocol as _TypingProtocol, runtime_checkable

import numpy as np

from musclesim.executor import get_executor
from musclesim.io import UserError
from musclesim.progress import bar

from .base import RunSpec, check_runs, execute, muscle_params

__all__ = ["RunOptions", "Outcome", "Protocol", "run_planned", "run_recorded", "planned", "preflight", "no_causes",
           "no_tables", "no_scenes"]

Series = dict[str, dict[str, np.ndarray]]
Results = tuple[dict[str, Any], list[dict[str, Any]]]


@dataclass(frozen=True)
class RunOptions:
    """How and where a scenario runs (what ``musclesim run`` was told).

    ``work``: the folder of this scenario's task record while it runs (``--resume`` continues from
    it); ``max_sims``: stop after that many new simulations (protocols with a record);
    ``executor``/``address``/``workers``: :func:`musclesim.executor.get_executor`; ``load``: the
    registry's scenario loader (:func:`.registry.load`), for an experiment that reads another
    scenario's config (``exp1b_dynamic`` its operating point's, ``exp1b``) without importing it."""

    scenario: str
    work: Path
    workers: int = 1
    max_sims: int | None = None
    progress: bool = True
    executor: str = "local"
    address: str | None = None
    load: Callable[..., dict[str, Any]] | None = None


@dataclass
class Outcome:
    """What a protocol's ``run`` returns.

    ``runs``: one JSON-able description per saved series (``id``, ``file`` = ``series/<id>.csv``, ...),
    stored in summary.json; ``series``: ``{run id: {column: array}}``; ``muscles``: the parameter set
    of each model (summary.json ``parameters.muscles``); ``context``: the protocol's own data for
    ``analyse`` (search outcomes, a fit); ``record``: the task record file, copied into the results
    as ``tasks/<scenario>.jsonl`` (None: the protocol keeps none)."""

    runs: list[dict[str, Any]]
    series: Series
    muscles: dict[str, Any]
    context: dict[str, Any] = field(default_factory=dict)
    record: Path | None = None


@runtime_checkable
class Protocol(_TypingProtocol):
    """The interface every module in :data:`.registry.PROTOCOLS` provides (module docstring)."""

    SCENARIOS: tuple[str, ...]
    TAKES_SPEC: bool
    TAKES_MAX_SIMS: bool
    WARM: tuple[str, ...]
    SCHEMA: dict[str, Any]
    THESIS_KEYS: tuple[str, ...]
    CLAIM_KEYS: tuple[str, ...]

    def run(self, cfg: Mapping[str, Any], variants: list[str], opts: RunOptions) -> Outcome:
        """Every simulation of the scenario for the muscle ``variants``, on the executor ``opts`` names."""

    def analyse(self, cfg: Mapping[str, Any], outcome: Outcome) -> Results:
        """``(results, checks)`` from the outcome: the numbers compared with the published values, and each
        published conclusion with ``holds`` and the numbers behind it."""

    def figures(self, folder: Path, summary: Mapping[str, Any], series: Mapping[str, Any]) -> list[str]:
        """Draw the scenario's figures into ``folder/figures`` from saved results only; their paths
        relative to ``folder``."""

    def notes(self, summary: Mapping[str, Any]) -> str:
        """Prose for ``report.md`` (readings, gaps, caveats); ``""`` for none."""

    def causes(self, cid: str, summary: Mapping[str, Any], check: Mapping[str, Any],
               summaries: Mapping[str, Mapping[str, Any]]) -> dict[str, Any]:
        """Why check ``cid`` of ``summary`` does not hold: ``cause``, ``also``, ``why``, ``evidence``
        (:func:`.causes.explain`), read from summaries only (``summaries``: every scenario of the run,
        for evidence from another part); ``{}`` where it has no analysis."""

    def tables(self, summary: Mapping[str, Any]) -> dict[str, str]:
        """Markdown tables of a finished run for the docs pages (name -> table); ``{}`` for none."""

    def scenes(self) -> dict[str, tuple[Callable[..., Any], str]]:
        """``musclesim render`` scenes of this experiment: name -> ``(build(kind, quick), model)``
        (:func:`musclesim.render.scenes.targets`); ``{}`` for none."""


def no_causes(cid: str, summary: Mapping[str, Any], check: Mapping[str, Any],
              summaries: Mapping[str, Mapping[str, Any]]) -> dict[str, Any]:
    """The ``causes`` of an experiment that analyses none of its failing checks: ``{}``."""
    return {}


def no_tables(summary: Mapping[str, Any]) -> dict[str, str]:
    """The ``tables`` of an experiment with no docs tables: ``{}``."""
    return {}


def no_scenes() -> dict[str, tuple[Callable[..., Any], str]]:
    """The ``scenes`` of an experiment that ``musclesim render`` does not show: ``{}``."""
    return {}


def _execute_all(specs: list[RunSpec], opts: RunOptions) -> Series:
    out: Series = {}
    with bar(total=len(specs), desc=opts.scenario, unit="run", enabled=opts.progress) as pbar:
        if opts.executor == "local" and (opts.workers <= 1 or len(specs) == 1):
            for spec in specs:
                pbar.set_postfix_str(spec.id, refresh=False)
                out[spec.id] = execute(spec)
                pbar.update(1)
            return out
        n = min(opts.workers, len(specs)) if opts.executor == "local" else opts.workers
        with get_executor(opts.executor, workers=n, address=opts.address) as ex:
            for sid, res in ex.map(execute, {spec.id: spec for spec in specs}):
                out[sid] = res
                pbar.set_postfix_str(sid, refresh=False)
                pbar.update(1)
    return {spec.id: out[spec.id] for spec in specs}


def planned(plan: Callable[[Mapping[str, Any], list[str]], list[RunSpec]], cfg: Mapping[str, Any],
            variants: list[str]) -> list[RunSpec]:
    """``plan(cfg, variants)``, every run checked before any starts (:func:`.base.check_runs`). A
    ``ValueError`` is the scenario's fault (its file or its ``--set`` values): a :class:`UserError`
    naming the file. A ``--set`` refusal names the key itself."""
    try:
        specs = plan(cfg, variants)
        check_runs(specs, cfg)
    except ValueError as exc:
        raise UserError(f"{cfg['file']}: {exc}") from None
    return specs


def preflight(module: Any, cfg: Mapping[str, Any], variants: list[str]) -> None:
    """Everything of one scenario that can be checked without simulating, before any work of a run
    (:func:`musclesim.app.runner.check_parts` calls it for every part of a suite first): a planned
    protocol's runs (:func:`planned`), and a protocol's own ``preflight(cfg, variants)`` where it
    has one (Exp 2: the joints and sites it names, every region's muscles on the model)."""
    if hasattr(module, "plan"):
        planned(module.plan, cfg, variants)
    if hasattr(module, "preflight"):
        module.preflight(cfg, variants)


def run_planned(plan: Callable[[Mapping[str, Any], list[str]], list[RunSpec]], cfg: Mapping[str, Any],
                variants: list[str], opts: RunOptions) -> Outcome:
    """``run`` of a protocol of independent runs: ``plan(cfg, variants)`` -> :class:`RunSpec` list,
    each executed (in order, or on the executor), described, and the parameters of each model's first
    run. A ``ValueError`` of the plan is the scenario file's fault: a :class:`UserError` naming it."""
    specs = planned(plan, cfg, variants)
    series = _execute_all(specs, opts)
    first: dict[str, RunSpec] = {}
    for spec in specs:
        first.setdefault(spec.variant, spec)
    return Outcome(runs=[spec.describe() for spec in specs], series=series,
                   muscles={v: muscle_params(s) for v, s in first.items()})


def run_recorded(cfg: Mapping[str, Any], tasks: dict[str, dict[str, Any]], fn: Callable[[Mapping[str, Any]], Any],
                 opts: RunOptions) -> tuple[dict[str, Any], Path, float]:
    """``run`` of a protocol of independent recorded tasks: every ``fn(args)`` of ``tasks`` (key ->
    plain, picklable arguments) not yet in ``opts.work/tasks.jsonl``, on the executor ``opts`` names,
    each result recorded as it arrives (a stopped run resumes; a record made with other tasks is
    refused). Returns ``({key: result} in the order of tasks, record path, wall seconds)``."""
    import time

    from musclesim.executor import TaskRecord, config_fingerprint

    work = Path(opts.work)
    work.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    record = TaskRecord(work / "tasks.jsonl")
    try:
        record.bind_config(config_fingerprint(tasks), f"configuration of {Path(cfg['file']).name}")
        todo = {k: a for k, a in tasks.items() if k not in record}
        with bar(total=len(todo), desc=Path(cfg["file"]).stem, unit="task", enabled=opts.progress) as pbar:
            with get_executor(opts.executor, workers=min(opts.workers, max(len(todo), 1)),
                              address=opts.address) as ex:
                for key, res in ex.map(fn, todo):
                    record.add(key, res)
                    pbar.update(1)
        done = {k: record.done[k] for k in tasks}
    finally:
        record.close()
    return done, work / "tasks.jsonl", time.perf_counter() - t0
