"""The Huxley split cells' re-split on their breakpoints (docs/models.md 2.3, item 5): accuracy and counts.

    python bench/bench_resplit.py            # accuracy (about 10 s)
    python bench/bench_resplit.py --counts   # what the breakpoint cells do per muscle-step (about 1 min)

**Accuracy.** One compliant-tendon Huxley muscle (F_max 1 kN, default parameters otherwise) on a 2 s
protocol: 0.5 s held, a 20 mm stretch at 0.1 m/s, a 4 Hz +-2 mm sine from 1 s, a 30 mm release at
0.5 m/s from 1.7 s; excitation 0.1, then 0.6, plus a 3 Hz term from 1.2 s. Force and stiffness at
600 bins against the same scheme at 6 000 bins, at dt = 0.25 and 0.1 ms: the worst error over the
run and over the release (t >= 1.7 s), relative to the largest value at 6 000 bins.

**Counts** (``--counts``): the 2-DoF ball arm's first ``--steps`` steps (six Huxley muscles, constant
excitation 0.5) recorded coupled, then replayed through the kernels as plain Python
(``NUMBA_DISABLE_JIT=1``, in a child process), counting per muscle-step the breakpoint cells of the
general rule and of the three-piece path, the pieces and crossings of the general rule, the libm
``exp`` calls of ``exp_near`` (the ones the breakpoint cells make), and the corrector's shift |xi|
in bins. Run at a commit before the re-split (no three-piece path), it gives the "before" counts.
Prints only.
"""

from __future__ import annotations

import argparse
import collections
import os
import subprocess
import sys
import tempfile

import numpy as np


def protocol(dt: float, l0: float):
    t = np.arange(0.0, 2.0 + dt / 2, dt)
    l = np.full_like(t, l0)
    l += np.clip((t - 0.5) * 0.1, 0, 0.02)
    l += np.where(t > 1.0, 0.002 * np.sin(2 * np.pi * 4 * (t - 1.0)), 0.0)
    l -= np.clip((t - 1.7) * 0.5, 0, 0.03)
    u = np.where(t < 0.2, 0.1, 0.6) + 0.3 * (t > 1.2) * np.sin(2 * np.pi * 3 * t) ** 2
    return t, l, u


def accuracy() -> None:
    from musclesim.muscles import create, simulate

    print("| dt (ms) | output | worst error, 600 vs 6000 bins | over the release (t >= 1.7 s) |")
    print("|---|---|---|---|")
    for dt in (2.5e-4, 1e-4):
        runs = {}
        for nb in (600, 6000):
            m = create("huxley", n_bins=nb, f_max=1000.0)
            t, l, u = protocol(dt, m.params.l_ce_opt + m.params.resolved_l_se_slack * 1.02)
            runs[nb] = simulate(m, t, l, excitation=u)
        rel = t >= 1.7
        for out in ("force", "stiffness"):
            fine, coarse = getattr(runs[6000], out), getattr(runs[600], out)
            scale = np.abs(fine).max()
            err = np.abs(coarse - fine) / scale
            print(f"| {dt * 1e3:g} | {out} | {err.max():.3e} | {err[rel].max():.3e} |")


def counts(steps: int) -> None:
    """Record the arm (compiled), then replay it in a child process with the JIT off."""
    from musclesim.sim import Simulation, rollout

    sim = Simulation.load("arm_2dof_ball", kind="huxley")
    sim.set_excitation(0.5)
    sim.sync()
    s0 = sim._s.copy()
    rec = rollout(sim, steps * float(sim.model.opt.timestep))
    ms = sim.muscles
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "arm.npz")
        np.savez(path, L=rec.l_mtc, V=rec.v_mtc, U=rec.excitation, s0=s0, kind_ids=ms.kind_ids, p_flat=ms.p_flat,
                 p_off=ms.p_off, s_off=ms.s_off, dt=float(sim.model.opt.timestep))
        env = dict(os.environ, NUMBA_DISABLE_JIT="1")
        subprocess.run([sys.executable, __file__, "--replay", path], env=env, check=True)


def replay(path: str) -> None:
    import musclesim.muscles.huxley as H
    import musclesim.muscles.huxley_transport as T
    from musclesim.muscles import kernels as K

    c = collections.Counter()
    xi = []

    def wrap(name, fn):
        def counted(*a):
            if name == "exp_near":
                e_ref, y = a[0], a[1]
                c["libm exp (exp_near)" if not (e_ref > 0.0 and abs(y) < 1e-2) else "polynomial (exp_near)"] += 1
            elif name == "_advance_piece":
                q, n, xa, delta, dt, b, jb = a
                c["pieces, general rule"] += 1
                if min(xa, xa + delta) < b < max(xa, xa + delta):
                    c["crossings, general rule"] += 1
            elif name == "_special_cell":
                c["cells, general rule"] += 1
            elif name == "_split_cell":
                c["cells, three-piece path"] += 1
            out = fn(*a)
            if name == "_correct":
                p = a[0]
                xi.append(abs(out[0] / p[K.P_LAM]) / p[K.P_DX])
            return out
        return counted

    for name in ("exp_near", "_advance_piece", "_special_cell", "_split_cell"):
        if hasattr(T, name):
            setattr(T, name, wrap(name, getattr(T, name)))
    H._correct = wrap("_correct", H._correct)
    d = np.load(path)
    L, V, U = d["L"], d["V"], d["U"]
    s = d["s0"].copy()
    out = np.zeros((L.shape[1], K.N_OUT))
    n = L.shape[0] - 1
    for j in range(n):
        K.step_set(d["kind_ids"], d["p_flat"], d["p_off"], s, d["s_off"], L[j + 1], V[j + 1], U[j], False,
                   float(d["dt"]), out)
    per = n * L.shape[1]
    print(f"2-DoF ball arm, first {n} steps x {L.shape[1]} muscles, per muscle-step (both breakpoints):")
    for key in ("cells, three-piece path", "cells, general rule", "pieces, general rule", "crossings, general rule",
                "libm exp (exp_near)", "polynomial (exp_near)"):
        print(f"  {key:28s} {c[key] / per:.3f}")
    x = np.array(xi)
    print("  corrector |xi| / dx: median %.2g, 90th percentile %.2g, 99th %.2g, max %.2g"
          % (np.median(x), np.percentile(x, 90), np.percentile(x, 99), x.max()))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--counts", action="store_true", help="count the breakpoint cells' work on the arm instead")
    ap.add_argument("--steps", type=int, default=800, help="arm steps for --counts (0.25 ms each)")
    ap.add_argument("--replay", metavar="NPZ", help=argparse.SUPPRESS)  # the child process of --counts
    args = ap.parse_args()
    if args.replay:
        replay(args.replay)
    elif args.counts:
        counts(args.steps)
    else:
        accuracy()


if __name__ == "__main__":
    main()
