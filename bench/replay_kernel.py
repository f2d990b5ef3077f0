"""The Huxley kernel alone, replayed along the 2-DoF ball arm's first second, and a bit-for-bit check.

    python bench/replay_kernel.py [--repeats 60] [--save-baseline F.npz] [--baseline F.npz] [--evict KB]

The arm (six Huxley muscles, RK4, 0.25 ms, constant excitation 0.5) runs 1 s coupled; its recorded
l_MTC, v_MTC are then replayed through ``kernels.step_set`` alone from the recorded start state,
through raw-address views as the native dispatcher hands them (no reference counts), and the best
of ``--repeats`` replays is printed as ns per muscle-step. The replayed end forces must equal the
coupled run's. ``--save-baseline`` stores the coupled run's forces; ``--baseline`` compares this
code's coupled run with a stored one (``max |dF|``, 0 = bit-identical): the check used for the
kernel passes of docs/coupling.md. ``--evict KB`` reads that much other memory before every step
and reports the step's extra cost (the cache eviction that MuJoCo's step causes in a coupled run).
Prints only (one-off measurements; ``bench_coupling.py`` and ``profile_coupling.py`` write the
tables the docs quote).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from numba import carray, njit

from musclesim.muscles import kernels as K
from musclesim.muscles.jitcache import drop_stale_beside
from musclesim.sim import Simulation, native as N, rollout

# numba caches this script's replay keyed on this file only: drop it when a kernel source changes
drop_stale_beside(__file__)


@njit(cache=True)
def _rf(a):
    return N._f(a.ctypes.data, a.size)


@njit(cache=True)
def _ri(a):
    return N._i(a.ctypes.data, a.size)


@njit(cache=True)
def _replay(kind_ids, p_flat, p_off, s, s_off, L, V, U, dt, out, n_steps, buf, do_step):
    ki, pf, po, sf, so = _ri(kind_ids), _rf(p_flat), _ri(p_off), _rf(s), _ri(s_off)
    o = carray(N._f64p(out.ctypes.data), (out.shape[0], out.shape[1]))
    bb = _rf(buf)
    acc = 0.0
    for j in range(n_steps):
        for i in range(0, bb.shape[0], 8):  # one read per 64-byte line
            acc += bb[i]
        if do_step:
            K.step_set(ki, pf, po, sf, so, L[j + 1], V[j + 1], U[j], False, dt, o)
    return acc


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=60, help="replays; the best is reported")
    ap.add_argument("--save-baseline", metavar="F.npz", help="store the coupled run's forces")
    ap.add_argument("--baseline", metavar="F.npz", help="compare the coupled run's forces with a stored run")
    ap.add_argument("--evict", type=float, default=0.0, metavar="KB", help="memory read before every step")
    args = ap.parse_args()

    sim = Simulation.load("arm_2dof_ball", kind="huxley")
    sim.set_excitation(0.5)
    sim.sync()
    s0 = sim._s.copy()
    rec = rollout(sim, 1.0)
    ms = sim.muscles
    L, V, U, F = (np.ascontiguousarray(a) for a in (rec.l_mtc, rec.v_mtc, rec.excitation, rec.force))
    dt = float(sim.model.opt.timestep)
    n = L.shape[0] - 1
    if args.save_baseline:
        np.savez(args.save_baseline, force=F)
    if args.baseline:
        diff = float(np.abs(F - np.load(args.baseline)["force"]).max())
        print(f"coupled run against {args.baseline}: max |dF| = {diff:g} N" + (" (bit-identical)" if diff == 0 else ""))

    out = np.zeros((len(ms), K.N_OUT))
    s = s0.copy()
    none = np.zeros(8)
    buf = np.random.default_rng(0).random(max(8, int(args.evict * 128)))

    def best(b, do_step):
        t_best = float("inf")
        for _ in range(args.repeats):
            s[:] = s0
            t = time.perf_counter()
            _replay(ms.kind_ids, ms.p_flat, ms.p_off, s, ms.s_off, L, V, U, dt, out, n, b, do_step)
            t_best = min(t_best, time.perf_counter() - t)
        return t_best / n / len(ms) * 1e9

    step = best(none, True)
    if not np.array_equal(out[:, K.OUT_FORCE], F[n]):
        raise AssertionError("the replayed forces differ from the coupled run's")
    print(f"Huxley kernel replay: {step:.1f} ns per muscle-step (best of {args.repeats})")
    if args.evict > 0:
        extra = best(buf, True) - best(buf, False) - step
        print(f"after reading {args.evict:g} KB before every step: {extra:+.1f} ns per muscle-step")


if __name__ == "__main__":
    main()
