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
3. ``mujoco.rollout.rollout`` on 1 and 2 threads (myoLegs: 4 rollouts of 50 steps), best of
   ``--rounds``.
4. Memory per ``MjData``: its buffer (all arrays, the plugin state included) plus the plugins'
   parameter blocks, and its arena (the stack MuJoCo reserves, set by the model).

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


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--models", default=",".join(MODELS))
    ap.add_argument("--kinds", default=",".join(KINDS))
    ap.add_argument("--no-threads", action="store_true")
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
    if not a.no_threads and "myolegs" in models:
        from mujoco import rollout as mrollout

        trows = []
        results["threads"] = {}
        for kind in ["builtin"] + [k for k in ("hill_expanded", "huxley") if k in kinds]:
            c = cases[("myolegs", kind)]
            x0 = np.empty(mujoco.mj_stateSize(c.m, mujoco.mjtState.mjSTATE_FULLPHYSICS))
            d = mujoco.MjData(c.m)
            mujoco.mj_setState(c.m, d, c.x0, STATE)
            mujoco.mj_forward(c.m, d)
            mujoco.mj_getState(c.m, d, x0, mujoco.mjtState.mjSTATE_FULLPHYSICS)
            nroll, nstep = 4, 50
            x0s = np.tile(x0, (nroll, 1))
            ctrl = np.tile(c.ctrl, (nroll, nstep, 1))
            datas = {1: [mujoco.MjData(c.m)], 2: [mujoco.MjData(c.m) for _ in range(2)]}
            st = np.empty((nroll, nstep, x0.size))  # preallocated: no page faults in the timed calls
            sd = np.empty((nroll, nstep, c.m.nsensordata))
            best = {1: np.inf, 2: np.inf}
            out = {}
            for _ in range(a.rounds):
                for n in (1, 2):
                    t = time.perf_counter()
                    mrollout.rollout(c.m, datas[n], x0s, ctrl, state=st, sensordata=sd)
                    best[n] = min(best[n], time.perf_counter() - t)
                    out[n] = st[:, -1]
            same = bool(np.array_equal(out[1], out[2]))
            results["threads"][kind] = {"1": best[1], "2": best[2], "speedup": best[1] / best[2], "identical": same}
            trows.append([kind if kind == "builtin" else f"`{kind}`", f"{best[1]:.3f}", f"{best[2]:.3f}",
                          f"{best[1] / best[2]:.2f}", "yes" if same else "no"])
        tables["threads"] = markdown_table(["myoLegs (80 muscles)", "1 thread (s)", "2 threads (s)", "speed-up",
                                            "bit-identical"], trows) \
            + f"\n\n`mujoco.rollout.rollout`, 4 rollouts of 50 steps (wall clock), best of {a.rounds}."
    results["load_after"] = list(os.getloadavg())
    for t in tables.values():
        print(t + "\n")
    print(f"load before {load0[0]:.1f}, after {results['load_after'][0]:.1f}")
    if not a.no_save:
        print(save("bench_models", results, tables=tables))
    return 0


if __name__ == "__main__":
    sys.exit(main())
