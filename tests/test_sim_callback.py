"""The process-wide control callback: once per step, held forces, isolation, detach, errors,
checkpoints."""

from __future__ import annotations

import math
import os

import mujoco
import numpy as np
import pytest

from musclesim.sim import MuscleError, MuscleSet, Simulation, callback, load_model, native, read_spec, spec_path

INTEGRATORS = ["Euler", "implicitfast", "RK4"]
STAGES = {"Euler": 1, "implicitfast": 1, "RK4": 4}


def _sim(model="arm_2dof_ball", kind="hill_expanded", integrator="RK4", **kw):
    sim = Simulation.load(model, kind=kind, **kw)
    sim.model.opt.integrator = getattr(mujoco.mjtIntegrator, f"mjINT_{integrator.upper()}")
    return sim


@pytest.mark.parametrize("integrator", INTEGRATORS)
def test_advances_once_per_step_and_never_on_forward(integrator):
    sim = _sim(integrator=integrator, kind="huxley")
    sim.set_excitation(0.5)
    calls0 = sim.callback_calls
    sim.step(50)
    # one call per stage per step; the 50th step's advance waits for the next evaluation
    assert sim.callback_calls - calls0 == 50 * STAGES[integrator]
    assert sim.advances == 49
    for _ in range(10):
        mujoco.mj_forward(sim.model, sim.data)
    assert sim.advances == 50
    out = sim.outputs()
    mujoco.mj_forward(sim.model, sim.data)
    assert np.array_equal(out, sim.outputs())
    mujoco.mj_step1(sim.model, sim.data)
    mujoco.mj_step2(sim.model, sim.data)
    mujoco.mj_forward(sim.model, sim.data)
    assert sim.advances == 51
    sim.close()


def test_forces_are_held_across_rk4_stages():
    sim = _sim(integrator="RK4", kind="huxley")
    sim.set_excitation(0.7)
    native_cb = mujoco.get_mjcb_control()
    log = []

    def spy(m, d):
        native_cb(m._address, d._address)
        log.append((int(d.timer.number[0]), d.ctrl[:6].copy()))

    mujoco.set_mjcb_control(spy)
    try:
        mujoco.mj_step(sim.model, sim.data, nstep=20)
    finally:
        mujoco.set_mjcb_control(native_cb)
    assert len(log) == 80
    for k in range(20):
        stage_ctrl = [c for n, c in log if n == k]
        assert len(stage_ctrl) == 4
        assert all(np.array_equal(stage_ctrl[0], c) for c in stage_ctrl[1:])
    assert not np.array_equal(log[0][1], log[-1][1])  # activation rises: the forces do change per step
    sim.close()


def test_reset_restores_initial_state_without_advancing():
    sim = _sim(kind="huxley")
    out0 = sim.outputs()
    sim.set_excitation(1.0)
    sim.step(100)
    sim.sync()
    n = sim.advances
    assert not np.allclose(sim.outputs(), out0)
    mujoco.mj_resetData(sim.model, sim.data)   # a raw MuJoCo reset is detected ...
    mujoco.mj_forward(sim.model, sim.data)
    assert sim.advances == n                   # ... and does not advance the muscles
    assert np.array_equal(sim.outputs(), out0)
    sim.step(10)
    sim.reset()
    assert np.array_equal(sim.outputs(), out0)
    sim.close()


def test_compile_time_lengthrange_and_rendering_do_not_advance():
    sim = _sim(kind="hill_simple")
    ref = _sim(kind="hill_simple")
    for s in (sim, ref):
        s.set_excitation(0.3)
        s.step(20)
    n = sim.advances
    # MuJoCo's own muscles compute lengthrange at compile time by simulating with mj_step
    xml = """<mujoco><worldbody><body><joint name="j" type="hinge" range="-1 1"/>
      <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02" mass="1"/></body></worldbody>
      <tendon><fixed name="t"><joint joint="j" coef="0.03"/></fixed></tendon>
      <actuator><muscle name="builtin" tendon="t"/></actuator></mujoco>"""
    mujoco.MjModel.from_xml_string(xml)
    assert sim.advances == n
    try:
        os.environ.setdefault("MUJOCO_GL", "egl")
        with mujoco.Renderer(sim.model, 32, 32) as r:
            r.update_scene(sim.data, camera="side")
            img = r.render()
        assert img.std() > 0
    except Exception as exc:  # no GL context on this machine
        if "gl" not in str(exc).lower() and "context" not in str(exc).lower() and "display" not in str(exc).lower():
            raise
    assert sim.advances == n
    sim.step(20)
    ref.step(20)
    assert np.array_equal(sim.data.qpos, ref.data.qpos)
    sim.close()
    ref.close()


def _run(sim, n=300):
    sim.set_excitation(np.linspace(0.2, 0.7, sim.n_muscles))
    traj = []
    for _ in range(n // 10):
        sim.step(10)
        traj.append(sim.data.qpos.copy())
    return np.array(traj)


def test_simulations_do_not_interfere():
    alone = _sim("arm_1dof_ball", kind="huxley")
    ref = _run(alone)
    alone.close()
    a = _sim("arm_1dof_ball", kind="huxley")
    b = _sim("arm_2dof_ball", kind="hill_expanded")
    c = _sim("arm_1dof_ball", kind="huxley")
    a.set_excitation(np.linspace(0.2, 0.7, 2))
    c.set_excitation(np.linspace(0.2, 0.7, 2))
    b.set_excitation(0.9)
    ta, tc = [], []
    for _ in range(30):
        a.step(10)
        b.step(7)
        c.step(10)
        ta.append(a.data.qpos.copy())
        tc.append(c.data.qpos.copy())
    assert np.array_equal(np.array(ta), ref)
    assert np.array_equal(np.array(tc), ref)
    for s in (a, b, c):
        s.close()


def test_detach_restores_previous_callback_and_chains():
    _release_earlier_simulations()
    assert mujoco.get_mjcb_control() is None
    seen = []

    def mine(m, d):
        seen.append(d)

    # compile first: MuJoCo's Python bindings fail a compile while a Python control callback is set
    model, path = load_model("arm_1dof_ball")
    muscles = MuscleSet(model, read_spec(spec_path(path)), kind="hill_simple")
    mujoco.set_mjcb_control(mine)
    try:
        sim = Simulation(muscles)
        assert callback.mode() == "python"
        other = mujoco.MjData(sim.model)
        mujoco.mj_step(sim.model, other)       # an unbound MjData still gets the user's callback
        assert seen and seen[-1] is other
        n = len(seen)
        sim.step(5)                              # the bound one gets the muscles instead
        assert len(seen) == n and sim.callback_calls >= 5
        sim.close()
        assert mujoco.get_mjcb_control() is mine
    finally:
        mujoco.set_mjcb_control(None)
    sim = _sim("arm_1dof_ball", kind="hill_simple")
    assert callback.mode() == "native"
    sim.close()
    assert mujoco.get_mjcb_control() is None


@pytest.mark.parametrize("mode", ["native", "python"])
def test_non_finite_muscle_raises_and_leaves_simulation_resettable(mode):
    sim = Simulation.load("arm_2dof_ball", kind="hill_expanded", callback=mode)
    sim.set_excitation(0.4)
    sim.step(10)
    sim.sync()
    i = sim.muscles.index("m4")
    lo = sim.muscles.s_off[i]
    sim._s[lo + 1] = math.nan                   # corrupt m4's CE length
    with pytest.raises(MuscleError) as exc:
        sim.step(3)
    assert exc.value.muscle == "m4"
    assert "m4" in str(exc.value) and f"t = {11 * sim.model.opt.timestep:.6g} s" in str(exc.value)  # the advance to step 11 failed
    assert exc.value.time == pytest.approx(11 * sim.model.opt.timestep)
    assert np.all(np.isfinite(sim.data.qpos))
    sim.reset()
    sim.step(100)
    sim.sync()
    assert np.all(np.isfinite(sim.outputs()))
    sim.close()


def test_checkpoint_and_copy_reproduce_bit_identically():
    sim = _sim(kind="huxley")
    sim.set_excitation(0.6)
    sim.step(100)
    sim.sync()
    state = sim.get_state()
    twin = sim.copy()
    sim.data.qvel[1] += 0.1
    twin.data.qvel[1] += 0.1
    first = _run(sim, 200)
    second = _run(twin, 200)
    sim.set_state(state)
    sim.data.qvel[1] += 0.1
    third = _run(sim, 200)
    assert np.array_equal(first, second)
    assert np.array_equal(first, third)
    sim.close()
    twin.close()


def _release_earlier_simulations():
    """Simulations that earlier tests (other files) left for the garbage collector keep the
    process-wide callback installed; collect them so these tests start from a clean process."""
    import gc
    gc.collect()
    for obj in gc.get_objects():  # still referenced (e.g. by pytest's saved tracebacks): close them
        try:
            is_sim = isinstance(obj, Simulation)
        except ReferenceError:  # a weak proxy whose referent is gone (dm_control leaves some)
            continue
        if is_sim:
            obj.close()
    gc.collect()


def test_registry_slots_are_released():
    _release_earlier_simulations()
    before = int(np.count_nonzero(native.REG[:, native.W_DATA]))
    sims = [_sim("arm_1dof_ball", kind="hill_simple") for _ in range(3)]
    assert int(np.count_nonzero(native.REG[:, native.W_DATA])) == before + 3
    del sims
    import gc
    gc.collect()
    assert int(np.count_nonzero(native.REG[:, native.W_DATA])) == before
    assert mujoco.get_mjcb_control() is None
