"""Cost of the MuJoCo coupling: microseconds per physics step and real-time factors.

    python bench/bench_coupling.py [--rounds 400] [--block 0.0125] [--no-rtf] [--no-save] [--name NAME]

1. The 2-DoF ball arm (six muscles) with each muscle kind, against the same arm driven by MuJoCo's
   built-in <muscle> actuators (same integrator RK4, same time step, same process). The musclesim
   arms add the thesis's passive joint torque (eq. 2.45), which the built-in arm has no way to
   express; the rows "no passive joint torque" leave it out of the engine-plugin arm
   (``omit_joint_passive``), like for like with the built-in arm (not a model for results).
2. Real-time factor (simulated s per wall-clock s) of every arm with every kind at the model's
   time step.

Timing is interleaved so that the load of a shared machine falls on every kind alike: each round
runs one short block (``--block`` simulated seconds of ``mj_step(nstep=N)``) of every kind in
turn (the order rotates from round to round). Round r starts every kind from its checkpoint
r mod 8, the state at t = 0.125 (r mod 8) s of a run from the start pose at constant excitation
0.5, so the blocks sample the first second of that run and every kind does the same work in every
round. A kind's ratio is
taken per round against the built-in block of the same round; the table gives the median over
rounds, the spread (25-75 % of the per-round ratios), the ratio of each kind's 10 % fastest blocks
and of the fastest blocks. Blocks are short (50 steps, about 0.5 ms of wall time) so that most of
them run without being preempted on a loaded machine: with blocks of 400 steps the per-round ratio
of Huxley ranged over 1.04-1.98 (25-75 %) at load 8.5 on 2 cores, with 50-step blocks over a few
per cent.

The built-in arm runs with no control callback installed (musclesim's callback is put back after
each of its blocks); the row "callback installed" is the built-in arm paying musclesim's registry
lookup for an unbound ``MjData``. Results go to ``bench/results/bench_coupling.json``
(``bench/_record.py``), whose tables ``docs/coupling.md`` quotes.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import mujoco
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _record import markdown_table, save  # noqa: E402

from musclesim import resources  # noqa: E402
from musclesim.sim import Simulation  # noqa: E402
from musclesim.sim.plugin_model import load_plugin_model  # noqa: E402

KINDS = ("huxley", "hill_expanded", "hill_simple")
ARMS = ("arm_1dof_ball", "arm_2dof_ball", "arm_2dof_reach")
LABEL = {"builtin": "MuJoCo `<muscle>`", "builtin_cb": "MuJoCo `<muscle>`, musclesim callback installed",
         "huxley": "Huxley (600 bins)", "hill_expanded": "Hill_expanded", "hill_simple": "Hill_simple",
         "plugin:huxley": "Huxley (600 bins), engine plugin", "plugin:hill_expanded": "Hill_expanded, engine plugin",
         "plugin:hill_simple": "Hill_simple, engine plugin",
         **{f"plugin_np:{k}": f"{n}, engine plugin, no passive joint torque" for k, n in (
             ("huxley", "Huxley (600 bins)"), ("hill_expanded", "Hill_expanded"), ("hill_simple", "Hill_simple"))}}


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


class Runner:
    """One thing to time: a model and data that restart from one of a few checkpoints before each
    block (checkpoint k: the state after k * ``spacing`` simulated seconds at the excitation set)."""

    def __init__(self, model, data, *, sim: Simulation | None = None, detach: bool = False,
                 checkpoints: int = 8, spacing: float = 0.125):
        self.model, self.data, self.sim, self.detach = model, data, sim, detach
        self.spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        self.ckpts = []
        n = int(round(spacing / model.opt.timestep))
        for _ in range(checkpoints):
            self.ckpts.append(sim.get_state() if sim is not None else self._get())
            mujoco.mj_step(model, data, nstep=n)
            mujoco.mj_forward(model, data)
            if sim is not None:
                sim.check()

    def _get(self) -> np.ndarray:
        buf = np.empty(mujoco.mj_stateSize(self.model, self.spec))
        mujoco.mj_getState(self.model, self.data, buf, self.spec)
        return buf

    def restart(self, k: int) -> None:
        ck = self.ckpts[k % len(self.ckpts)]
        if self.sim is not None:
            self.sim.set_state(ck)
        else:
            mujoco.mj_setState(self.model, self.data, ck, self.spec)
            mujoco.mj_forward(self.model, self.data)

    def block(self, n: int, k: int = 0) -> float:
        """Wall seconds of ``n`` steps from checkpoint ``k``."""
        self.restart(k)
        cb = mujoco.get_mjcb_control() if self.detach else None
        if self.detach:
            mujoco.set_mjcb_control(None)
        try:
            t = time.perf_counter()
            mujoco.mj_step(self.model, self.data, nstep=n)
            wall = time.perf_counter() - t
        finally:
            if self.detach:
                mujoco.set_mjcb_control(cb)
        if self.sim is not None:
            self.sim.check()
        return wall


def interleaved(runners: dict[str, Runner], n: int, rounds: int) -> dict[str, np.ndarray]:
    """Wall seconds per step of each runner, one block per round each, in rotating order."""
    names = list(runners)
    for r in runners.values():  # warm-up (caches, branch predictors, page faults)
        for k in range(len(r.ckpts)):
            r.block(n, k)
    out = {k: np.empty(rounds) for k in names}
    for i in range(rounds):
        order = names[i % len(names):] + names[:i % len(names)]
        for k in order:
            out[k][i] = runners[k].block(n, i) / n
    return out


def ratio_stats(t: np.ndarray, base: np.ndarray) -> dict:
    r = t / base
    q25, q50, q75 = np.percentile(r, [25, 50, 75])
    return {"us_per_step_median": float(np.median(t) * 1e6), "us_per_step_min": float(t.min() * 1e6),
            "ratio_median": float(q50), "ratio_q25": float(q25), "ratio_q75": float(q75),
            "ratio_min_blocks": float(t.min() / base.min()),
            "ratio_p10_blocks": float(np.percentile(t, 10) / np.percentile(base, 10)), "ratio_lowest": float(r.min()),
            "ratio_highest": float(r.max())}


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=400, help="interleaved rounds (one block of every kind each)")
    ap.add_argument("--block", type=float, default=0.0125, help="simulated seconds per block")
    ap.add_argument("--excitation", type=float, default=0.5)
    ap.add_argument("--no-rtf", action="store_true", help="skip the real-time-factor table")
    ap.add_argument("--no-save", action="store_true", help="print only; do not write bench/results")
    ap.add_argument("--name", default="bench_coupling", help="results file bench/results/NAME.json")
    args = ap.parse_args(argv)
    load_before = list(os.getloadavg())

    bm = builtin_arm()
    bd = mujoco.MjData(bm)
    bd.ctrl[:6] = args.excitation
    mujoco.mj_forward(bm, bd)
    n = int(round(args.block / bm.opt.timestep))
    load_s: dict[str, float] = {}
    runners: dict[str, Runner] = {}
    sims = []
    for kind in KINDS:
        t = time.perf_counter()
        sim = Simulation.load("arm_2dof_ball", kind=kind)
        load_s[kind] = time.perf_counter() - t
        sim.set_excitation(args.excitation)
        sim.sync()
        sims.append(sim)
        runners[kind] = Runner(sim.model, sim.data, sim=sim)
    for kind in KINDS:  # the engine-plugin form (musclesim.sim.plugin_model): the same arm, no callback
        pm = load_plugin_model("arm_2dof_ball", kind=kind)
        pd = mujoco.MjData(pm)
        pd.ctrl[[pm.actuator(b.actuator).id for b in sims[0].muscles.muscles]] = args.excitation
        mujoco.mj_forward(pm, pd)
        runners[f"plugin:{kind}"] = Runner(pm, pd, detach=True)
    for kind in KINDS:  # like for like with the built-in arm, which has no passive joint torque (eq. 2.45)
        pm = load_plugin_model("arm_2dof_ball", kind=kind, omit_joint_passive=True)
        pd = mujoco.MjData(pm)
        pd.ctrl[[pm.actuator(b.actuator).id for b in sims[0].muscles.muscles]] = args.excitation
        mujoco.mj_forward(pm, pd)
        runners[f"plugin_np:{kind}"] = Runner(pm, pd, detach=True)
    runners = {"builtin": Runner(bm, bd, detach=True), **runners,
               "builtin_cb": Runner(bm, bd, detach=False)}
    times = interleaved(runners, n, args.rounds)
    base = times["builtin"]
    res: dict = {"integrator": "RK4", "dt": bm.opt.timestep, "steps_per_block": n, "rounds": args.rounds,
                 "excitation": args.excitation, "first_load_s": load_s, "arm_2dof_ball": {}}
    print(f"2-DoF ball arm, RK4, dt = {bm.opt.timestep * 1e3:g} ms, {args.rounds} interleaved rounds x {n} steps"
          f" (load {load_before[0]:.2f})")
    print(f"  {'':48s} {'us/step':>8s} {'ratio':>6s} {'25-75 %':>12s} {'10% fast':>8s} {'fastest':>8s}")
    rows = []
    for k in runners:
        st = ratio_stats(times[k], base)
        res["arm_2dof_ball"][k] = st
        print(f"  {LABEL[k]:48s} {st['us_per_step_median']:8.2f} {st['ratio_median']:6.3f} "
              f"{st['ratio_q25']:5.3f}-{st['ratio_q75']:5.3f} {st['ratio_p10_blocks']:8.3f} {st['ratio_min_blocks']:8.3f}")
        rows.append((LABEL[k], f"{st['us_per_step_median']:.2f}", f"{st['ratio_median']:.3f}",
                     f"{st['ratio_q25']:.3f}-{st['ratio_q75']:.3f}", f"{st['ratio_p10_blocks']:.3f}",
                     f"{st['ratio_min_blocks']:.3f}"))
    tables = {"coupling": markdown_table(
        ("2-DoF ball arm, 6 muscles, RK4 0.25 ms", "µs/step (median)", "× built-in (median)",
         "× built-in, 25-75 % of rounds", "× built-in, 10 % fastest blocks", "× built-in, fastest blocks"),
        rows)
        + f"\n\n{args.rounds} interleaved rounds of {n} steps; first `Simulation.load` of the process "
        f"{load_s[KINDS[0]]:.1f} s (includes the callback's compilation or cache load)."}
    for s in sims:
        s.close()

    if not args.no_rtf:
        runners = {}
        sims = []
        for arm in ARMS:
            for kind in KINDS:
                sim = Simulation.load(arm, kind=kind)
                sim.set_excitation(args.excitation)
                sim.sync()
                sims.append(sim)
                runners[f"{arm}/{kind}"] = Runner(sim.model, sim.data, sim=sim)
        rt = interleaved(runners, n, max(args.rounds // 4, 5))
        res["rtf"] = {}
        rows = []
        print("\nreal-time factor (simulated s per wall s) at each model's time step, RK4")
        for arm in ARMS:
            res["rtf"][arm] = {}
            cells = []
            for kind in KINDS:
                r = runners[f"{arm}/{kind}"]
                us = float(np.median(rt[f"{arm}/{kind}"]) * 1e6)
                rtf = r.model.opt.timestep / (us * 1e-6)
                res["rtf"][arm][kind] = {"us_per_step": us, "rtf": rtf}
                cells.append(f"{rtf:.1f}")
                print(f"  {arm:15s} {kind:14s} {us:8.2f} us/step   RTF {rtf:7.1f}")
            rows.append((f"`{arm}`", *cells))
        tables["rtf"] = markdown_table(("model (dt 0.25 ms, RK4)", *(f"RTF {k}" for k in KINDS)), rows)
        for s in sims:
            s.close()
    res["loadavg_before"] = load_before
    res["loadavg_after"] = list(os.getloadavg())
    if not args.no_save:
        path = save(args.name, res, tables=tables)
        print(f"\nwrote {path}")
    return res


if __name__ == "__main__":
    main()
