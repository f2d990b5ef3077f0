"""MyoSuite's models with MuJoCo's own muscle and converted to each musclesim kind: cost and memory.

    python bench/bench_models.py [--rounds 5] [--models myoelbow,myohand,myoarm,myolegs,myofullbody]
                                 [--kinds huxley,...] [--no-threads] [--no-save]

1. CPU seconds per simulated second (the main thread's CPU time, ``time.thread_time``, so that the
   time a shared machine's other processes take is not counted) of each model with MuJoCo's
   built-in ``<muscle>`` and with its muscles converted (``musclesim.convert``) to each kind, at
   the model's own timestep (MyoSuite's 2 ms), with the plugin's automatic muscle sub-steps (given
   per kind). Interleaved in one process: each round times one short block (``mj_step(nstep=N)``,
   N steps at constant excitation) of every model and kind in turn, the order rotating between
   rounds; every block starts from the same checkpoint (``mj_setState``, the state after 0.1 s of
   band-limited excitation). A kind's ratio is taken per round against the built-in block of the
   same model and round; the tables give the median over rounds.
2. Cost against the number of muscles (6 / 39 / 63 / 80 / 416): microseconds per step, and per
   muscle per step above the built-in model's.
3. ``mujoco.rollout.rollout`` (myoLegs: 4 rollouts of 50 steps, recording every state) and
   ``mujoco.batch.Batch`` (4 simulations of 500 steps) on 1 and 2 threads, best of ``--rounds``;
   the built-in model in the same rounds is the control (:func:`_threads`).
4. Memory per ``MjData``: its buffer (all arrays, the plugin state included) plus the plugins'
   parameter blocks, and its arena (the stack MuJoCo reserves, set by the model).
5. A whole run (:func:`_run`, ``--run-seconds``, default 2; 0: none): each model and each kind of
   ``--run-kinds`` from ``mj_resetData`` through ``--run-seconds`` of the band-limited excitation
   of the conversion check (seed 0, new every step), in blocks of 50 steps interleaved between
   the kinds (the order rotating). CPU seconds per simulated second over the whole run, and each
   kind's total against the built-in model's; also the median block ratio in the first 0.1 s
   (the onset from rest, which the checkpoint of 1. sits at the end of) and after 0.5 s.

6. Huxley's cost against its sub-steps (``--substep-fit``, default 4,6,8,12 on myoLegs; empty:
   none): the whole run of 5. with the built-in model and Huxley at each fixed sub-step count,
   interleaved, and a straight line through the microseconds per muscle-step above the built-in
   model against the sub-steps: its intercept is the part that more or fewer sub-steps do not
   change (mostly the breakpoint cells, whose number grows with the distance the cross-bridges
   travel), its slope the cost of one sub-step. Beside them the budget a 2x target leaves.

Results: ``bench/results/bench_models.json`` (``bench/_record.py``).
"""

from __future__ import annotations

import argparse
import ctypes
import os
import sys
import time
from pathlib import Path

import mujoco
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _record import markdown_table, save  # noqa: E402

import musclesim  # noqa: E402
from musclesim.muscles import KINDS  # noqa: E402
from musclesim.sim import plugin  # noqa: E402
from musclesim.sim.convert_check import band_limited_excitation  # noqa: E402

MODELS = ("myoelbow", "myohand", "myoarm", "myolegs", "myofullbody")
#: steps per timed block (short blocks are rarely preempted on a loaded machine)
BLOCK = {"myoelbow": 200, "myohand": 40, "myoarm": 40, "myolegs": 40, "myofullbody": 10}
STATE = mujoco.mjtState.mjSTATE_INTEGRATION


class Case:
    """One model (built-in or converted) with its checkpoint and block excitation."""

    def __init__(self, name: str, kind: str, model: mujoco.MjModel, seed: int = 0):
        self.name, self.kind, self.m = name, kind, model
        self.d = mujoco.MjData(model)
        n_warm = int(round(0.1 / model.opt.timestep))
        u = band_limited_excitation(model.nu, n_warm + 1, model.opt.timestep, seed=seed)
        for k in range(n_warm):
            self.d.ctrl[:] = u[k]
            mujoco.mj_step(model, self.d)
        self.ctrl = u[n_warm].copy()
        self.x0 = np.empty(mujoco.mj_stateSize(model, STATE))
        mujoco.mj_getState(model, self.d, self.x0, STATE)
        views = plugin.muscles(model, self.d)
        self.substeps = int(next(iter(views.values())).substeps) if views else 0
        self.times: list[float] = []

    def block(self, nstep: int) -> float:
        mujoco.mj_setState(self.m, self.d, self.x0, STATE)
        self.d.ctrl[:] = self.ctrl
        t = time.thread_time()
        mujoco.mj_step(self.m, self.d, nstep=nstep)
        dt = time.thread_time() - t
        if not np.isfinite(self.d.qpos).all():
            raise FloatingPointError(f"{self.name} {self.kind}: non-finite state")
        plugin.check(self.m, self.d)  # a stopped muscle costs less: none may be timed
        return dt


def _memory(model: mujoco.MjModel) -> tuple[float, float]:
    """Bytes of one ``MjData``: its buffer (every array, the plugin state included) plus the musclesim
    plugins' parameter blocks (malloc'd per instance), and its arena (stack; the model's ``memory``)."""
    from musclesim.sim import plugin_native as P

    d = mujoco.MjData(model)
    mujoco.mj_forward(model, d)  # the plugins' blocks are made at the first evaluation
    params = 0
    for ptr in np.asarray(d.plugin_data, dtype=np.uint64):
        if ptr and int(model.nplugin):
            params += ctypes.c_int64.from_address(int(ptr) + 8 * P.I_BYTES).value
    return float(d.nbuffer + params), float(d.narena)


#: the thread measurements on myoLegs: rollouts (recording every step) and batched simulations
T_ROLL, T_ROLL_STEPS, T_BATCH, T_BATCH_STEPS = 4, 50, 4, 500


def _threads(cases: list[Case], rounds: int) -> tuple[dict, str]:
    """``mujoco.rollout.rollout`` (T_ROLL rollouts of T_ROLL_STEPS steps, recording the full state
    into preallocated arrays) and ``mujoco.batch.Batch`` (T_BATCH simulations of T_BATCH_STEPS
    steps, nothing recorded) on 1 and 2 threads from each case's checkpoint, every kind in every
    round (the built-in model is the control: what the two cores give MuJoCo alone at that moment);
    best of the rounds, wall clock."""
    from mujoco import rollout as mrollout
    import mujoco.batch as mbatch

    full = mujoco.mjtState.mjSTATE_FULLPHYSICS
    setup = []
    for c in cases:
        d = mujoco.MjData(c.m)
        mujoco.mj_setState(c.m, d, c.x0, STATE)
        mujoco.mj_forward(c.m, d)
        x0 = np.empty(mujoco.mj_stateSize(c.m, full))
        mujoco.mj_getState(c.m, d, x0, full)
        roll = (np.tile(x0, (T_ROLL, 1)), np.tile(c.ctrl, (T_ROLL, T_ROLL_STEPS, 1)),
                {1: [mujoco.MjData(c.m)], 2: [mujoco.MjData(c.m) for _ in range(2)]},
                np.empty((T_ROLL, T_ROLL_STEPS, x0.size)),  # preallocated: no page faults in the timed calls
                np.empty((T_ROLL, T_ROLL_STEPS, c.m.nsensordata)))
        batches = {n: mbatch.Batch(c.m, T_BATCH, nthread=n) for n in (1, 2)}
        setup.append((c, d, roll, batches))
    best = {(c.kind, tool, n): np.inf for c in cases for tool in ("rollout", "batch") for n in (1, 2)}
    out = {}
    for _ in range(rounds):
        for n in (1, 2):
            for c, d, (x0s, ctrl, datas, st, sd), batches in setup:
                t = time.perf_counter()
                mrollout.rollout(c.m, datas[n], x0s, ctrl, state=st, sensordata=sd)
                best[(c.kind, "rollout", n)] = min(best[(c.kind, "rollout", n)], time.perf_counter() - t)
                out[(c.kind, "rollout", n)] = st[:, -1].copy()
                b = batches[n]
                b.reset(stage=mujoco.mjtStage.mjSTAGE_NONE)
                for field in ("qpos", "qvel", "act", "plugin_state", "ctrl"):
                    if getattr(d, field).size:
                        b.bind(field)[:] = getattr(d, field)
                b.forward()
                t = time.perf_counter()
                b.step(nstep=T_BATCH_STEPS)
                best[(c.kind, "batch", n)] = min(best[(c.kind, "batch", n)], time.perf_counter() - t)
                out[(c.kind, "batch", n)] = np.array([b.get_data(i).qpos for i in range(T_BATCH)])
    res: dict = {}
    rows = []
    for tool in ("rollout", "batch"):
        control = best[("builtin", tool, 1)] / best[("builtin", tool, 2)]
        for c in cases:
            t1, t2 = best[(c.kind, tool, 1)], best[(c.kind, tool, 2)]
            same = bool(np.array_equal(out[(c.kind, tool, 1)], out[(c.kind, tool, 2)]))
            res.setdefault(c.kind, {})[tool] = {"1": t1, "2": t2, "speedup": t1 / t2, "identical": same,
                                                "relative_to_builtin": t1 / t2 / control}
            rows.append([f"`mujoco.{tool}`", c.kind if c.kind == "builtin" else f"`{c.kind}`", f"{t1:.3f}",
                         f"{t2:.3f}", f"{t1 / t2:.2f}", f"{t1 / t2 / control:.2f}", "yes" if same else "no"])
    table = markdown_table(["myoLegs (80 muscles)", "muscles", "1 thread (s)", "2 threads (s)", "speed-up",
                            "speed-up / built-in's", "bit-identical"], rows) \
        + (f"\n\n`mujoco.rollout.rollout`: {T_ROLL} rollouts of {T_ROLL_STEPS} steps recording the full state; "
           f"`mujoco.batch.Batch`: {T_BATCH} simulations of {T_BATCH_STEPS} steps; from the checkpoint, wall clock, "
           f"best of {rounds} interleaved rounds. The built-in rows (MuJoCo's own muscles) are the control.")
    return res, table


#: the whole run's blocks (steps): the kinds alternate every block
RUN_BLOCK = 50


def _run(name: str, models: dict[str, mujoco.MjModel], seconds: float) -> tuple[dict, list]:
    """Every model of ``models`` (kind -> compiled model; ``builtin`` first) from reset through
    ``seconds`` of band-limited excitation, interleaved in blocks of RUN_BLOCK steps."""
    base = models["builtin"]
    dt = base.opt.timestep
    n = int(round(seconds / dt)) // RUN_BLOCK * RUN_BLOCK
    u = band_limited_excitation(base.nu, n, dt, seed=0)
    datas = {k: mujoco.MjData(m) for k, m in models.items()}
    kinds = list(models)
    times = {k: np.zeros(n // RUN_BLOCK) for k in kinds}
    for b in range(n // RUN_BLOCK):
        for k in kinds[b % len(kinds):] + kinds[:b % len(kinds)]:
            m, d = models[k], datas[k]
            t = time.thread_time()
            for j in range(b * RUN_BLOCK, (b + 1) * RUN_BLOCK):
                d.ctrl[:] = u[j]
                mujoco.mj_step(m, d)
            times[k][b] = time.thread_time() - t
    for k in kinds:
        if not np.isfinite(datas[k].qpos).all():
            raise FloatingPointError(f"{name} {k}: non-finite state in the run")
        plugin.check(models[k], datas[k])
    sim = n * dt
    onset = max(1, int(round(0.1 / dt / RUN_BLOCK)))
    late = int(round(0.5 / dt / RUN_BLOCK))
    res = {"seconds": sim, "builtin_cpu_per_sim_s": float(times["builtin"].sum() / sim), "kinds": {}}
    row = [f"`{name}`", f"{sim:g}", f"{times['builtin'].sum() / sim:.3f}"]
    for k in kinds[1:]:
        r = times[k] / times["builtin"]
        total = float(times[k].sum() / times["builtin"].sum())
        res["kinds"][k] = {"cpu_per_sim_s": float(times[k].sum() / sim), "ratio_to_builtin": total,
                           "onset_block_ratio": float(np.median(r[:onset])),
                           "late_block_ratio": float(np.median(r[late:])) if late < r.size else None}
        row.append(f"{times[k].sum() / sim:.3f} ({total:.2f}×; {np.median(r[:onset]):.1f}× → "
                   f"{np.median(r[late:]) if late < r.size else float('nan'):.2f}×)")
    return res, row


def _substep_fit(name: str, counts: list[int], seconds: float) -> tuple[dict, str]:
    """6.: Huxley on model ``name`` at each of ``counts`` fixed sub-steps against the built-in model
    over the whole run of :func:`_run`, and the line through the cost per muscle-step."""
    import myo_sim

    base = myo_sim.load_spec(name).compile()
    models = {"builtin": base, **{str(n): musclesim.convert(myo_sim.load_spec(name), "huxley", substeps=n).compile()
                                  for n in counts}}
    res, _row = _run(name, models, seconds)
    dt = base.opt.timestep
    builtin_us = res["builtin_cpu_per_sim_s"] * dt * 1e6
    rows, per = [], []
    for n in counts:
        k = res["kinds"][str(n)]
        us = k["cpu_per_sim_s"] * dt * 1e6
        per.append((us - builtin_us) / base.nu)
        rows.append([n, f"{us:.0f}", f"{k['ratio_to_builtin']:.2f}", f"{per[-1]:.2f}"])
    slope, intercept = np.polyfit(np.array(counts, float), np.array(per), 1)
    budget = builtin_us / base.nu
    fit = {"model": name, "muscles": base.nu, "seconds": res["seconds"], "builtin_us_per_step": builtin_us,
           "substeps": counts, "us_per_muscle_step_above_builtin": per, "intercept_us": float(intercept),
           "slope_us_per_substep": float(slope), "budget_2x_us": budget,
           "ratio_at_intercept": float(1.0 + intercept / budget), "ratio_at_1_substep": float(1.0 + (intercept + slope) / budget)}
    table = markdown_table([f"{name}, `huxley` sub-steps", "µs/step", "× built-in",
                            "µs per muscle-step above built-in"], rows) + (
        f"\n\nThe whole run ({res['seconds']:g} s from reset, band-limited excitation), the built-in model at "
        f"{builtin_us:.0f} µs/step. A line through the last column: {intercept:.2f} µs + {slope:.3f} µs per sub-step "
        f"per muscle-step. A 2× target leaves {budget:.2f} µs per muscle-step (the built-in model's whole step per "
        f"muscle); the intercept alone gives {fit['ratio_at_intercept']:.2f}×, one sub-step "
        f"{fit['ratio_at_1_substep']:.2f}×.")
    return fit, table


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--models", default=",".join(MODELS))
    ap.add_argument("--kinds", default=",".join(KINDS))
    ap.add_argument("--no-threads", action="store_true")
    ap.add_argument("--run-seconds", type=float, default=2.0, help="the whole run (5.); 0: none")
    ap.add_argument("--run-kinds", default="huxley,hill_expanded,hill_simple")
    ap.add_argument("--substep-fit", default="4,6,8,12", help="6.: Huxley's fixed sub-steps on myoLegs; '': none")
    ap.add_argument("--no-save", action="store_true")
    a = ap.parse_args(argv)
    import myo_sim

    load0 = os.getloadavg()
    models, kinds = a.models.split(","), a.kinds.split(",")
    cases: dict[tuple[str, str], Case] = {}
    nmus, dt, memory = {}, {}, {}
    for name in models:
        spec = myo_sim.load_spec(name)
        base = spec.compile()
        nmus[name], dt[name] = base.nu, base.opt.timestep
        cases[(name, "builtin")] = Case(name, "builtin", base)
        memory[(name, "builtin")] = _memory(base)
        for kind in kinds:
            m = musclesim.convert(spec, kind).compile()
            cases[(name, kind)] = Case(name, kind, m)
            memory[(name, kind)] = _memory(m)
        print(f"{name}: {base.nu} muscles, built", flush=True)
    order = list(cases)
    for r in range(a.rounds):
        rot = order[r % len(order):] + order[:r % len(order)]
        for key in rot:
            c = cases[key]
            c.times.append(c.block(BLOCK[c.name]))
        print(f"round {r + 1}/{a.rounds}", flush=True)
    results: dict = {"rounds": a.rounds, "load_before": list(load0), "models": {}}
    rows, mrows, memrows = [], [], []
    for name in models:
        b = cases[(name, "builtin")]
        nstep = BLOCK[name]
        per_sim = lambda c: float(np.median(c.times)) / (nstep * dt[name])  # CPU s per simulated s
        res = {"muscles": nmus[name], "timestep": dt[name], "builtin_cpu_per_sim_s": per_sim(b),
               "builtin_us_per_step": float(np.median(b.times)) / nstep * 1e6,
               "memory_builtin_kB": memory[(name, "builtin")][0] / 1e3,
               "arena_MB": memory[(name, "builtin")][1] / 1e6, "kinds": {}}
        row = [f"`{name}`", nmus[name], f"{dt[name] * 1e3:g}", f"{per_sim(b):.3f}"]
        mrow = [f"`{name}`", nmus[name], f"{res['builtin_us_per_step']:.0f}"]
        memrow = [f"`{name}`", f"{memory[(name, 'builtin')][1] / 1e6:.1f}", f"{memory[(name, 'builtin')][0] / 1e3:.0f}"]
        for kind in kinds:
            c = cases[(name, kind)]
            ratio = float(np.median(np.array(c.times) / np.array(b.times)))
            us = float(np.median(c.times)) / nstep * 1e6
            per_muscle = (us - res["builtin_us_per_step"]) / nmus[name]
            res["kinds"][kind] = {"cpu_per_sim_s": per_sim(c), "ratio_to_builtin": ratio, "substeps": c.substeps,
                                  "us_per_step": us, "us_per_muscle_step_above_builtin": per_muscle,
                                  "memory_kB": memory[(name, kind)][0] / 1e3}
            row.append(f"{per_sim(c):.3f} ({ratio:.2f}×, {c.substeps})")
            mrow.append(f"{us:.0f} ({per_muscle:.1f})")
            memrow.append(f"{memory[(name, kind)][0] / 1e3:.0f}")
        rows.append(row)
        mrows.append(mrow)
        memrows.append(memrow)
        results["models"][name] = res
    kcols = [f"`{k}`" for k in kinds]
    tables = {
        "cost": markdown_table(["model", "muscles", "step (ms)", "MuJoCo `<muscle>`", *kcols], rows)
        + f"\n\nCPU seconds per simulated second (main thread), median of {a.rounds} interleaved rounds; in brackets the "
          "median per-round ratio to the built-in model and the muscle sub-steps per MuJoCo step (`auto`).",
        "muscles": markdown_table(["model", "muscles", "MuJoCo `<muscle>` (µs/step)", *kcols], mrows)
        + "\n\nMicroseconds per MuJoCo step; in brackets the microseconds per muscle per step above the built-in model.",
        "memory": markdown_table(["model", "arena (MB, all)", "MuJoCo `<muscle>` (kB)", *kcols], memrows)
        + "\n\nMemory per `MjData`: the arena (MuJoCo's stack, set by the model, the same for every kind), then "
          "the buffer of every array (the muscle state in `plugin_state` included) plus musclesim's parameter "
          "blocks, in kB.",
    }
    if a.run_seconds > 0:
        run_kinds = [k for k in a.run_kinds.split(",") if k in kinds]
        results["run"], run_rows = {}, []
        for name in models:
            ms = {"builtin": cases[(name, "builtin")].m, **{k: cases[(name, k)].m for k in run_kinds}}
            results["run"][name], row = _run(name, ms, a.run_seconds)
            run_rows.append(row)
            print(f"{name}: whole run done", flush=True)
        tables["run"] = markdown_table(["model", "run (s)", "MuJoCo `<muscle>`", *[f"`{k}`" for k in run_kinds]],
                                       run_rows) + (
            f"\n\nCPU seconds per simulated second over a whole run from reset: {a.run_seconds:g} s of band-limited "
            f"excitation (the conversion check's, seed 0), the kinds interleaved in blocks of {RUN_BLOCK} steps; in "
            "brackets the run's total against the built-in model's, and the median block ratio in the first 0.1 s "
            "→ after 0.5 s.")
    if a.substep_fit and a.run_seconds > 0 and "huxley" in kinds:
        results["substep_fit"], tables["substep_fit"] = _substep_fit(
            "myolegs", [int(n) for n in a.substep_fit.split(",")], a.run_seconds)
    if not a.no_threads and "myolegs" in models:
        kinds_t = ["builtin"] + [k for k in ("hill_expanded", "huxley") if k in kinds]
        results["threads"], tables["threads"] = _threads([cases[("myolegs", k)] for k in kinds_t], a.rounds)
    results["load_after"] = list(os.getloadavg())
    for t in tables.values():
        print(t + "\n")
    print(f"load before {load0[0]:.1f}, after {results['load_after'][0]:.1f}")
    if not a.no_save:
        print(save("bench_models", results, tables=tables))
    return 0


if __name__ == "__main__":
    sys.exit(main())
