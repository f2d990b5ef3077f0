"""Cost of the MuJoCo coupling: microseconds per physics step and real-time factors.

    python bench/bench_coupling.py [--seconds 2.0] [--json out.json]

1. The 2-DoF ball arm (six muscles) with each muscle kind, against the same arm driven by MuJoCo's
   built-in <muscle> actuators (same integrator, same time step, same process).
2. Real-time factor (simulated s per wall-clock s) of every arm with every kind at the model's
   time step.
Each number is the best of 5 repeats of ``mj_step(nstep=N)`` after a warm-up.
"""

from __future__ import annotations

import argparse
import json
import platform
import time

import mujoco
import numpy as np

from musclesim import resources
from musclesim.sim import Simulation

KINDS = ("huxley", "hill_expanded", "hill_simple")
ARMS = ("arm_1dof_ball", "arm_2dof_ball", "arm_2dof_reach")


def _time_steps(model, data, n: int, repeats: int = 5) -> float:
    mujoco.mj_step(model, data, nstep=max(n // 10, 10))
    best = np.inf
    for _ in range(repeats):
        t = time.perf_counter()
        mujoco.mj_step(model, data, nstep=n)
        best = min(best, time.perf_counter() - t)
    return best / n * 1e6


def builtin_arm() -> mujoco.MjModel:
    """arm_2dof_ball with each muscle <motor> replaced by a MuJoCo <muscle> (same tendon, F_max)."""
    xml = resources.model_path("arm_2dof_ball").read_text()
    fmax = {"m1": 2000, "m2": 2000, "m3": 900, "m4": 900, "m5": 600, "m6": 600}
    for line in [ln for ln in xml.splitlines() if '<motor name="m' in ln]:
        name = line.split('name="')[1].split('"')[0]
        tendon = line.split('tendon="')[1].split('"')[0]
        xml = xml.replace(line.strip(), f'<muscle name="{name}" tendon="{tendon}" force="{fmax[name[:2]]}" '
                                        f'lengthrange="-0.2 0.2"/>')
    return mujoco.MjModel.from_xml_string(xml)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=1.0, help="simulated seconds per repeat")
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    res: dict = {"machine": f"{platform.processor() or platform.machine()}, {platform.python_version()}, "
                            f"mujoco {mujoco.__version__}", "integrator": "RK4"}

    bm = builtin_arm()
    bd = mujoco.MjData(bm)
    bd.ctrl[:6] = 0.5
    n = int(round(args.seconds / bm.opt.timestep))
    res["dt"] = bm.opt.timestep
    base = _time_steps(bm, bd, n)
    res["builtin_us_per_step"] = base
    print(f"2-DoF ball arm, RK4, dt = {bm.opt.timestep * 1e3:g} ms, best of 5 x {n} steps")
    print(f"  MuJoCo <muscle> x6            {base:8.2f} us/step   1.00x")
    res["arm_2dof_ball"] = {}
    for kind in KINDS:
        sim = Simulation.load("arm_2dof_ball", kind=kind)
        sim.set_excitation(0.5)
        us = _time_steps(sim.model, sim.data, n)
        sim.close()
        res["arm_2dof_ball"][kind] = {"us_per_step": us, "ratio": us / base}
        print(f"  musclesim {kind:14s} x6  {us:8.2f} us/step   {us / base:.2f}x")
    # baseline again with the musclesim callback installed (an unbound MjData costs a table scan)
    keep = Simulation.load("arm_1dof_ball")
    base2 = _time_steps(bm, bd, n)
    keep.close()
    res["builtin_us_per_step_with_callback_installed"] = base2
    print(f"  MuJoCo <muscle> x6, musclesim callback installed: {base2:.2f} us/step")

    print("\nreal-time factor (simulated s per wall s) at each model's time step, RK4")
    res["rtf"] = {}
    for arm in ARMS:
        res["rtf"][arm] = {}
        for kind in KINDS:
            sim = Simulation.load(arm, kind=kind)
            sim.set_excitation(0.5)
            us = _time_steps(sim.model, sim.data, n)
            rtf = sim.model.opt.timestep / (us * 1e-6)
            sim.close()
            res["rtf"][arm][kind] = {"us_per_step": us, "rtf": rtf}
            print(f"  {arm:15s} {kind:14s} {us:8.2f} us/step   RTF {rtf:7.1f}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(res, fh, indent=2)


if __name__ == "__main__":
    main()
