"""Many simulations per process: throughput of musclesim.sim.batch with 1, 2, ... threads up to nproc.

Workloads (each timed with every thread count in interleaved rounds -- 1, 2, ..., 1, 2, ... --
best round kept; ratios are to one thread in the same run):

* ``step``: a :class:`musclesim.sim.SimBatch` of ``--sims`` bound 2-DoF ball arms (six muscles,
  RK4, 0.25 ms) stepped ``--steps`` MuJoCo steps each, per muscle kind;
* ``vector env``: ``envs.load_vector("arm2dof", "reach", --sims)`` stepped ``--env-steps`` control
  steps with random actions (next-step autoreset);
* ``independent runs``: ``--sims`` short runs that each build their own simulation and roll it out,
  on threads (:func:`musclesim.sim.parallel_map`) and, for comparison, on ``nproc`` worker
  processes (``musclesim.executor.get_executor("local")``, fork);
* ``Exp 2a search round``: the coarse grid (5 excitations) of the first region for two models,
  ``exp2.simulate_task`` at default fidelity (10 s runs), on ``ThreadExecutor`` (1 .. nproc threads)
  and ``LocalExecutor`` (nproc processes): the decision whether the Exp 2 searches use threads
  (``--no-exp2`` leaves it out).

Wall-clock times (threads share the wall clock); the machine's load is recorded with the results.

    python bench/bench_batch.py [--sims 8] [--steps 2000] [--rounds 3] [--no-save]

Writes ``bench/results/bench_batch.json`` (``bench/_record.py``; table ``scaling``).
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _record import markdown_table, save  # noqa: E402

from musclesim import envs  # noqa: E402
from musclesim.executor import LocalExecutor, ThreadExecutor, get_executor  # noqa: E402
from musclesim.experiments import exp2, registry  # noqa: E402
from musclesim.sim import SimBatch, Simulation, ThreadPool, batch, rollout  # noqa: E402
from musclesim.sim.warm import warm_up  # noqa: E402

MODEL = "arm_2dof_ball"


def _run_one(args: tuple[str, float, float]) -> float:
    """One independent run (module level: picklable for the process pool): build, roll out, close."""
    kind, e, duration = args
    sim = Simulation.load(MODEL, kind=kind, activation=0.02)
    try:
        rec = rollout(sim, duration, excitation=e)
        return float(rec.qpos[-1, 0])
    finally:
        sim.close()


def bench_step(kind: str, n_sims: int, n_steps: int, threads: list[int], rounds: int) -> dict[int, float]:
    """Sim-steps per second of one SimBatch per thread count."""
    sims = [Simulation.load(MODEL, kind=kind, activation=0.02) for _ in range(n_sims)]
    for i, s in enumerate(sims):
        s.set_excitation(0.05 + 0.02 * i)
    pools = {t: ThreadPool(t) for t in threads}
    batches = {t: SimBatch(sims, pool=pools[t], own=False) for t in threads}
    batches[threads[0]].step(20)  # warm-up
    best = {t: float("inf") for t in threads}
    for _ in range(rounds):
        for t in threads:
            t0 = time.perf_counter()
            batches[t].step(n_steps)
            best[t] = min(best[t], time.perf_counter() - t0)
    for p in pools.values():
        p.close()
    for s in sims:
        s.close()
    return {t: n_sims * n_steps / best[t] for t in threads}


def bench_vector(kind: str, n_envs: int, n_steps: int, threads: list[int], rounds: int) -> dict[int, float]:
    """Environment steps per second of one vector environment per thread count."""
    venvs = {t: envs.load_vector("arm2dof", "reach", n_envs, muscle=kind, seeds=0, threads=t) for t in threads}
    rng = np.random.RandomState(0)
    for v in venvs.values():
        v.reset()
        v.step(rng.uniform(0, 1, v.action_spec().shape))
    best = {t: float("inf") for t in threads}
    for _ in range(rounds):
        for t in threads:
            v = venvs[t]
            acts = rng.uniform(0, 1, (n_steps,) + v.action_spec().shape)
            t0 = time.perf_counter()
            for a in acts:
                v.step(a)
            best[t] = min(best[t], time.perf_counter() - t0)
    for v in venvs.values():
        v.close()
    return {t: n_envs * n_steps / best[t] for t in threads}


def bench_runs(kind: str, n_runs: int, duration: float, threads: list[int], rounds: int) -> dict[str, float]:
    """Runs per second: threads (each count) and nproc worker processes."""
    jobs = [(kind, 0.05 + 0.9 * i / max(1, n_runs - 1), duration) for i in range(n_runs)]
    _run_one(jobs[0])  # warm-up: kernels loaded before the workers fork
    nproc = batch.default_threads()
    best: dict[str, float] = {f"threads={t}": float("inf") for t in threads}
    best[f"processes={nproc}"] = float("inf")
    ref = [_run_one(j) for j in jobs]
    with get_executor("local", workers=nproc) as ex:
        for _ in range(rounds):
            for t in threads:
                t0 = time.perf_counter()
                out = batch.parallel_map(_run_one, jobs, threads=t)
                best[f"threads={t}"] = min(best[f"threads={t}"], time.perf_counter() - t0)
                assert out == ref  # same numbers whatever the thread count
            t0 = time.perf_counter()
            res = dict(ex.map(_run_one, {str(i): j for i, j in enumerate(jobs)}))
            best[f"processes={nproc}"] = min(best[f"processes={nproc}"], time.perf_counter() - t0)
            assert [res[str(i)] for i in range(n_runs)] == ref
    return {k: n_runs / v for k, v in best.items()}


def bench_exp2(threads: list[int], rounds: int, variants: tuple[str, ...] = ("huxley", "hill_expanded")
               ) -> dict[str, float]:
    """Exp 2a tasks per second: threads (each count) and nproc processes, interleaved rounds."""
    cfg = registry.load("exp2a")
    rid = cfg["regions"][0]["id"]
    tasks = {f"{v}/{e}": exp2.task_args(cfg, v, rid, e) for v in variants for e in (0.0, 0.25, 0.5, 0.75, 1.0)}
    warm_up()  # as LocalExecutor does before its workers fork
    nproc = batch.default_threads()
    engines = {f"threads={t}": ThreadExecutor(t) for t in threads}
    engines[f"processes={nproc}"] = LocalExecutor(nproc)
    best = {k: float("inf") for k in engines}
    ref = None
    try:
        for _ in range(rounds):
            for name, ex in engines.items():
                t0 = time.perf_counter()
                res = dict(ex.map(exp2.simulate_task, tasks))
                best[name] = min(best[name], time.perf_counter() - t0)
                verdicts = {k: (v["stable"], v["max_dev_m"]) for k, v in res.items()}
                assert ref is None or verdicts == ref  # the engine decides where, never what
                ref = verdicts
    finally:
        for ex in engines.values():
            ex.close()
    return {k: len(tasks) / v for k, v in best.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sims", type=int, default=8, help="simulations / environments / runs per batch")
    ap.add_argument("--steps", type=int, default=2000, help="MuJoCo steps per simulation (step workload)")
    ap.add_argument("--env-steps", type=int, default=25, help="control steps (vector env workload)")
    ap.add_argument("--run-s", type=float, default=0.25, help="simulated seconds per independent run")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--kinds", default="huxley,hill_simple")
    ap.add_argument("--no-exp2", action="store_true", help="leave out the Exp 2a search round")
    ap.add_argument("--no-save", action="store_true")
    args = ap.parse_args()
    nproc = batch.default_threads()
    threads = list(range(1, nproc + 1))
    kinds = [k for k in args.kinds.split(",") if k]
    rows, results = [], []
    for kind in kinds:
        for name, res in ((f"step ({args.sims} sims x {args.steps} steps)",
                           bench_step(kind, args.sims, args.steps, threads, args.rounds)),
                          (f"vector env arm2dof/reach ({args.sims} envs)",
                           bench_vector(kind, args.sims, args.env_steps, threads, args.rounds))):
            unit = "sim-steps/s" if name.startswith("step") else "env steps/s"
            for t in threads:
                rows.append((name, kind, f"{t} thread{'s' * (t > 1)}", f"{res[t]:,.0f} {unit}", f"{res[t] / res[1]:.2f}"))
                results.append({"workload": name, "muscle": kind, "workers": f"threads={t}", "throughput": res[t],
                                "unit": unit, "ratio_to_1_thread": res[t] / res[1]})
            print(rows[-1], flush=True)
        res = bench_runs(kind, args.sims, args.run_s, threads, args.rounds)
        name = f"independent runs ({args.sims} x {args.run_s:g} s)"
        for k, v in res.items():
            rows.append((name, kind, k.replace("=", " "), f"{v:.2f} runs/s", f"{v / res['threads=1']:.2f}"))
            results.append({"workload": name, "muscle": kind, "workers": k, "throughput": v, "unit": "runs/s",
                            "ratio_to_1_thread": v / res["threads=1"]})
        print(rows[-1], flush=True)
    if not args.no_exp2:
        res = bench_exp2(threads, args.rounds)
        name = "Exp 2a search round (10 x 10 s runs)"
        for k, v in res.items():
            rows.append((name, "huxley + hill_expanded", k.replace("=", " "), f"{v:.2f} runs/s",
                         f"{v / res['threads=1']:.2f}"))
            results.append({"workload": name, "muscle": "huxley + hill_expanded", "workers": k, "throughput": v,
                            "unit": "runs/s", "ratio_to_1_thread": v / res["threads=1"]})
        print(rows[-1], flush=True)
    table = markdown_table(["workload", "muscle", "workers", "throughput", "ratio to 1 thread"], rows)
    print("\n" + table + f"\n\nnproc {nproc}; load {os.getloadavg()[0]:.1f}")
    if not args.no_save:
        print("wrote", save("bench_batch", {"args": vars(args), "rows": results}, tables={"scaling": table}))


if __name__ == "__main__":
    main()
