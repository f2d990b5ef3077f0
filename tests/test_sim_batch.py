"""Many simulations per process (musclesim.sim.batch): threaded runs equal serial runs bit for bit,
the registry stays consistent under concurrent registration, errors surface in item order."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from musclesim.muscles import KINDS
from musclesim.sim import Event, MuscleError, SimBatch, Simulation, ThreadPool, batch, parallel_map, rollout
from musclesim.sim import native as N

# different models, every muscle kind (kind-agnostic: whatever KINDS holds), different excitations;
# coarse Huxley grids keep the test short (the dispatcher and the threads are what is tested)
_OVR = {"huxley": {"*": {"n_bins": 120}}, "huxley_thesis": {"*": {"n_bins": 300}}}
_MODELS = ("arm_1dof_ball", "arm_2dof_ball")
_KICK = {"arm_1dof_ball": "shoulder", "arm_2dof_ball": "elbow"}


def _cases():
    out = []
    for i, kind in enumerate(KINDS):
        for j, model in enumerate(_MODELS):
            e = 0.05 + 0.1 * i + 0.03 * j
            out.append((model, kind, e, 0.04 + 0.01 * (i + j)))
    return out


def _make(case):
    model, kind, e, t_kick = case
    return Simulation.load(model, kind=kind, overrides=_OVR.get(kind), activation=0.02)


def _run_one(sim, case):
    model, kind, e, t_kick = case
    sched = lambda t: np.clip(e * (1.0 + 0.5 * np.sin(40.0 * t)), 0, 1)  # noqa: E731 -- time-varying
    rec = rollout(sim, 0.12, excitation=sched, events=[Event(t_kick, dqvel={_KICK[model]: 0.3})])
    sim.set_excitation(min(1.0, 2 * e))
    sim.step(37)
    sim.sync()
    return rec, sim.outputs(), sim.data.qpos.copy(), sim.data.qvel.copy()


def _same(a, b):
    rec_a, out_a, q_a, v_a = a
    rec_b, out_b, q_b, v_b = b
    for f in ("t", "qpos", "qvel", "l_mtc", "v_mtc", "force", "f_ce", "l_ce", "activation", "stiffness"):
        assert np.array_equal(getattr(rec_a, f), getattr(rec_b, f)), f
    assert np.array_equal(out_a, out_b) and np.array_equal(q_a, q_b) and np.array_equal(v_a, v_b)


def test_threaded_runs_equal_serial_runs_bit_for_bit():
    cases = _cases()
    serial = []
    for c in cases:
        with _make(c) as sim:
            serial.append(_run_one(sim, c))
    # made and run on the threads (concurrent registration, concurrent stepping), twice as many
    # threads as simulations would need on two cores, so the threads really interleave
    def job(c):
        with _make(c) as sim:
            return _run_one(sim, c)

    threaded = parallel_map(job, cases * 2, threads=4)
    for k, res in enumerate(threaded):
        _same(res, serial[k % len(cases)])
    # the batch object: lock-step rollouts and steps of live simulations
    sims = [_make(c) for c in cases]
    with SimBatch(sims, threads=3) as b:
        recs = b.rollout(0.12, excitation=[(lambda t, e=c[2]: np.clip(e * (1.0 + 0.5 * np.sin(40.0 * t)), 0, 1))
                                           for c in cases],
                         events=[[Event(c[3], dqvel={_KICK[c[0]]: 0.3})] for c in cases])
        b.set_excitation([min(1.0, 2 * c[2]) for c in cases])
        b.step(37)
        b.sync()
        for k, sim in enumerate(sims):
            _same((recs[k], sim.outputs(), sim.data.qpos.copy(), sim.data.qvel.copy()), serial[k])
    assert all(s._slot == -1 for s in sims)  # closed with the batch


def test_each_simulation_advances_once_per_step_under_threads():
    sims = [Simulation.load("arm_1dof_ball", kind="hill_simple") for _ in range(8)]
    with SimBatch(sims, threads=4) as b:
        for _ in range(5):
            b.step(100)
        b.sync()  # completes the last step's advance (native.py: the once-per-step rule)
        assert [s.advances for s in sims] == [500] * 8
        assert len({s._slot for s in sims}) == 8


def test_concurrent_registration_keeps_the_registry_consistent():
    n_threads, per = 4, 25
    before = int(np.count_nonzero(N.REG[:, N.W_DATA]))
    start = threading.Barrier(n_threads)
    seen: list[list[int]] = [[] for _ in range(n_threads)]

    def churn(k):
        start.wait()
        model_sims = []
        for i in range(per):
            s = Simulation.load("arm_1dof_ball", kind="hill_simple")
            seen[k].append(s._slot)
            model_sims.append(s)
            if i % 3 == 2:
                model_sims.pop(0).close()
        live = [s._slot for s in model_sims]
        assert len(set(live)) == len(live)
        for s in model_sims:
            assert N.REG[s._slot, N.W_DATA] == s.data._address
            s.close()

    parallel_map(churn, range(n_threads), threads=n_threads)
    assert int(np.count_nonzero(N.REG[:, N.W_DATA])) == before


def test_errors_are_raised_in_item_order_after_every_item_ran():
    ran = []

    def fn(i):
        ran.append(i)
        if i in (3, 5):
            raise ValueError(f"item {i}")
        return i * i

    with ThreadPool(3) as pool:
        with pytest.raises(ValueError, match="item 3") as err:
            pool.map(fn, range(8))
        assert sorted(ran) == list(range(8))
        assert any("item 3 of 8" in n for n in err.value.__notes__)
        assert pool.map(fn, [0, 1, 2]) == [0, 1, 4]


def test_batch_step_raises_the_failing_simulations_muscle_error():
    good = Simulation.load("arm_1dof_ball", kind="hill_simple")
    bad = Simulation.load("arm_1dof_ball", kind="hill_simple")
    with SimBatch([good, bad], threads=2) as b:
        bad._s[:] = np.nan  # a corrupted muscle state: the next advance is non-finite
        with pytest.raises(MuscleError):
            b.step(10)
        assert good.data.time == pytest.approx(10 * good.model.opt.timestep)  # stepped all the same


def test_bad_arguments():
    with pytest.raises(ValueError, match="threads"):
        ThreadPool(0)
    s = Simulation.load("arm_1dof_ball", kind="hill_simple")
    with pytest.raises(ValueError, match="twice"):
        SimBatch([s, s])
    with SimBatch([s], threads=1) as b:
        with pytest.raises(ValueError, match="one entry per simulation"):
            b.set_excitation([0.1, 0.2])
    assert batch.default_threads() >= 1


def _short_run(e):
    with Simulation.load("arm_1dof_ball", kind="hill_expanded") as sim:
        rec = rollout(sim, 0.05, excitation=e)
        return {"q": rec.qpos[-1].tolist(), "f": rec.force[-1].tolist()}


def test_thread_executor_gives_the_serial_executors_results():
    from musclesim.executor import SerialExecutor, ThreadExecutor

    tasks = {f"e{i}": 0.1 * i for i in range(6)}
    with SerialExecutor() as se, ThreadExecutor(3) as te:
        ref = dict(se.map(_short_run, tasks))
        got = dict(te.map(_short_run, tasks))
        assert got == ref
        with pytest.raises(ValueError):
            dict(te.map(_short_run, {"bad": float("nan")}))  # a non-finite excitation: the task's error
    with pytest.raises(ValueError, match="workers"):
        ThreadExecutor(0)


def test_stepping_releases_the_gil():
    """While one thread runs a long mj_step (4000 steps, the native callback advancing the muscles
    in each), another thread keeps running Python: neither MuJoCo nor the callback holds the GIL.
    Were it held, the main thread would stall for the whole call."""
    import time

    import mujoco

    sim = Simulation.load("arm_2dof_ball", kind="huxley")  # 600 bins
    sim.set_excitation(0.2)
    worker = threading.Thread(target=lambda: mujoco.mj_step(sim.model, sim.data, nstep=4000))
    t0 = time.perf_counter()
    worker.start()
    last, gap = t0, 0.0
    while worker.is_alive():
        now = time.perf_counter()
        gap = max(gap, now - last)
        last = now
    total = time.perf_counter() - t0
    worker.join()
    sim.sync()
    assert sim.advances == 4000
    assert gap < 0.5 * total, (gap, total)
    sim.close()
