"""Experiment 3 (optimised reaches): the simulations of the scenario (``run``; the
:class:`~musclesim.experiments.protocol.Protocol` contract)."""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from musclesim.executor import TaskRecord, config_fingerprint, get_executor
from musclesim.progress import bar

from ..config import ScenarioError
from .optimiser import SimulationBudget, de_task, evaluate, sweep_points
from ..protocol import Outcome, RunOptions
from .reach_sim import PARAM_NAMES, ReachProblem, built, problem_for, reach_targets, simulate_reach, still_cost
from .config import THESIS_MODELS, of


# ---- the protocol contract (.protocol): run -> analyse -> figures
def _bounds(cfg: Mapping[str, Any]) -> list[tuple[float, float]]:
    b = of(cfg).optimiser.bounds
    out = []
    for name in PARAM_NAMES:
        v = getattr(b, name)
        if not isinstance(v, tuple) or not v[0] < v[1]:
            shown = list(v) if isinstance(v, tuple) else v  # as the file gives it
            raise ValueError(f"optimiser.bounds.{name} = {shown!r}: expected [lower, upper] with lower < upper")
        out.append((float(v[0]), float(v[1])))
    return out


def _thesis_vectors(cfg: Mapping[str, Any]) -> dict[str, list[float]]:
    """The published optima ``{model: [a, b, c, d]}`` from the ``[thesis.<model>_<param>]`` entries."""
    out = {}
    for m in THESIS_MODELS:
        keys = [f"{m}_{n}" for n in PARAM_NAMES]
        if all(k in cfg["thesis"] and not isinstance(cfg["thesis"][k]["value"], list) for k in keys):
            out[m] = [float(cfg["thesis"][k]["value"]) for k in keys]
    return out


def _muscle_params(p: ReachProblem) -> dict[str, Any]:
    b = built(p)
    return {bm.name: {"kind": bm.kind, "tendon": bm.tendon, "l_rest": bm.l_rest, **dataclasses.asdict(bm.muscle.params)}
            for bm in b.sim.muscles.muscles}


def fingerprint(cfg: Mapping[str, Any]) -> str:
    """Hash of everything that decides a recorded result (the seed too; not models, thesis values, claims)."""

    keys = ("arm", "reach", "muscle_group", "simulation", "controller", "optimiser")
    return config_fingerprint({"seed": cfg.get("seed", 0), **{k: cfg[k] for k in keys}})


def restart_seed(seed: int, reach_index: int, restart: int) -> int:
    """The differential-evolution seed of one (reach, restart): the same for every model (paired
    comparisons start from the same population), independent streams for different pairs."""
    return int(np.random.SeedSequence([int(seed), int(reach_index), int(restart)]).generate_state(1)[0])


def _de_tasks(problems, reaches, variants, bounds, opt, seed):
    tasks = {}
    for v in variants:
        for ri, rch in enumerate(reaches):
            for k in range(int(opt["restarts"])):
                tasks[f"de/{v}/{rch['id']}/{k}"] = (problems[v, rch["id"]], bounds, dict(opt),
                                                   restart_seed(seed, ri, k))
    return tasks


def _run_des(tasks, ex, record, budget, progress):
    """Every optimisation as one executor task, recorded as it finishes; with ``--max-sims``, in waves
    of one task per worker so that the run stops soon after the limit."""
    out = {k: record.done[k] for k in tasks if k in record}
    budget.reused += sum(int(r["nfev"]) for r in out.values())
    todo = [k for k in tasks if k not in out]
    wave = len(todo) if budget.max_new is None else max(1, int(getattr(ex, "workers", 1)))
    with bar(total=len(tasks), initial=len(out), desc="exp3 DE", unit="opt", enabled=progress) as pbar:
        for i in range(0, len(todo), wave):
            if budget.room() == 0:
                budget.stop()
            for key, res in ex.map(de_task, {k: tasks[k] for k in todo[i:i + wave]}):
                out[key] = res
                budget.new += int(res["nfev"])
                record.add(key, res)
                pbar.update(1)
            if budget.room() == 0 and len(out) < len(tasks):
                budget.stop()
    return out


def run(cfg: Mapping[str, Any], variants: list[str], opts: RunOptions) -> Outcome:
    """Optimise (a, b, c, d) per model, reach and restart; sweep each parameter around each optimum;
    profile the cost along a; record each model's best reach per direction.

    Every optimisation is one executor task (:func:`musclesim.experiments.exp3.optimiser.de_task`), every sweep or profile point
    one simulation task; each result goes into ``opts.work/tasks.jsonl`` as it finishes and a rerun with
    the same configuration and seed takes it from there (``--resume``). ``opts.max_sims`` stops after
    about that many new simulations (whole optimisations). ``opts.executor``/``address``/``workers``
    choose where the tasks run (:func:`musclesim.executor.get_executor`); forked local workers inherit
    the simulations built here."""
    work, workers, progress = Path(opts.work), opts.workers, opts.progress
    conf = of(cfg)
    seed = int(conf.seed)
    try:
        reaches = reach_targets(cfg)
        problems = {(v, r["id"]): problem_for(cfg, v, end=r["end_m"]) for v in variants for r in reaches}
        # the delay sensitivity: the same reaches under controller.sensitivity_delay
        sdelay = conf.controller.sensitivity_delay
        delayed = {}
        if sdelay is not None and sdelay != conf.controller.delay:
            cfg_d = {**cfg, "controller": {**cfg["controller"], "delay": float(sdelay)}}
            delayed = {(v, r["id"]): problem_for(cfg_d, v, end=r["end_m"]) for v in variants for r in reaches}
        bounds = _bounds(cfg)
        for p in (*problems.values(), *delayed.values()):
            built(p)  # build (and validate) here: forked workers inherit the built simulations
    except ValueError as exc:
        raise ScenarioError(f"{conf.file}: {exc}") from None
    opt = cfg["optimiser"]  # the DE tasks' settings: the config's plain table (task arguments)
    n_restarts = int(conf.optimiser.restarts)
    work.mkdir(parents=True, exist_ok=True)
    fp = fingerprint(cfg)
    budget = SimulationBudget(opts.max_sims)
    t_all = time.perf_counter()
    record = TaskRecord(work / "tasks.jsonl")
    scales = [float(s) for s in conf.robustness.scales_percent]
    a_values = [float(a) for a in conf.profile.a]
    swept = conf.robustness.models if conf.robustness.models is not None else variants
    try:
        record.bind_config(fp, f"configuration or seed of {Path(conf.file).name}")
        with get_executor(opts.executor, workers=workers, address=opts.address) as ex:
            t0 = time.perf_counter()
            des = _run_des(_de_tasks(problems, reaches, variants, bounds, opt, seed), ex, record, budget, progress)
            de_wall = time.perf_counter() - t0
            t0 = time.perf_counter()
            points, where = {}, {}
            for v in variants:
                for r in reaches:
                    p = problems[v, r["id"]]
                    best_k, best = min(((k, des[f"de/{v}/{r['id']}/{k}"]) for k in range(n_restarts)),
                                       key=lambda kr: _cost(cfg, kr[1]))
                    for k in range(n_restarts if v in swept else 0):
                        name = f"{v}/{r['id']}/{k}"
                        pts = sweep_points(name, p, des[f"de/{name}"]["x"], scales)
                        points.update(pts)
                        where.update({key: ("sweep", v, r["id"], k) for key in pts})
                    for k in range(n_restarts if delayed else 0):
                        key = f"delay/{v}/{r['id']}/{k}"
                        points[key] = (delayed[v, r["id"]], tuple(float(c) for c in des[f"de/{v}/{r['id']}/{k}"]["x"]))
                        where[key] = ("delay", v, r["id"], k)
                    for a in a_values:
                        x = (a, *best["x"][1:])
                        key = f"profile/{v}/{r['id']}/{best_k}/{a:g}"
                        points[key] = (p, tuple(float(c) for c in x))
                        where[key] = ("profile", v, r["id"], best_k)
            with bar(total=1, desc="exp3 sweeps and profiles", unit="map", enabled=progress) as pbar:
                costs = evaluate(points, executor=ex, record=record, budget=budget)
                pbar.update(1)
            sweep_wall = time.perf_counter() - t0
    finally:
        record.close()
    runs: list[dict[str, Any]] = []
    series: dict[str, dict[str, np.ndarray]] = {}
    thesis_vectors = _thesis_vectors(cfg)
    delay_out: dict[str, list[dict[str, Any]]] = {}
    for v in variants:
        rob_rows, prof_rows, delay_rows = [], [], []
        for ri, r in enumerate(reaches):
            p = problems[v, r["id"]]
            restarts = [des[f"de/{v}/{r['id']}/{k}"] for k in range(n_restarts)]
            best_k = min(range(len(restarts)), key=lambda k: _cost(cfg, restarts[k]))
            best = simulate_reach(p, restarts[best_k]["x"], record=True)
            rid = f"{v}_{r['id']}_optimum"
            series[rid] = best.pop("series")
            tv = {}
            for owner, x in thesis_vectors.items():
                t = simulate_reach(p, x)
                tv[owner] = {k: t[k] for k in ("cost_radial", "cost_euclidean", "endpoint_error", "failed")}
            runs.append({"id": rid, "model": v, "reach": r["id"], "file": f"series/{rid}.csv",
                         "what": "optimal reach", "restarts": restarts, "best_restart": best_k,
                         "still": still_cost(p), "thesis_vectors": tv, "n_samples": int(series[rid]["t_s"].shape[0])})
        for key, (what, m, reach_id, k) in where.items():
            if m != v:
                continue
            ri = next(i for i, r in enumerate(reaches) if r["id"] == reach_id)
            c = costs[key]
            base = [float(ri), float(k)]
            if what == "delay":
                delay_rows.append({"reach": reach_id, "restart": k, "cost_radial": c["cost_radial"],
                                   "cost_euclidean": c["cost_euclidean"], "failed": bool(c["failed"])})
            elif what == "sweep":
                _, _, _, _, pname, s, _ = key.split("/")
                j = PARAM_NAMES.index(pname)
                rob_rows.append(base + [float(j), float(s), points[key][1][j], c["cost_radial"], c["cost_euclidean"],
                                        float(c["failed"])])
            else:
                prof_rows.append(base + [points[key][1][0], c["cost_radial"], c["cost_euclidean"], float(c["failed"])])
        rob = np.array(rob_rows, dtype=float).reshape(-1, 8)
        series[f"{v}_robustness"] = {n: rob[:, i] for i, n in enumerate(
            ("reach_index", "restart", "param_index", "scale_percent", "value", "cost_radial_m2s",
             "cost_euclidean_m2s", "failed"))}
        prof = np.array(prof_rows, dtype=float).reshape(-1, 6)
        series[f"{v}_profile"] = {n: prof[:, i] for i, n in enumerate(
            ("reach_index", "restart", "a_value", "cost_radial_m2s", "cost_euclidean_m2s", "failed"))}
        if v in swept:
            runs.append({"id": f"{v}_robustness", "model": v, "file": f"series/{v}_robustness.csv",
                         "what": "robustness sweep", "evaluations": len(rob_rows), "n_samples": len(rob_rows)})
        else:
            del series[f"{v}_robustness"]
        runs.append({"id": f"{v}_profile", "model": v, "file": f"series/{v}_profile.csv",
                     "what": "profile along a", "evaluations": len(prof_rows), "n_samples": len(prof_rows)})
        if delay_rows:
            delay_out[v] = delay_rows
    context = {"simulations_run": budget.new, "simulations_reused": budget.reused, "de_wall_seconds": de_wall,
               "sweep_wall_seconds": sweep_wall, "wall_seconds": time.perf_counter() - t_all, "workers": workers,
               "fingerprint": fp, "reaches": reaches,
               "delay_sensitivity": {"delay_s": float(sdelay), "rows": delay_out} if delay_out else None}
    muscles = {v: _muscle_params(problems[v, reaches[0]["id"]]) for v in variants}
    return Outcome(runs=runs, series=series, muscles=muscles, context=context, record=work / "tasks.jsonl")


def _cost(cfg: Mapping[str, Any], r: Mapping[str, Any]) -> float:
    return float(r["cost_radial"] if of(cfg).optimiser.objective == "radial" else r["cost_euclidean"])
