"""Where the time of a coupled physics step goes (2-DoF ball arm, six muscles, RK4, 0.25 ms).

    python bench/profile_coupling.py [--rounds 200] [--no-save] [--name NAME]

Timed interleaved in rounds of 50-step blocks like ``bench_coupling.py`` (the same checkpoints
over the first second at excitation 0.5), each as microseconds per physics step:

* ``builtin``: the arm with MuJoCo ``<muscle>`` actuators, no callback;
* ``physics``: the musclesim arm (``<motor>`` actuators) with no callback and fixed ``ctrl``:
  MuJoCo's own work without muscles;
* ``builtin + scan``: the built-in arm with musclesim's callback installed (looks up an unbound
  ``MjData``, 4 calls per step);
* ``hold x3``: the dispatcher's three RK4-stage calls of a step that only write held tensions
  (called from compiled code, no MuJoCo);
* ``kernel``: ``kernels.step_set`` alone over the six muscles, replaying the recorded l_MTC, v_MTC
  of the same blocks from the same muscle states (checked bit for bit against the recording);
  the replay hands the kernels raw-address views of the arrays, as the dispatcher does (``_rf``);
* the full coupled step of each kind.

Then the Huxley kernel's cost against its active bins (kernel replay at 150-1200 bins, same
trajectory protocol, the grids interleaved): a straight-line fit to each grid's 10 % fastest blocks
gives the fixed cost per muscle-step and the cost per active bin. Results go to ``bench/results/profile_coupling.json``.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import mujoco
import numpy as np
from numba import carray, njit

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _record import markdown_table, save  # noqa: E402
from bench_coupling import Runner, builtin_arm  # noqa: E402

from musclesim.muscles import huxley_transport as T  # noqa: E402
from musclesim.muscles import kernels as K  # noqa: E402
from musclesim.muscles.jitcache import drop_stale  # noqa: E402
from musclesim.sim import Simulation, native as N, rollout  # noqa: E402

STEPS, CKPTS, SPACING = 50, 8, 0.125
# this file's compiled replays embed the kernels: drop their cache when a kernel source changes
drop_stale(Path(__file__).resolve().parent / "__pycache__", ("profile_coupling",), "profile_coupling.kernels-digest")


@njit(cache=True)
def _rf(a):
    """A view of float64 array ``a`` as the native dispatcher hands the kernels theirs: made from a
    raw address, so it carries no reference count. (Arrays passed in from Python carry one, and
    numba updates it with an atomic instruction at every slice and call boundary: measured, that
    made the replayed Huxley kernel ~1.5x slower than the same kernel inside the callback.)"""
    return N._f(a.ctypes.data, a.size)


@njit(cache=True)
def _ri(a):
    """:func:`_rf` for int64 arrays."""
    return N._i(a.ctypes.data, a.size)


@njit(cache=True)
def _replay(kind_ids, p_flat, p_off, s, s_off, L, V, U, dt, out, force, bins):
    """``L.shape[0] - 1`` steps of the muscle set; force[j] = outputs' force after step j;
    bins[j] = total active Huxley bins after step j."""
    ki, pf, po, sf, so = _ri(kind_ids), _rf(p_flat), _ri(p_off), _rf(s), _ri(s_off)
    o = carray(N._f64p(out.ctypes.data), (out.shape[0], out.shape[1]))
    for j in range(L.shape[0] - 1):
        K.step_set(ki, pf, po, sf, so, L[j + 1], V[j + 1], U[j], False, dt, o)
        nb = 0
        for m in range(kind_ids.shape[0]):
            force[j, m] = out[m, K.OUT_FORCE]
            if kind_ids[m] == K.KIND_HUXLEY:
                nb += int(s[s_off[m] + K.S_HI] - s[s_off[m] + K.S_LO])
        bins[j] = nb


@njit(cache=True)
def _replay_bare(kind_ids, p_flat, p_off, s, s_off, L, V, U, dt, out):
    ki, pf, po, sf, so = _ri(kind_ids), _rf(p_flat), _ri(p_off), _rf(s), _ri(s_off)
    o = carray(N._f64p(out.ctypes.data), (out.shape[0], out.shape[1]))
    for j in range(L.shape[0] - 1):
        K.step_set(ki, pf, po, sf, so, L[j + 1], V[j + 1], U[j], False, dt, o)


@njit(cache=True)
def _holds(m_addr, d_addr, reg_addr, nrows, ts_off, n):
    for _ in range(n):
        N.dispatch(m_addr, d_addr, reg_addr, nrows, ts_off)


@njit(cache=True)
def _phase_transport(p, s, delta, dt, n):
    pr, sr = _rf(p), _rf(s)
    key, tab = T.own_tables(pr, sr)
    for _ in range(n):
        T.transport(pr, sr, key, tab, delta, dt)


@njit(cache=True)
def _phase_cells(p, s, delta, dt, n):
    """The transport's breakpoint cells alone (the cells it would hand to _special_cell)."""
    nb = int(p[K.P_NB])
    dx = p[K.P_DX]
    x0 = s[K.S_X0]
    old = s[K.S_SPLIT:K.S_SPLIT + 8].copy()
    work = s.copy()
    work[K.S_OLD:K.S_OLD + 8] = old  # where the transport puts the splits held at the start
    a0, e0 = T._special_range(x0, dx, 1.0 / dx, delta, 0.0, nb)
    ah, eh = T._special_range(x0, dx, 1.0 / dx, delta, p[K.P_H], nb)
    for j in range(2):
        kb = int(old[4 * j])
        if kb >= 0:
            if j == 0:
                a0 = min(a0, kb)
                e0 = max(e0, kb + 1)
            else:
                ah = min(ah, kb)
                eh = max(eh, kb + 1)
    acc = 0.0
    r = T.cell_rates(p, s, T.own_tables(p, s)[1], delta, dt, e0, ah, eh)
    wr = _rf(work)
    h = p[K.P_H]
    for _ in range(n):
        for i in range(a0, e0):
            acc += T._special_cell(r, wr, i, x0, dx, delta, dt, 0, 0.0)[0]
        for i in range(ah, eh):
            acc += T._special_cell(r, wr, i, x0, dx, delta, dt, 1, h)[0]
    return acc


class Phase:
    """One part of one Huxley muscle's step, repeated from the state of a recorded block."""

    def __init__(self, replay: "KernelReplay", m: int, what: str):
        s0 = replay.blocks[CKPTS // 2][0]
        lo, hi = replay.s_off[m], replay.s_off[m + 1]
        ms = replay.sim.muscles
        self.p = ms.p_flat[ms.p_off[m]:ms.p_off[m + 1]].copy()
        self.s0 = s0[lo:hi].copy()
        self.s = self.s0.copy()
        self.delta = self.s0[K.S_VCE] * replay.dt / self.p[K.P_LAM]
        self.dt = replay.dt
        self.fn = _phase_transport if what == "transport" else _phase_cells
        self.fn(self.p, self.s, self.delta, self.dt, 1)

    def block(self, n: int, k: int) -> float:
        self.s[:] = self.s0
        t = time.perf_counter()
        self.fn(self.p, self.s, self.delta, self.dt, n)
        return time.perf_counter() - t


class KernelReplay:
    """The muscle set of ``sim`` stepped alone along recorded blocks from recorded states."""

    def __init__(self, sim: Simulation, excitation: float):
        sim.set_excitation(excitation)
        sim.sync()
        self.sim = sim
        self.blocks = []
        for _ in range(CKPTS):
            s0 = sim._s.copy()
            rec = rollout(sim, STEPS * sim.model.opt.timestep)
            self.blocks.append((s0, np.ascontiguousarray(rec.l_mtc), np.ascontiguousarray(rec.v_mtc),
                                np.ascontiguousarray(rec.excitation), rec.force[1:].copy()))
            rollout(sim, SPACING - STEPS * sim.model.opt.timestep, record=False)
        ms = sim.muscles
        self.args = (ms.kind_ids, ms.p_flat, ms.p_off)
        self.s_off = ms.s_off
        self.dt = float(sim.model.opt.timestep)
        self.out = np.zeros((len(ms), K.N_OUT))
        self.s = np.empty_like(sim._s)

    def check(self) -> float:
        """Replays every block; returns the mean active Huxley bins per muscle. Raises if a
        replayed force differs from the recording's."""
        bins = []
        for s0, L, V, U, F in self.blocks:
            self.s[:] = s0
            f = np.zeros_like(F)
            b = np.zeros(L.shape[0] - 1, dtype=np.int64)
            _replay(*self.args, self.s, self.s_off, L, V, U, self.dt, self.out, f, b)
            if not np.array_equal(f, F):
                raise AssertionError(f"kernel replay differs from the coupled run by {np.abs(f - F).max():g} N")
            bins.append(b.mean())
        nh = int(np.sum(self.args[0] == K.KIND_HUXLEY))
        return float(np.mean(bins)) / max(nh, 1)

    def block(self, n: int, k: int) -> float:
        s0, L, V, U, _F = self.blocks[k % CKPTS]
        self.s[:] = s0
        t = time.perf_counter()
        _replay_bare(*self.args, self.s, self.s_off, L, V, U, self.dt, self.out)
        return time.perf_counter() - t


class Holds:
    """The dispatcher's same-step calls (RK4 stages 2-4) of ``sim``: 3 per step."""

    def __init__(self, sim: Simulation):
        self.a = (sim.model._address, sim.data._address, N.REG.ctypes.data, N.MAX_SLOTS, N.model_timestep_offset())
        _holds(*self.a, 3)

    def block(self, n: int, k: int) -> float:
        t = time.perf_counter()
        _holds(*self.a, 3 * n)
        return time.perf_counter() - t


def interleaved(items: dict, n: int, rounds: int) -> dict[str, np.ndarray]:
    names = list(items)
    for it in items.values():
        for k in range(CKPTS):
            it.block(n, k)
    out = {k: np.empty(rounds) for k in names}
    for i in range(rounds):
        for k in names[i % len(names):] + names[:i % len(names)]:
            out[k][i] = items[k].block(n, i) / n
    return out


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=200)
    ap.add_argument("--excitation", type=float, default=0.5)
    ap.add_argument("--bins", default="150,300,600,1200", help="Huxley grids of the cost-per-bin fit")
    ap.add_argument("--no-save", action="store_true")
    ap.add_argument("--name", default="profile_coupling", help="results file bench/results/NAME.json")
    args = ap.parse_args(argv)
    load_before = list(os.getloadavg())
    t0 = time.perf_counter()
    first = Simulation.load("arm_2dof_ball", kind="hill_simple")
    first_load = time.perf_counter() - t0
    bm = builtin_arm()
    bd = mujoco.MjData(bm)
    bd.ctrl[:6] = args.excitation
    mujoco.mj_forward(bm, bd)
    items: dict = {"builtin": Runner(bm, bd, detach=True)}
    sims = {k: Simulation.load("arm_2dof_ball", kind=k) for k in ("huxley", "hill_simple")}
    pm = sims["huxley"].model
    pd = mujoco.MjData(pm)
    pd.ctrl[:6] = sims["huxley"]._held
    mujoco.mj_forward(pm, pd)
    items["physics"] = Runner(pm, pd, detach=True)
    items["builtin + scan"] = Runner(bm, bd, detach=False)
    for k, s in sims.items():
        s.set_excitation(args.excitation)
        s.sync()
        items[f"coupled {k}"] = Runner(s.model, s.data, sim=s)
    items["hold x3"] = Holds(sims["huxley"])
    replays = {}
    for k in ("huxley", "hill_simple"):
        replays[k] = KernelReplay(Simulation.load("arm_2dof_ball", kind=k), args.excitation)
        items[f"kernel {k}"] = replays[k]
    bins_600 = replays["huxley"].check()
    replays["hill_simple"].check()
    times = interleaved(items, STEPS, args.rounds)
    us = {k: float(np.median(v) * 1e6) for k, v in times.items()}
    us10 = {k: float(np.percentile(v, 10) * 1e6) for k, v in times.items()}
    base = times["builtin"]
    ratio = {k: float(np.median(v / base)) for k, v in times.items()}
    rows = [(k, f"{us[k]:.2f}", f"{us10[k]:.2f}", f"{ratio[k]:.3f}") for k in items]
    print(f"per physics step, {args.rounds} interleaved rounds x {STEPS} steps (load {load_before[0]:.2f}):"
          " median, 10 % fastest (us), median ratio")
    for r in rows:
        print(f"  {r[0]:24s} {r[1]:>8s} {r[2]:>8s} {r[3]:>6s}x built-in")

    # one Huxley muscle's step, its transport, the transport's breakpoint cells (muscle m1, the state
    # of checkpoint 4, the same small displacement repeated)
    one = KernelReplay(Simulation.load("arm_2dof_ball", kind="huxley", overrides={"*": {"n_bins": 600}}),
                       args.excitation)
    ph = interleaved({"transport": Phase(one, 0, "transport"), "breakpoint cells": Phase(one, 0, "cells")},
                     STEPS, args.rounds)
    step_ns = float(np.percentile(times["kernel huxley"], 10) * 1e9 / 6)
    phase_ns = {k: float(np.percentile(v, 10) * 1e9) for k, v in ph.items()}
    phase_rows = [("whole step (the replay above, per muscle)", f"{step_ns:.0f}", "1.00")]
    phase_rows += [(k, f"{v:.0f}", f"{v / step_ns:.2f}") for k, v in phase_ns.items()]
    print("\none Huxley muscle-step (ns, 10 % fastest):", {r[0]: r[1] for r in phase_rows})
    one.sim.close()

    # cost against active bins: every grid in the same interleaved rounds
    grids = [int(b) for b in args.bins.split(",")]
    fits = {}
    for nb in grids:
        fits[nb] = KernelReplay(Simulation.load("arm_2dof_ball", kind="huxley", overrides={"*": {"n_bins": nb}}),
                                args.excitation)
    active = {nb: r.check() for nb, r in fits.items()}
    tb = interleaved(fits, STEPS, args.rounds)
    fit_rows, pts = [], []
    for nb in grids:
        med = float(np.median(tb[nb]) * 1e6 / 6)
        p10 = float(np.percentile(tb[nb], 10) * 1e6 / 6)
        pts.append((active[nb], med, p10))
        fit_rows.append((nb, f"{active[nb]:.1f}", f"{med:.3f}", f"{p10:.3f}"))
        fits[nb].sim.close()
    a = np.array(pts)
    slope, icpt = np.polyfit(a[:, 0], a[:, 2], 1)
    print(f"\nHuxley kernel (10 % fastest): {icpt:.3f} us fixed per muscle-step + {slope * 1e3:.2f} ns per active bin "
          f"({bins_600:.0f} active bins at 600)")
    res = {"huxley_phases_ns_p10": {"step": step_ns, **phase_ns}, "us_per_step_median": us, "us_per_step_p10": us10, "ratio_median": ratio,
           "huxley_active_bins_600": bins_600,
           "bins_fit": {"points": pts, "fixed_us": float(icpt), "ns_per_bin": float(slope * 1e3)},
           "first_load_s": first_load, "loadavg_before": load_before, "loadavg_after": list(os.getloadavg())}
    tables = {
        "components": markdown_table(("component (2-DoF ball arm, RK4 0.25 ms)", "µs/step (median)",
                                      "µs/step (10 % fastest)", "× built-in (median per round)"), rows),
        "phases": markdown_table(("one Huxley muscle-step (m1, 600 bins)", "ns (10 % fastest)", "share of the step"),
                                 phase_rows),
        "bins": markdown_table(("Huxley bins", "active bins per muscle (mean)", "kernel µs per muscle-step (median)",
                                "(10 % fastest)"), fit_rows)
        + f"\n\nFit to the 10 % fastest: {icpt:.3f} µs per muscle-step + {slope * 1e3:.2f} ns per active bin.",
    }
    for s in [first, *sims.values(), *(r.sim for r in replays.values())]:
        s.close()
    if not args.no_save:
        print("wrote", save(args.name, res, tables=tables))
    return res


if __name__ == "__main__":
    main()
