"""Experiment 3 (thesis §2.5, §3.3, Figs. 3.7/3.8): reaching with per-muscle feedback, optimisation of
the four shared feedback parameters, and their robustness.

The 2-DoF arm of ``models/arm_2dof_reach.xml`` (horizontal plane, six muscles) follows a
minimum-jerk hand path (:mod:`.reach`) under the feedback law of thesis eq. 2.48, applied to every
muscle at every control instant::

    u_{i+1} = clip(a·(l − l_opt) + b·(v − v_opt) + c·u_i + d, 0.05, 1)

with ``l_opt(t)``, ``v_opt(t)`` the muscle lengths and velocities of the reference movement. The
vector (a, b, c, d) is optimised per muscle model with scipy's ``differential_evolution`` (seeded,
``updating='deferred'``, evaluations spread over the musclesim executor with :class:`ExecutorMap`),
minimising eq. 2.49 (radial distance of the hand from the shoulder); the plain Euclidean end-point
error is reported beside it. Each parameter is then scaled by −50 … +50 % around each model's
optimum (the others fixed) and the normalised cost change recorded.

Unlike Exp 1, this protocol is not a list of prescribed-length runs: its ``run()`` drives
its own tasks (not :func:`.protocol.run_planned`), then the usual ``analyse``/``figures``.
Every number comes from ``scenarios/exp3.toml``; the model geometry from the MJCF. The reach
simulation is :mod:`.reach_sim`, the optimiser and the sweep on the executor :mod:`.optimiser`;
this module holds the schema, ``run``, the analysis and the figures.
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from musclesim.executor import TaskRecord, config_fingerprint, get_executor
from musclesim.progress import bar

from .base import N_BINS, check, save_figure
from .config import ArrayOfTables, Key, ScenarioError, Table
from .optimiser import ExecutorMap, SimulationBudget, optimise, sweep
from .protocol import Outcome, RunOptions
from .reach_sim import PARAM_NAMES, ReachProblem, built, objective, problem_for, simulate_reach, still_cost
from .variants import VARIANTS

__all__ = ["SCHEMA", "THESIS_KEYS", "CLAIM_KEYS", "PARAM_NAMES", "ReachProblem", "problem_for", "simulate_reach",
           "objective", "ExecutorMap", "SimulationBudget", "optimise", "sweep", "run", "analyse", "figures",
           "notes", "fingerprint"]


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
        "end": Key("floats", "m", min_len=2, doc="hand end [x, y]"),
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
        "scales_percent": Key("floats", "%", lo=-100.0, hi=1000.0, min_len=3,
                              doc="parameter changes around the optimum"),
    }),
    "analysis": Table({
        "optimum_fraction": Key("float", "-", lo=0.0, lo_open=True, hi=1.0,
                                doc="an 'optimum is found' when the optimised reach runs and its cost is below "
                                    "this fraction of the cost of an arm that does not move"),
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


def run(cfg: Mapping[str, Any], variants: list[str], opts: RunOptions) -> Outcome:
    """Optimise (a, b, c, d) per model, sweep each parameter around each optimum, record the optimal
    reaches. The outcome's ``runs`` describe the saved series (with the optimiser's bookkeeping),
    ``muscles`` the parameters per model and muscle.

    Every simulation's result goes into ``opts.work/tasks.jsonl`` as it finishes; a rerun with the same
    configuration and seed replays the (deterministic) optimisation from the record (``--resume``).
    ``opts.max_sims`` stops after that many new simulations. ``opts.executor``/``address``/``workers``
    choose where the simulations run (:func:`musclesim.executor.get_executor`); each worker process
    builds its simulations once (forked local workers inherit the ones built here)."""
    work, workers, max_sims, progress = opts.work, opts.workers, opts.max_sims, opts.progress
    executor, address = opts.executor, opts.address
    seed = int(cfg.get("seed", 0))
    try:
        problems = {v: problem_for(cfg, v) for v in variants}
        bounds = _bounds(cfg)
        for p in problems.values():
            built(p)  # build (and validate) here: forked workers inherit the built simulations
    except ValueError as exc:
        raise ScenarioError(f"{cfg['file']}: {exc}") from None
    opt = cfg["optimiser"]
    thesis_vectors = _thesis_vectors(cfg)
    work = Path(work)
    work.mkdir(parents=True, exist_ok=True)
    fp = fingerprint(cfg)
    budget = SimulationBudget(max_sims)
    t_all = time.perf_counter()
    runs: list[dict[str, Any]] = []
    series: dict[str, dict[str, np.ndarray]] = {}
    optima: dict[str, list[float]] = {}
    record = TaskRecord(work / "tasks.jsonl")
    try:
        record.bind_config(fp, f"configuration or seed of {Path(cfg['file']).name}")
        with get_executor(executor, workers=workers, address=address) as ex:
            for v, p in problems.items():
                with bar(total=int(opt["maxiter"]), desc=f"exp3 DE {v}", unit="gen", enabled=progress) as pbar:
                    def _cb(*args, **kwargs):
                        pbar.update(1)
                    res = optimise(objective, bounds, opt, executor=ex, seed=seed, args=(p,), callback=_cb,
                                   record=record, prefix=f"de/{v}/", budget=budget)
                optima[v] = res["x"]
                best = simulate_reach(p, res["x"], record=True)
                rid = f"{v}_optimum"
                series[rid] = best.pop("series")
                tv = {}
                for owner, x in thesis_vectors.items():
                    r = simulate_reach(p, x)
                    tv[owner] = {k: r[k] for k in ("cost_radial", "cost_euclidean", "endpoint_error", "failed")}
                runs.append({"id": rid, "model": v, "file": f"series/{rid}.csv", "what": "optimal reach",
                             "optimiser": res, "cost_radial": best["cost_radial"],
                             "cost_euclidean": best["cost_euclidean"], "endpoint_error_m": best["endpoint_error"],
                             "failed": best["failed"], "error": best["error"], "still": still_cost(p),
                             "thesis_vectors": tv, "n_samples": int(series[rid]["t_s"].shape[0])})
            t0 = time.perf_counter()
            scales = [float(s) for s in cfg["robustness"]["scales_percent"]]
            with bar(total=1, desc="exp3 sweep", unit="map", enabled=progress) as pbar:
                sw = sweep(problems, optima, scales, executor=ex, record=record, budget=budget)
                pbar.update(1)
            sweep_wall = time.perf_counter() - t0
    finally:
        record.close()
    for v in variants:
        rid = f"{v}_robustness"
        cols: dict[str, np.ndarray] = {"scale_percent": np.array([r["scale_percent"] for r in sw[v]["a"]])}
        for name in PARAM_NAMES:
            rows = sw[v][name]
            cols[f"{name}_value"] = np.array([r["value"] for r in rows])
            cols[f"{name}_cost_radial_m2s"] = np.array([r["cost_radial"] for r in rows])
            cols[f"{name}_cost_euclidean_m2s"] = np.array([r["cost_euclidean"] for r in rows])
            cols[f"{name}_failed"] = np.array([float(r["failed"]) for r in rows])
        series[rid] = cols
        runs.append({"id": rid, "model": v, "file": f"series/{rid}.csv", "what": "robustness sweep",
                     "evaluations": len(scales) * len(PARAM_NAMES), "n_samples": len(scales)})
    context = {"simulations_run": budget.new, "simulations_reused": budget.reused, "sweep_wall_seconds": sweep_wall,
               "wall_seconds": time.perf_counter() - t_all, "workers": workers, "fingerprint": fp}
    return Outcome(runs=runs, series=series, muscles={v: _muscle_params(p) for v, p in problems.items()},
                   context=context, record=Path(work) / "tasks.jsonl")


def _robustness(cfg: Mapping[str, Any], s: Mapping[str, np.ndarray], c_opt: float) -> dict[str, Any]:
    """Per parameter: the sweep's costs and ``(C − C_opt)/C_opt`` with its mean, max and min over the
    scales other than 0."""
    key = "cost_radial_m2s" if cfg["optimiser"]["objective"] == "radial" else "cost_euclidean_m2s"
    scale = np.asarray(s["scale_percent"])
    off = np.abs(scale) > 1e-12
    out = {}
    for name in PARAM_NAMES:
        c = np.asarray(s[f"{name}_{key}"], dtype=float)
        norm = (c - c_opt) / c_opt
        out[name] = {"scale_percent": scale, "value": np.asarray(s[f"{name}_value"]), "cost_m2s": c,
                     "cost_euclidean_m2s": np.asarray(s[f"{name}_cost_euclidean_m2s"]),
                     "normalised_change": norm, "failed": np.asarray(s[f"{name}_failed"]) > 0.5,
                     "mean_normalised_change": float(np.mean(norm[off])),
                     "max_normalised_change": float(np.max(norm[off])),
                     "min_normalised_change": float(np.min(norm[off]))}
    return out


def analyse(cfg: Mapping[str, Any], outcome: Outcome) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    runs, series = outcome.runs, outcome.series
    objective_key = "cost_radial" if cfg["optimiser"]["objective"] == "radial" else "cost_euclidean"
    frac = cfg["analysis"]["optimum_fraction"]
    rc = cfg["reach"]
    dist = float(np.hypot(rc["end"][0] - rc["start"][0], rc["end"][1] - rc["start"][1]))
    res: dict[str, Any] = {
        "reach": {"start_m": rc["start"], "end_m": rc["end"], "duration_s": rc["duration"], "distance_m": dist,
                  "peak_speed_m_per_s": 1.875 * dist / rc["duration"],
                  "control_rate_Hz": 1.0 / cfg["controller"]["control_dt"]},
        "objective": "eq. 2.49 (radial)" if objective_key == "cost_radial" else "Euclidean",
        "optimum": {}, "robustness": {}, "robustness_summary": {}, "thesis_vector_costs": {},
    }
    evaluations, wall = 0, 0.0
    for r in runs:
        m = r["model"]
        if r["what"] == "optimal reach":
            o = r["optimiser"]
            still = r["still"][objective_key]
            c = r[objective_key]
            found = not r["failed"] and c < frac * still
            res["optimum"][m] = {"vector": o["x"], "cost": c, "cost_radial_m2s": r["cost_radial"],
                                 "cost_euclidean_m2s": r["cost_euclidean"], "endpoint_error_m": r["endpoint_error_m"],
                                 "still_arm_cost_m2s": still, "cost_over_still": c / still if still > 0 else None,
                                 "found": found, "converged": bool(o["success"]), "message": o["message"],
                                 "evaluations": o["nfev"], "generations": o["nit"], "population": o["population"],
                                 "wall_seconds": o["wall_seconds"]}
            res["thesis_vector_costs"][m] = r["thesis_vectors"]
            evaluations += o["nfev"]
            wall += o["wall_seconds"]
    for r in runs:
        if r["what"] == "robustness sweep":
            m = r["model"]
            rob = _robustness(cfg, series[r["id"]], res["optimum"][m]["cost"])
            res["robustness"][m] = rob
            res["robustness_summary"][m] = {k: v["mean_normalised_change"] for k, v in rob.items()}
            evaluations += r["evaluations"]
    ctx = dict(outcome.context)
    if "sweep_wall_seconds" in ctx:
        wall += ctx["sweep_wall_seconds"]
    res["budget"] = {"evaluations": evaluations, "optimiser_and_sweep_wall_seconds": wall,
                     "simulations_run": ctx.get("simulations_run"), "simulations_reused": ctx.get("simulations_reused"),
                     "protocol_wall_seconds": ctx.get("wall_seconds"), "workers": ctx.get("workers")}
    checks: list[dict[str, Any]] = []
    H, E = "huxley", "hill_expanded"
    tv = _thesis_vectors(cfg)
    for m in (H, E):
        if m in res["optimum"]:
            res[f"cost_{m}"] = res["optimum"][m]["cost"]
            for j, n in enumerate(PARAM_NAMES):
                res[f"{m}_{n}"] = res["optimum"][m]["vector"][j]
            if m in tv:
                res["optimum"][m]["thesis_vector"] = tv[m]
            if f"cost_{m}" in cfg["thesis"]:
                res["optimum"][m]["thesis_cost"] = cfg["thesis"][f"cost_{m}"]["value"]
    if H in res["optimum"] and E in res["optimum"]:
        ch, ce = res["cost_huxley"], res["cost_hill_expanded"]
        res["cost_ratio"] = ce / ch if ch > 0 else None
        checks.append(check(cfg, "huxley_lower_cost", ch < ce,
                            f"optimised cost ({res['objective']}): Huxley < Hill_expanded",
                            huxley_m2s=ch, hill_expanded_m2s=ce,
                            euclidean_huxley_m2s=res["optimum"][H]["cost_euclidean_m2s"],
                            euclidean_hill_expanded_m2s=res["optimum"][E]["cost_euclidean_m2s"]))
        if H in res["robustness"] and E in res["robustness"]:
            more = {}
            for name in PARAM_NAMES:
                rh, re_ = res["robustness"][H][name], res["robustness"][E][name]
                more[name] = H if rh["mean_normalised_change"] < re_["mean_normalised_change"] else E
            res["more_robust"] = more
            for name, winner in (("a", H), ("b", H), ("c", E), ("d", E)):
                rh, re_ = res["robustness"][H][name], res["robustness"][E][name]
                loser = E if winner == H else H
                nums = {f"{H}_mean": rh["mean_normalised_change"], f"{E}_mean": re_["mean_normalised_change"],
                        f"{H}_max": rh["max_normalised_change"], f"{E}_max": re_["max_normalised_change"]}
                below = [m for m in (H, E) if res["robustness"][m][name]["min_normalised_change"] < -1e-9]
                if below:
                    nums["sweep_below_optimum"] = below
                key = f"{winner}_more_robust_{name}"
                checks.append(check(cfg, key, more[name] == winner,
                                    f"mean over the sweep ({len(rh['scale_percent']) - 1} scales != 0) of "
                                    f"(C - C_opt)/C_opt for {name}: {winner} < {loser}", **nums))
    if "hill_simple" in res["optimum"]:
        o = res["optimum"]["hill_simple"]
        checks.append(check(cfg, "hill_simple_no_optimum", not o["found"],
                            f"'an optimum is found' = the optimised reach runs and C_opt < {frac:g} x the cost of "
                            f"an arm that does not move; the claim holds if not", converged=o["converged"], cost_m2s=o["cost"],
                            still_arm_cost_m2s=o["still_arm_cost_m2s"]))
    return res, checks


def figures(folder: Path, summary: Mapping[str, Any], series: Mapping[str, Mapping[str, np.ndarray]]) -> list[str]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    res = summary["results"]
    runs = summary["runs"]
    out = []
    # Fig. 3.7: hand paths against the reference
    fig, (a, b, c) = plt.subplots(1, 3, figsize=(15, 4.6))
    ref_drawn = False
    for r in runs:
        if r["what"] != "optimal reach":
            continue
        s = series[r["id"]]
        var = VARIANTS[r["model"]]
        if not ref_drawn:
            a.plot(s["ref_x_m"], s["ref_y_m"], "k--", lw=2, label="minimum jerk (reference)")
            b.plot(s["t_s"], s["ref_r_m"], "k--", lw=2, label="reference")
            a.plot([0.0], [0.0], "ko", ms=5)
            ref_drawn = True
        a.plot(s["hand_x_m"], s["hand_y_m"], color=var.color, label=f"{var.label} (C = {r['cost_radial']:.3g} m² s)")
        b.plot(s["t_s"], s["hand_r_m"], color=var.color, label=var.label)
        err = np.hypot(s["hand_x_m"] - s["ref_x_m"], s["hand_y_m"] - s["ref_y_m"])
        c.plot(s["t_s"], 1e3 * err, color=var.color, label=var.label)
    a.set(xlabel="x (m)", ylabel="y (m)", title="(A) hand paths, shoulder at the dot")
    a.set_aspect("equal", adjustable="datalim")
    b.set(xlabel="t (s)", ylabel="|hand - shoulder| (m)", title="(B) radial distance (what eq. 2.49 compares)")
    c.set(xlabel="t (s)", ylabel="|p - p_opt| (mm)", title="(C) Euclidean end-point error")
    for x in (a, b, c):
        x.grid(alpha=0.3)
        x.legend(fontsize=8)
    fig.suptitle("Exp 3: optimised feedback reaches against the minimum-jerk reference (cf. thesis Fig. 3.7)")
    out.append(save_figure(fig, folder, "exp3_fig3_7.png"))
    # Fig. 3.8: parameter sweeps
    if res.get("robustness"):
        fig, axes = plt.subplots(1, 4, figsize=(16, 4.2), sharey=False)
        labels = {"a": "(A) a, length error", "b": "(B) b, velocity error", "c": "(C) c, current excitation",
                  "d": "(D) d, offset"}
        for ax, name in zip(axes, PARAM_NAMES):
            for m, rob in res["robustness"].items():
                var = VARIANTS[m]
                cur = rob[name]
                y = np.array([np.nan if v is None else v for v in cur["normalised_change"]], dtype=float)
                ax.plot(cur["scale_percent"], y, "o-", ms=3, color=var.color, label=var.label)
            ax.axhline(0, color="0.5", lw=0.8)
            ax.set(xlabel=f"change of {name} (%)", title=labels[name])
            ax.set_yscale("symlog", linthresh=0.1)
            ax.grid(alpha=0.3)
        axes[0].set_ylabel("(C - C_opt) / C_opt")
        axes[0].legend(fontsize=8)
        fig.suptitle("Exp 3: normalised cost change when one feedback parameter is scaled around each model's "
                     "optimum (cf. thesis Fig. 3.8)")
        out.append(save_figure(fig, folder, "exp3_fig3_8.png"))
    return out


def notes(summary: Mapping[str, Any]) -> str:
    r = summary["results"]
    cfg = summary["parameters"]["config"]
    rc = r["reach"]
    lines = [f"Reach: minimum jerk from {rc['start_m']} m to {rc['end_m']} m ({rc['distance_m']:.3f} m, peak speed "
             f"{rc['peak_speed_m_per_s']:.3f} m/s) in {rc['duration_s']} s; the Flash & Hogan 'trajectory 3' points "
             f"are not in the seed (gap, docs/models.md). Feedback at {rc['control_rate_Hz']:g} Hz; optimised "
             f"objective: {r['objective']}. Absolute costs depend on the reach, which differs from the thesis's; "
             f"compare the ordering and the ratio."]
    rows = ["| model | a | b | c | d | C eq. 2.49 (m² s) | C Euclidean (m² s) | end error (mm) | C / C(still arm) | "
            "converged | evaluations | wall (s) |", "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for m, o in r["optimum"].items():
        v = o["vector"]
        ratio = o["cost_over_still"]
        rows.append(f"| {m} | {v[0]:.4g} | {v[1]:.4g} | {v[2]:.4g} | {v[3]:.4g} | {o['cost_radial_m2s']:.4g} | "
                    f"{o['cost_euclidean_m2s']:.4g} | {1e3 * o['endpoint_error_m']:.3g} | "
                    f"{'n/a' if ratio is None else f'{ratio:.3g}'} | {'yes' if o['converged'] else 'no'} | "
                    f"{o['evaluations']} | {o['wall_seconds']:.1f} |")
    lines.append("\n".join(rows))
    if r.get("robustness_summary"):
        rows = ["| model | " + " | ".join(f"mean ΔC/C_opt, {n}" for n in PARAM_NAMES) + " |",
                "|---|" + "---|" * len(PARAM_NAMES)]
        for m, sm in r["robustness_summary"].items():
            rows.append(f"| {m} | " + " | ".join(f"{sm[n]:.3g}" for n in PARAM_NAMES) + " |")
        lines.append("Robustness (scales " + ", ".join(f"{s:g}" for s in cfg["robustness"]["scales_percent"])
                     + " %; smaller = more robust):\n\n" + "\n".join(rows))
    tv = r.get("thesis_vector_costs", {})
    if tv:
        parts = []
        for m, d in tv.items():
            for owner, c in d.items():
                parts.append(f"{m} with the thesis's {owner} vector: C = {c['cost_radial']:.3g} m² s")
        lines.append("The thesis's optimum vectors on our arm and reach: " + "; ".join(parts) + ".")
    b = r.get("budget", {})
    if b:
        lines.append(f"Budget: {b['evaluations']} reach simulations, {b['optimiser_and_sweep_wall_seconds']:.1f} s "
                     f"wall for the optimisations and the sweep with {summary['parameters'].get('workers', 1)} "
                     f"worker(s).")
    return "\n\n".join(lines)
