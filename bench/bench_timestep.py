"""Time-step convergence of the MuJoCo coupling: the 2-DoF ball arm (six muscles, RK4) held at a
constant excitation, kicked at the shoulder, simulated with several steps and compared with a fine
reference (dt / 8 of the model's step).

    python bench/bench_timestep.py [--seconds 2.0] [--excitation 0.2] [--json out.json]

Prints, per muscle kind and step: the largest joint-angle difference from the reference (rad,
shoulder and elbow, sampled every 1 ms), the largest MTC-force difference (N), and the wall time
per simulated second. The model's step (0.25 ms, docs/coupling.md) is chosen from these numbers.
"""

from __future__ import annotations

import argparse
import json
import platform
import time

import mujoco
import numpy as np

from musclesim.sim import Event, Simulation, rollout

KINDS = ("huxley", "hill_expanded", "hill_simple")
STEPS = (1.25e-4, 2.5e-4, 5e-4, 1e-3)
REF = 3.125e-5


def run(kind: str, dt: float, seconds: float, excitation: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    sim = Simulation.load("arm_2dof_ball", kind=kind, activation=excitation)
    try:
        sim.model.opt.timestep = dt
        t0 = time.perf_counter()
        rec = rollout(sim, seconds, excitation=excitation,
                      events=[Event(0.25, dqvel={"shoulder": 0.005 * np.pi})])
        wall = time.perf_counter() - t0
        q = np.stack([rec.joint("shoulder")[0], rec.joint("elbow")[0]], axis=1)
        return rec.t.copy(), q, rec.force.copy(), wall
    finally:
        sim.close()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=2.0)
    ap.add_argument("--excitation", type=float, default=0.2)
    ap.add_argument("--json", default=None)
    a = ap.parse_args()
    out: dict = {"machine": f"{platform.processor() or platform.machine()}, {platform.python_version()}, "
                            f"mujoco {mujoco.__version__}", "reference_dt": REF, "seconds": a.seconds,
                 "excitation": a.excitation, "kinds": {}}
    grid = np.round(np.arange(0.0, a.seconds + 1e-9, 1e-3), 9)
    for kind in KINDS:
        t_ref, q_ref, f_ref, _ = run(kind, REF, a.seconds, a.excitation)
        idx_ref = np.searchsorted(np.round(t_ref, 9), grid)
        print(f"{kind}: reference dt = {REF * 1e6:g} us, motion range {np.ptp(q_ref, axis=0).max():.3g} rad")
        rows = {}
        for dt in STEPS:
            t, q, f, wall = run(kind, dt, a.seconds, a.excitation)
            idx = np.searchsorted(np.round(t, 9), grid)
            dq = float(np.max(np.abs(q[idx] - q_ref[idx_ref])))
            df = float(np.max(np.abs(f[idx] - f_ref[idx_ref])))
            rows[f"{dt:g}"] = {"max_angle_error_rad": dq, "max_force_error_N": df, "wall_s_per_sim_s": wall / a.seconds}
            print(f"  dt {dt * 1e3:6.3f} ms   angle {dq:9.2e} rad   force {df:9.2e} N   "
                  f"{wall / a.seconds:6.3f} s wall per simulated s")
        out["kinds"][kind] = rows
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(out, fh, indent=1)


if __name__ == "__main__":
    main()
