"""The engine plugins with MuJoCo's own parallel tools, and the first import of a process.

    python bench/bench_plugin.py [--rollouts 8] [--steps 2000] [--repeats 5] [--cold] [--no-save]

1. ``mujoco.rollout.rollout`` and ``mujoco.batch.Batch`` of the 2-DoF ball arm with six Huxley
   plugin muscles (``musclesim.sim.plugin_model``, one shared instance; RK4 0.25 ms): ``--rollouts``
   rollouts of ``--steps`` steps on 1 and on 2 threads, interleaved ``--repeats`` times (best of
   the repeats, so that a busy moment of a shared machine does not decide); speed-up = 1-thread
   time / 2-thread time. Both are checked to give the same states bit for bit. The same runs of the
   arm with MuJoCo's built-in ``<muscle>`` (``bench_coupling.builtin_arm``; no musclesim code),
   interleaved with them, give what the machine's two cores allow at that moment (the host's
   ceiling): a shared VM's second core is not always a whole core. ``relative_to_builtin`` = the
   plugin's speed-up / the built-in arm's.
2. The first ``import musclesim`` + compile of a plugin model in a fresh process, with numba's cache
   warm; with ``--cold`` also with an empty cache (``NUMBA_CACHE_DIR`` a new folder: every kernel
   compiles, minutes).
Results go to ``bench/results/bench_plugin.json``; docs/coupling.md quotes its table.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _record import markdown_table, save  # noqa: E402

from bench_coupling import builtin_arm  # noqa: E402

from musclesim.sim.plugin_model import load_plugin_model  # noqa: E402

_FIRST = """import time; t = time.perf_counter()
import musclesim, mujoco
t1 = time.perf_counter()
m = mujoco.MjModel.from_xml_string('''<mujoco><extension><plugin plugin="musclesim.huxley"/></extension>
<worldbody><body><joint name="x" type="slide"/><geom size=".03" mass="1"/></body></worldbody>
<actuator><plugin plugin="musclesim.huxley" joint="x"><config key="length_offset" value="0.32"/></plugin>
</actuator></mujoco>''')
d = mujoco.MjData(m); mujoco.mj_step(m, d)
print(t1 - t, time.perf_counter() - t1)
"""


def _first(env: dict) -> tuple[float, float]:
    out = subprocess.run([sys.executable, "-c", _FIRST], env=env, capture_output=True, text=True, check=True)
    a, b = out.stdout.split()
    return float(a), float(b)


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rollouts", type=int, default=8)
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--cold", action="store_true", help="also time a first run with an empty numba cache")
    ap.add_argument("--no-save", action="store_true")
    args = ap.parse_args(argv)
    load0 = os.getloadavg()[0]
    from mujoco import rollout as mrollout
    import mujoco.batch as mbatch

    models = {"plugin": load_plugin_model("arm_2dof_ball", kind="huxley"), "builtin": builtin_arm()}
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    muscles = list(range(6))  # the six muscles in both (the plugin arm's last two actuators: passive torques)
    setup = {}
    for which, m in models.items():
        d0 = mujoco.MjData(m)
        mujoco.mj_forward(m, d0)
        x0 = np.empty(mujoco.mj_stateSize(m, spec))
        mujoco.mj_getState(m, d0, x0, spec)
        ctrl = np.zeros((args.rollouts, args.steps, m.nu))
        ctrl[:, :, muscles] = np.linspace(0.2, 0.8, args.rollouts)[:, None, None]
        setup[which] = (np.tile(x0, (args.rollouts, 1)), ctrl,
                        {1: [mujoco.MjData(m)], 2: [mujoco.MjData(m) for _ in range(2)]},
                        {n: mbatch.Batch(m, args.rollouts, nthread=n) for n in (1, 2)})
    series = [(w, k) for w in models for k in ("rollout", "batch")]
    times: dict = {wk: {1: [], 2: []} for wk in series}
    states = {}
    for _ in range(args.repeats):
        for n in (1, 2):
            for which, m in models.items():
                x0, ctrl, datas, batches = setup[which]
                t = time.perf_counter()
                st, _ = mrollout.rollout(m, datas[n], x0, ctrl)
                times[(which, "rollout")][n].append(time.perf_counter() - t)
                states[(which, "rollout", n)] = st[:, -1]
                b = batches[n]
                b.reset()
                b.bind("ctrl")[:] = ctrl[:, 0]
                t = time.perf_counter()
                b.step(nstep=args.steps)
                times[(which, "batch")][n].append(time.perf_counter() - t)
                states[(which, "batch", n)] = np.array([b.get_data(i).qpos for i in range(args.rollouts)])
    same = {wk: bool(np.array_equal(states[(*wk, 1)], states[(*wk, 2)])) for wk in series}
    res: dict = {"model": "arm_2dof_ball, 6 Huxley plugin muscles, RK4 0.25 ms", "rollouts": args.rollouts,
                 "steps": args.steps, "repeats": args.repeats, "load_before": load0,
                 "bit_identical": {k: same[("plugin", k)] for k in ("rollout", "batch")},
                 "builtin_bit_identical": {k: same[("builtin", k)] for k in ("rollout", "batch")}}
    rows = []
    for k in ("rollout", "batch"):
        for which, key, label in (("plugin", k, "Huxley plugin"), ("builtin", f"builtin_{k}", "`<muscle>`")):
            t1, t2 = min(times[(which, k)][1]), min(times[(which, k)][2])
            e = res[key] = {"s_1thread": t1, "s_2threads": t2, "speedup": t1 / t2,
                            "us_per_step_1thread": t1 / (args.rollouts * args.steps) * 1e6}
            print(f"{k:8s} {label:14s} 1 thread {t1:.3f} s, 2 threads {t2:.3f} s: x{t1 / t2:.2f} "
                  f"({e['us_per_step_1thread']:.1f} us/step on 1 thread; bit-identical {same[(which, k)]})")
            rows.append((f"`mujoco.{k}`", label, f"{t1:.3f}", f"{t2:.3f}", f"{t1 / t2:.2f}",
                         "yes" if same[(which, k)] else "NO"))
        rel = res[k]["relative_to_builtin"] = res[k]["speedup"] / res[f"builtin_{k}"]["speedup"]
        print(f"{k:8s} Huxley plugin's speed-up / the built-in arm's: {rel:.3f}")
    env = {**os.environ}
    warm = [_first(env) for _ in range(3)]
    res["first_import_s"], res["first_compile_step_s"] = min(w[0] for w in warm), min(w[1] for w in warm)
    print(f"fresh process, warm cache: import musclesim {res['first_import_s']:.2f} s, compile + first step "
          f"{res['first_compile_step_s']:.2f} s")
    first = [("warm numba cache", f"{res['first_import_s']:.2f}", f"{res['first_compile_step_s']:.2f}")]
    if args.cold:
        with tempfile.TemporaryDirectory() as tmp:
            a, b = _first({**env, "NUMBA_CACHE_DIR": tmp})
        res["cold_import_s"], res["cold_compile_step_s"] = a, b
        print(f"fresh process, empty cache: import musclesim {a:.1f} s, compile + first step {b:.1f} s")
        first.append(("empty numba cache", f"{a:.1f}", f"{b:.1f}"))
    tables = {"threads": markdown_table(("2-DoF arm", "muscles", "1 thread (s)", "2 threads (s)",
                                         "speed-up", "bit-identical"), rows)
              + f"\n\n{args.rollouts} rollouts of {args.steps} steps, best of {args.repeats}, interleaved; the "
              "`<muscle>` rows (no musclesim code) show what the machine's two cores gave at that moment. "
              f"Huxley plugin's speed-up / the built-in arm's: rollout {res['rollout']['relative_to_builtin']:.3f}, "
              f"batch {res['batch']['relative_to_builtin']:.3f}.",
              "first": markdown_table(("fresh process", "`import musclesim` (s)", "model compile + first step (s)"),
                                      first)}
    res["load_after"] = os.getloadavg()[0]
    if not args.no_save:
        print(f"wrote {save('bench_plugin', res, tables=tables)}")
    return res


if __name__ == "__main__":
    main()
