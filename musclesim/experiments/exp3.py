"""Experiment 3 (thesis §2.5, §3.3, Figs. 3.7/3.8): reaching with per-muscle feedback, optimisation of
the four shared feedback parameters, and their robustness -- over several reaches and restarts.

The 2-DoF arm of ``models/arm_2dof_reach.xml`` (horizontal plane, six muscles) follows a
minimum-jerk hand path (:mod:`.reach`) from the start pose in each direction x distance of
``[reach]`` under the feedback law of thesis eq. 2.48, applied to every muscle at every control
instant, optionally on errors delayed by ``controller.delay``::

    u_{i+1} = clip(a·(l − l_opt) + b·(v − v_opt) + c·u_i + d, 0.05, 1)

with ``l_opt(t)``, ``v_opt(t)`` the muscle lengths and velocities of the reference movement. The
vector (a, b, c, d) is optimised per muscle model, reach and restart with scipy's
``differential_evolution`` (seeded per reach and restart, the same seed for every model; one whole
optimisation per executor task), minimising eq. 2.49 (radial distance of the hand from the
shoulder); the plain Euclidean end-point error is reported beside it. Each parameter is then scaled
around each optimum (the others fixed) and the normalised cost change recorded; every conclusion is
judged per reach and restart and reported as the fraction of them in which it holds. A profile of
the cost along ``a`` (beyond the bounds) says whether the optimum is interior.

Unlike Exp 1, this protocol is not a list of prescribed-length runs: its ``run()`` drives
its own tasks (not :func:`.protocol.run_planned`), then the usual ``analyse``/``figures``.
Every number comes from ``scenarios/exp3.toml``; the model geometry from the MJCF. The reach
simulation is :mod:`.reach_sim`, the optimiser and the sweep on the executor :mod:`.optimiser`,
figures, notes and tables :mod:`.exp3_report`; this module holds the schema, ``run`` and the analysis.
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from musclesim.executor import TaskRecord, config_fingerprint, get_executor
from musclesim.progress import bar

from .base import N_BINS, check
from .config import ArrayOfTables, Key, ScenarioError, Table
from .exp3_report import figures, notes, tables
from .optimiser import ExecutorMap, SimulationBudget, de_task, evaluate, optimise, sweep_points
from .protocol import Outcome, RunOptions
from .variants import VARIANTS
from .reach_sim import (PARAM_NAMES, ReachProblem, built, objective, problem_for, reach_targets, simulate_reach,
                        still_cost)

__all__ = ["SCHEMA", "THESIS_KEYS", "CLAIM_KEYS", "PARAM_NAMES", "ReachProblem", "problem_for", "reach_targets",
           "simulate_reach", "objective", "ExecutorMap", "SimulationBudget", "optimise", "de_task", "evaluate",
           "sweep_points", "restart_seed", "run", "analyse", "figures", "notes", "tables", "fingerprint"]


# ---- scenario schema -------------------------------------------------------------------------------
SCHEMA: dict[str, Any] = {
    "arm": Table({
        "model": Key("str", doc="shipped MJCF model (musclesim.sim.Simulation.load name)"),
        "hand_site": Key("str", doc="site whose position is the end point x4, y4"),
        "shoulder_joint": Key("str"),
        "elbow_joint": Key("str"),
        "elbow_branch": Key("int", lo=-1, hi=1, doc="+1: flexed elbow (q_elbow > 0) inverse-kinematics branch"),
    }),
    "reach": Table({
        "start": Key("floats", "m", min_len=2, doc="hand start [x, y] in the model frame (shoulder at origin)"),
        "directions_deg": Key("floats", "deg", lo=-360.0, hi=360.0, min_len=1,
                              doc="reach directions from start (0 = +x, 90 = +y, away from the shoulder)"),
        "distances": Key("floats", "m", lo=0.0, lo_open=True, hi=0.64, min_len=1,
                         doc="reach distances; the reaches are every direction x every distance"),
        "duration": Key("float", "s", lo=0.0, lo_open=True, doc="movement time of the minimum-jerk reach"),
        "t_end": Key("float", "s", lo=0.0, lo_open=True, hi=10.0, doc="end of the cost integral (t_f of eq. 2.49)"),
    }),
    "muscle_group": ArrayOfTables(Table({
        "muscles": Key("strs", min_len=1, doc="muscle names of the model's .muscles.toml"),
        "l_ce_opt": Key("float", "m", lo=0.0, lo_open=True, doc="optimal CE length (table A.3)"),
        "l_ce0": Key("float", "m", lo=0.0, lo_open=True,
                     doc="passive CE length at the start pose (table A.3); sets the tendon slack length"),
    }), min_len=1),
    "simulation": Table({
        "n_bins": N_BINS,
    }),
    "controller": Table({
        "control_dt": Key("float", "s", lo=0.0, lo_open=True, hi=0.05,
                          doc="control interval; a whole number of MuJoCo steps"),
        "delay": Key("float", "s", lo=0.0, hi=0.2,
                     doc="feedback delay of the length/velocity errors; a whole number of control intervals "
                         "(0: the thesis's undelayed law)"),
        "sensitivity_delay": Key("float", "s", lo=0.0, hi=0.2, required=False,
                                 doc="a second feedback delay at which every optimum is re-simulated (not "
                                     "re-optimised): the sensitivity of the cost verdict to a reflex delay"),
        "u_min": Key("float", "-", lo=0.0, hi=1.0, doc="lower clip of eq. 2.48"),
        "u_max": Key("float", "-", lo=0.0, hi=1.0, doc="upper clip of eq. 2.48"),
        "u_initial": Key("float", "-", lo=0.0, hi=1.0, doc="excitation and activation at t = 0"),
    }),
    "optimiser": Table({
        "objective": Key("str", choices=("radial", "euclidean"),
                         doc="radial: thesis eq. 2.49; euclidean: |p - p_opt|^2"),
        "bounds": Table({
            "a": Key("range", "1/m", doc="[lower, upper] of a"),
            "b": Key("range", "s/m", doc="[lower, upper] of b"),
            "c": Key("range", "-", doc="[lower, upper] of c"),
            "d": Key("range", "-", doc="[lower, upper] of d"),
        }),
        "restarts": Key("int", "-", lo=1, hi=1000,
                        doc="independently seeded optimisations per model and reach (paired across models)"),
        "popsize": Key("int", "-", lo=1, doc="scipy popsize: population = popsize * 4"),
        "maxiter": Key("int", "-", lo=0, doc="generations after the initial population"),
        "tol": Key("float", "-", lo=0.0),
        "mutation": Key("floats", "-", lo=0.0, hi=2.0, min_len=2, doc="dithering range [lo, hi]"),
        "recombination": Key("float", "-", lo=0.0, hi=1.0),
        "strategy": Key("str", choices=("best1bin", "rand1bin", "currenttobest1bin", "best2bin")),
        "polish": Key("bool", doc="L-BFGS-B polish of the best member (serial, extra evaluations)"),
        "failure_cost": Key("float", "m^2 s", lo=0.0, lo_open=True,
                            doc="cost given to a run whose muscles fail (non-finite state)"),
    }),
    "robustness": Table({
        "scales_percent": Key("floats", "%", lo=-100.0, hi=1000.0, min_len=2,
                              doc="parameter changes around the optimum"),
        "models": Key("strs", choices=tuple(VARIANTS), required=False,
                      doc="models whose optima are swept (default: every model)"),
    }),
    "profile": Table({
        "a": Key("floats", "1/m", lo=0.0, min_len=2,
                 doc="values of a at which the cost is evaluated, the other parameters at each reach's best "
                     "optimum (evidence for or against an interior optimum; may exceed the bounds)"),
    }),
    "analysis": Table({
        "optimum_fraction": Key("float", "-", lo=0.0, lo_open=True, hi=1.0,
                                doc="an 'optimum is found' when the optimised reach runs and its cost is below "
                                    "this fraction of the cost of an arm that does not move"),
        "bound_fraction": Key("float", "-", lo=0.0, hi=0.5,
                              doc="an optimum 'is on a bound' when a parameter lies within this fraction of its "
                                  "range of a bound"),
    }),
}
THESIS_MODELS = ("huxley", "hill_expanded")
THESIS_KEYS = ("cost_huxley", "cost_hill_expanded", "cost_ratio") + tuple(
    f"{m}_{n}" for m in THESIS_MODELS for n in ("a", "b", "c", "d"))
CLAIM_KEYS = ("huxley_lower_cost", "huxley_more_robust_a", "huxley_more_robust_b",
              "hill_expanded_more_robust_c", "hill_expanded_more_robust_d", "hill_simple_no_optimum")


# ---- the protocol contract (.protocol): run -> analyse -> figures
def _bounds(cfg: Mapping[str, Any]) -> list[tuple[float, float]]:
    b = cfg["optimiser"]["bounds"]
    out = []
    for name in PARAM_NAMES:
        v = b[name]
        if not isinstance(v, list) or not v[0] < v[1]:
            raise ValueError(f"optimiser.bounds.{name} = {v!r}: expected [lower, upper] with lower < upper")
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

    Every optimisation is one executor task (:func:`.optimiser.de_task`), every sweep or profile point
    one simulation task; each result goes into ``opts.work/tasks.jsonl`` as it finishes and a rerun with
    the same configuration and seed takes it from there (``--resume``). ``opts.max_sims`` stops after
    about that many new simulations (whole optimisations). ``opts.executor``/``address``/``workers``
    choose where the tasks run (:func:`musclesim.executor.get_executor`); forked local workers inherit
    the simulations built here."""
    work, workers, progress = Path(opts.work), opts.workers, opts.progress
    seed = int(cfg.get("seed", 0))
    try:
        reaches = reach_targets(cfg)
        problems = {(v, r["id"]): problem_for(cfg, v, end=r["end_m"]) for v in variants for r in reaches}
        # the delay sensitivity: the same reaches under controller.sensitivity_delay
        sdelay = cfg["controller"].get("sensitivity_delay")
        delayed = {}
        if sdelay is not None and sdelay != cfg["controller"]["delay"]:
            cfg_d = {**cfg, "controller": {**cfg["controller"], "delay": float(sdelay)}}
            delayed = {(v, r["id"]): problem_for(cfg_d, v, end=r["end_m"]) for v in variants for r in reaches}
        bounds = _bounds(cfg)
        for p in (*problems.values(), *delayed.values()):
            built(p)  # build (and validate) here: forked workers inherit the built simulations
    except ValueError as exc:
        raise ScenarioError(f"{cfg['file']}: {exc}") from None
    opt = cfg["optimiser"]
    work.mkdir(parents=True, exist_ok=True)
    fp = fingerprint(cfg)
    budget = SimulationBudget(opts.max_sims)
    t_all = time.perf_counter()
    record = TaskRecord(work / "tasks.jsonl")
    scales = [float(s) for s in cfg["robustness"]["scales_percent"]]
    a_values = [float(a) for a in cfg["profile"]["a"]]
    swept = cfg["robustness"].get("models", variants)
    try:
        record.bind_config(fp, f"configuration or seed of {Path(cfg['file']).name}")
        with get_executor(opts.executor, workers=workers, address=opts.address) as ex:
            t0 = time.perf_counter()
            des = _run_des(_de_tasks(problems, reaches, variants, bounds, opt, seed), ex, record, budget, progress)
            de_wall = time.perf_counter() - t0
            t0 = time.perf_counter()
            points, where = {}, {}
            for v in variants:
                for r in reaches:
                    p = problems[v, r["id"]]
                    best_k, best = min(((k, des[f"de/{v}/{r['id']}/{k}"]) for k in range(int(opt["restarts"]))),
                                       key=lambda kr: _cost(cfg, kr[1]))
                    for k in range(int(opt["restarts"]) if v in swept else 0):
                        name = f"{v}/{r['id']}/{k}"
                        pts = sweep_points(name, p, des[f"de/{name}"]["x"], scales)
                        points.update(pts)
                        where.update({key: ("sweep", v, r["id"], k) for key in pts})
                    for k in range(int(opt["restarts"]) if delayed else 0):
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
            restarts = [des[f"de/{v}/{r['id']}/{k}"] for k in range(int(opt["restarts"]))]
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
    return float(r["cost_radial"] if cfg["optimiser"]["objective"] == "radial" else r["cost_euclidean"])


def _at_bound(x: list[float], bounds: list[tuple[float, float]], frac: float) -> list[str]:
    """The parameters of ``x`` within ``frac`` of their range of a bound ("a<", "a>": lower, upper)."""
    out = []
    for name, v, (lo, hi) in zip(PARAM_NAMES, x, bounds):
        w = frac * (hi - lo)
        if v <= lo + w:
            out.append(f"{name}<")
        if v >= hi - w:
            out.append(f"{name}>")
    return out


def _sweep_summary(rows: np.ndarray, c_opt: float) -> dict[str, Any]:
    """Per parameter of one optimum's sweep: ``(C − C_opt)/C_opt`` per scale, its mean, max and min
    over the scales other than 0."""
    out = {}
    for j, name in enumerate(PARAM_NAMES):
        sel = rows[rows[:, 2] == j]
        sel = sel[np.argsort(sel[:, 3])]
        norm = (sel[:, 5] - c_opt) / c_opt
        off = np.abs(sel[:, 3]) > 1e-12
        out[name] = {"scale_percent": sel[:, 3].tolist(), "value": sel[:, 4].tolist(), "cost_m2s": sel[:, 5].tolist(),
                     "normalised_change": norm.tolist(), "failed": (sel[:, 7] > 0.5).tolist(),
                     "mean_normalised_change": float(np.mean(norm[off])),
                     "max_normalised_change": float(np.max(norm[off])),
                     "min_normalised_change": float(np.min(norm[off]))}
    return out


def _mean_sd(v: list[float]) -> dict[str, float]:
    a = np.asarray(v, dtype=float)
    return {"mean": float(np.mean(a)), "sd": float(np.std(a, ddof=1)) if a.size > 1 else 0.0,
            "min": float(np.min(a)), "max": float(np.max(a)), "median": float(np.median(a)), "n": int(a.size)}


def _fraction(flags: Mapping[str, list[bool]]) -> dict[str, Any]:
    """``flags``: {reach id: [holds per restart]} -> the fraction over reaches x restarts, and per reach."""
    allf = [bool(f) for fs in flags.values() for f in fs]
    held = sum(allf)
    return {"fraction": held / len(allf) if allf else None, "held": held, "n": len(allf),
            "per_reach": {r: sum(fs) / len(fs) for r, fs in flags.items()}}


def analyse(cfg: Mapping[str, Any], outcome: Outcome) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    runs, series, ctx = outcome.runs, outcome.series, dict(outcome.context)
    okey = "cost_radial" if cfg["optimiser"]["objective"] == "radial" else "cost_euclidean"
    frac = cfg["analysis"]["optimum_fraction"]
    bounds = _bounds(cfg)
    reaches = ctx.get("reaches") or reach_targets(cfg)
    rids = [r["id"] for r in reaches]
    duration = cfg["reach"]["duration"]
    res: dict[str, Any] = {
        "reaches": [{**r, "peak_speed_m_per_s": 1.875 * r["distance_m"] / duration} for r in reaches],
        "duration_s": duration, "delay_s": cfg["controller"]["delay"],
        "control_rate_Hz": 1.0 / cfg["controller"]["control_dt"], "restarts": int(cfg["optimiser"]["restarts"]),
        "objective": "eq. 2.49 (radial)" if okey == "cost_radial" else "Euclidean",
        "bounds": {n: list(b) for n, b in zip(PARAM_NAMES, bounds)},
        "optimum": {}, "robustness": {}, "profile": {}, "thesis_vector_costs": {}, "model_summary": {},
    }
    evaluations = 0
    for r in runs:
        if r["what"] != "optimal reach":
            continue
        m, rid = r["model"], r["reach"]
        still = r["still"][okey]
        rows = []
        for k, o in enumerate(r["restarts"]):
            c = float(o[okey])
            rows.append({"restart": k, "seed": o["seed"], "vector": o["x"], "cost": c,
                         "cost_radial_m2s": o["cost_radial"], "cost_euclidean_m2s": o["cost_euclidean"],
                         "endpoint_error_m": o["endpoint_error"], "failed": o["failed"],
                         "found": (not o["failed"]) and c < frac * still, "cost_over_still": c / still if still > 0 else None,
                         "converged": bool(o["success"]), "message": o["message"], "evaluations": o["nfev"],
                         "generations": o["nit"], "wall_seconds": o["wall_seconds"],
                         "at_bound": _at_bound(o["x"], bounds, cfg["analysis"]["bound_fraction"])})
            evaluations += int(o["nfev"])
        costs = [x["cost"] for x in rows]
        res["optimum"].setdefault(m, {})[rid] = {
            "restarts": rows, "best_restart": r["best_restart"], "still_arm_cost_m2s": still,
            "cost": _mean_sd(costs), "log10_cost": _mean_sd(np.log10(np.maximum(costs, 1e-300)).tolist())}
        res["thesis_vector_costs"].setdefault(m, {})[rid] = r["thesis_vectors"]
    for r in runs:
        if r["what"] == "robustness sweep":
            m = r["model"]
            s = series[r["id"]]
            rows = np.column_stack([np.asarray(s[c], dtype=float) for c in (
                "reach_index", "restart", "param_index", "scale_percent", "value", "cost_radial_m2s",
                "cost_euclidean_m2s", "failed")]) if r["evaluations"] else np.zeros((0, 8))
            if okey == "cost_euclidean":
                rows[:, 5] = rows[:, 6]
            out = {}
            for ri, rid in enumerate(rids):
                out[rid] = []
                for k, o in enumerate(res["optimum"][m][rid]["restarts"]):
                    sel = rows[(rows[:, 0] == ri) & (rows[:, 1] == k)]
                    out[rid].append(_sweep_summary(sel, o["cost"]))
            res["robustness"][m] = out
            evaluations += r["evaluations"]
        elif r["what"] == "profile along a":
            m = r["model"]
            s = series[r["id"]]
            col = "cost_radial_m2s" if okey == "cost_radial" else "cost_euclidean_m2s"
            out = {}
            for ri, rid in enumerate(rids):
                sel = np.asarray(s["reach_index"]) == ri
                a = np.asarray(s["a_value"])[sel]
                c = np.asarray(s[col])[sel]
                order = np.argsort(a)
                a, c = a[order], c[order]
                i = int(np.argmin(c))
                out[rid] = {"a": a.tolist(), "cost_m2s": c.tolist(), "argmin_a": float(a[i]),
                            "argmin_inside": bool(0 < i < a.size - 1),
                            "argmin_beyond_upper_bound": bool(a[i] > bounds[0][1])}
            res["profile"][m] = out
            evaluations += r["evaluations"]
    for m, per in res["optimum"].items():
        allrows = [x for rid in rids for x in per[rid]["restarts"]]
        prof = res["profile"].get(m, {})
        res["model_summary"][m] = {
            "cost": _mean_sd([x["cost"] for x in allrows]),
            "log10_cost": _mean_sd(np.log10(np.maximum([x["cost"] for x in allrows], 1e-300)).tolist()),
            "vector_median": [float(np.median([x["vector"][j] for x in allrows])) for j in range(4)],
            "found_fraction": sum(x["found"] for x in allrows) / len(allrows),
            "converged_fraction": sum(x["converged"] for x in allrows) / len(allrows),
            "at_bound_fraction": {n: sum(any(b.startswith(n) for b in x["at_bound"]) for x in allrows) / len(allrows)
                                  for n in PARAM_NAMES},
            "a_upper_fraction": sum("a>" in x["at_bound"] for x in allrows) / len(allrows),
            "profile_interior_fraction": (sum(v["argmin_inside"] for v in prof.values()) / len(prof)) if prof else None,
            "n": len(allrows)}
    res["budget"] = {"evaluations": evaluations, "simulations_run": ctx.get("simulations_run"),
                     "simulations_reused": ctx.get("simulations_reused"),
                     "de_wall_seconds": ctx.get("de_wall_seconds"), "sweep_wall_seconds": ctx.get("sweep_wall_seconds"),
                     "protocol_wall_seconds": ctx.get("wall_seconds"), "workers": ctx.get("workers")}
    checks: list[dict[str, Any]] = []
    H, E = "huxley", "hill_expanded"
    tv = _thesis_vectors(cfg)
    opt = res["optimum"]
    for m in (H, E):
        if m in opt:
            ms = res["model_summary"][m]
            res[f"cost_{m}"] = ms["cost"]["median"]
            for j, n in enumerate(PARAM_NAMES):
                res[f"{m}_{n}"] = ms["vector_median"][j]
            if m in tv:
                ms["thesis_vector"] = tv[m]
            if f"cost_{m}" in cfg["thesis"]:
                ms["thesis_cost"] = cfg["thesis"][f"cost_{m}"]["value"]
    n_rep = f"{len(rids)} reaches x {res['restarts']} restarts"

    # a verdict that compares optima is inconclusive where most optimisations did not converge
    conv = {m: res["model_summary"][m]["converged_fraction"] for m in (H, E) if m in res["model_summary"]}
    unconverged = None
    if conv and min(conv.values()) < 0.5:
        unconverged = ("most optimisations stopped at their generation budget before converging (converged: "
                       + ", ".join(f"{m} {100 * v:.0f} %" for m, v in conv.items())
                       + f" of {n_rep}; popsize {cfg['optimiser']['popsize']}, maxiter {cfg['optimiser']['maxiter']}"
                       "): the compared points are not optima (musclesim run exp3 --full raises the budget)")

    def _check(key: str, flags: Mapping[str, list[bool]], criterion: str, *, optima: bool = False,
               extra: str = "", **nums: Any) -> None:
        f = _fraction(flags)
        why = None if not (optima and unconverged) else unconverged + extra
        c = check(cfg, key, f["fraction"] is not None and f["fraction"] > 0.5,
                  f"{criterion}; holds in {f['held']} of {f['n']} ({n_rep}, {100 * f['fraction']:.0f} %); the claim "
                  f"counts as holding when it holds in more than half", inconclusive=why, fraction=f["fraction"],
                  n=f["n"], per_reach=f["per_reach"], converged_fraction=conv if optima else None, **nums)
        c["replicates"] = f
        checks.append(c)

    ds = None
    dctx = ctx.get("delay_sensitivity")
    if dctx and H in dctx["rows"] and E in dctx["rows"]:
        ch = {(x["reach"], x["restart"]): x[okey] for x in dctx["rows"][H]}
        ce = {(x["reach"], x["restart"]): x[okey] for x in dctx["rows"][E]}
        both = [k for k in ch if k in ce]
        ds = {"delay_s": dctx["delay_s"], "n": len(both), "huxley_lower": sum(ch[k] < ce[k] for k in both),
              "median_cost_huxley_m2s": float(np.median([ch[k] for k in both])) if both else None,
              "median_cost_hill_expanded_m2s": float(np.median([ce[k] for k in both])) if both else None,
              "note": "the optima of the default (undelayed) law re-simulated with the delay, not re-optimised"}
        res["delay_sensitivity"] = ds
    if H in opt and E in opt:
        ratios = [e["cost"] / h["cost"] for rid in rids
                  for h, e in zip(opt[H][rid]["restarts"], opt[E][rid]["restarts"]) if h["cost"] > 0]
        res["cost_ratio"] = float(np.median(ratios)) if ratios else None
        res["cost_ratio_summary"] = _mean_sd(ratios) if ratios else None
        _check("huxley_lower_cost", {rid: [h["cost"] < e["cost"] for h, e in zip(opt[H][rid]["restarts"],
                                                                                 opt[E][rid]["restarts"])]
                                     for rid in rids},
               f"optimised cost ({res['objective']}) per reach and restart (paired seeds): Huxley < Hill_expanded"
               + (f" (feedback delay {res['delay_s'] * 1e3:g} ms; with {ds['delay_s'] * 1e3:g} ms, the same optima "
                  f"re-simulated: Huxley lower in {ds['huxley_lower']} of {ds['n']})" if ds else ""),
               optima=True, median_huxley_m2s=res["cost_huxley"], median_hill_expanded_m2s=res["cost_hill_expanded"],
               median_ratio=res["cost_ratio"], delay_sensitivity=ds)
        if H in res["robustness"] and E in res["robustness"]:
            rh_all, re_all = res["robustness"][H], res["robustness"][E]
            for name, winner in (("a", H), ("b", H), ("c", E), ("d", E)):
                loser = E if winner == H else H
                flags = {}
                below = 0
                for rid in rids:
                    flags[rid] = []
                    for sh, se in zip(rh_all[rid], re_all[rid]):
                        mh, me = sh[name]["mean_normalised_change"], se[name]["mean_normalised_change"]
                        flags[rid].append((mh < me) if winner == H else (me < mh))
                        below += sum(s[name]["min_normalised_change"] < -1e-9 for s in (sh, se))
                n_scales = sum(abs(float(x)) > 1e-12 for x in cfg["robustness"]["scales_percent"])
                _check(f"{winner}_more_robust_{name}", flags,
                       f"per reach and restart, mean over the sweep ({n_scales} scales != 0) of (C - C_opt)/C_opt "
                       f"for {name}: {winner} < {loser}", optima=True,
                       extra=f"; {below} sweep points cost less than their 'optimum'", sweeps_below_optimum=below)
    if "hill_simple" in opt:
        flags = {rid: [not x["found"] for x in opt["hill_simple"][rid]["restarts"]] for rid in rids}
        ms = res["model_summary"]["hill_simple"]
        _check("hill_simple_no_optimum", flags,
               f"'an optimum is found' = the optimised reach runs and C_opt < {frac:g} x the cost of an arm that "
               f"does not move; the claim holds where not", found_fraction=ms["found_fraction"],
               median_cost_m2s=ms["cost"]["median"],
               median_still_arm_cost_m2s=float(np.median([opt["hill_simple"][rid]["still_arm_cost_m2s"]
                                                          for rid in rids])))
    return res, checks
