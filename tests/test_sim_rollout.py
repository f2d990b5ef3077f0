"""Rollouts against independent references: an ODE of the 1-DoF arm, energy of a passive arm,
the F_SE = F_CE + F_PE invariant, and the compiled schedule against a Python loop."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from musclesim.sim import Event, Simulation, load_model, rollout

PI = math.pi


def _hill_simple_force(a, l_ce, v, *, f_max, l_opt, width):
    """Hill_simple CE force written out from the thesis eqs. 2.2, 2.5, 2.6 (Stroeve parameters)."""
    afl = max(a * math.exp(-((l_ce - l_opt) / width) ** 2), 0.01)  # a_min floor, HillParams.a_min
    vmax = 6.0 * l_opt * (1.0 - 0.5 * (1.0 - afl))
    vsh, vshl, vml = 0.3, 0.23, 1.3
    if v <= -vmax:
        fv = 0.0
    elif v <= 0.0:
        fv = vsh * (vmax + v) / (vsh * vmax - v)
    else:
        k = vsh * vshl * vmax
        fv = (k + vml * v) / (k + v)
    return f_max * afl * fv


def test_1dof_hill_simple_matches_independent_ode():
    """MuJoCo + callback vs solve_ivp of pendulum + two Hill_simple muscles: < 1e-3 rad over 2 s."""
    # Muscles well on the positive-stiffness flank (l_ce = 0.28 m < l_ce_opt = 0.31 m) and strong
    # enough (2000 N) that co-contraction holds the inverted pendulum: a well-conditioned comparison
    # (a falling pendulum amplifies any difference exponentially). Unequal excitations move the arm.
    sim = Simulation.load("arm_1dof_ball", kind="hill_simple",
                          overrides={"*": {"l_ce_opt": 0.31, "f_max": 2000.0}})
    u_sched = lambda t: np.where(np.asarray(t)[..., None] >= 0.1, [0.5, 0.4], [0.0, 0.0])  # noqa: E731
    rec = rollout(sim, 2.0, excitation=u_sched, events=[Event(0.25, dqvel={"shoulder": 0.005 * PI})])
    sim.close()
    p = sim.muscles.muscles[0].muscle.params
    f_max, l_opt, width, l_t = p.f_max, p.l_ce_opt, p.fl_width, p.resolved_l_t
    assert width == pytest.approx(0.6 * 0.03 * PI)
    r, l_r, g = 0.03, 0.32, 9.81
    inertia = 0.015 + 1.8 * 0.16 ** 2 + 1.0 * 0.32 ** 2
    mgl = (1.8 * 0.16 + 1.0 * 0.32) * g

    def rhs(t, y, kick_done):
        alpha, omega, a1, a2 = y
        u = u_sched(t)
        da = [(ui - ai) / (0.04 if ui > ai else 0.07) for ui, ai in zip(u, (a1, a2))]
        l1 = l_r - r * (alpha - PI / 2)
        l2 = l_r + r * (alpha - PI / 2)
        f1 = _hill_simple_force(a1, l1 - l_t, -r * omega, f_max=f_max, l_opt=l_opt, width=width)
        f2 = _hill_simple_force(a2, l2 - l_t, r * omega, f_max=f_max, l_opt=l_opt, width=width)
        torque = r * (f1 - f2) - mgl * math.cos(alpha)
        return [omega, torque / inertia, da[0], da[1]]

    y0 = [PI / 2, 0.0, 0.0, 0.0]
    opts = dict(method="DOP853", rtol=1e-10, atol=1e-12, max_step=1e-3)
    s1 = solve_ivp(rhs, (0.0, 0.25), y0, args=(False,), dense_output=True, **opts)
    y1 = s1.y[:, -1].copy()
    y1[1] += 0.005 * PI
    s2 = solve_ivp(rhs, (0.25, 2.0), y1, args=(True,), dense_output=True, **opts)
    t = rec.t
    ref = np.where(t <= 0.25, s1.sol(np.minimum(t, 0.25))[0], s2.sol(np.maximum(t, 0.25))[0])
    alpha, _ = rec.joint("shoulder")
    assert np.max(np.abs(alpha - PI / 2)) > 0.01  # the arm really moves
    assert np.max(np.abs(alpha - ref)) < 1e-3


def test_passive_arm_energy_drift():
    """2-DoF arm, no muscles (no callback), damping off: |E - E0| < 1e-6 J over 10 s (RK4, 0.25 ms)."""
    model, _ = load_model("arm_2dof_ball")
    model.dof_damping[:] = 0.0
    model.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_ENERGY
    data = mujoco.MjData(model)
    data.qpos[:] = [PI / 2 + 0.4, -0.3, 0.0]
    mujoco.mj_forward(model, data)
    e0 = data.energy.sum()
    energies = []
    for _ in range(100):
        mujoco.mj_step(model, data, nstep=400)
        mujoco.mj_forward(model, data)
        energies.append(data.energy.sum())
    assert abs(data.time - 10.0) < 1e-9
    assert max(abs(e - e0) for e in energies) < 1e-6
    assert e0 > 1.0  # a real swing: the potential energy changes by joules


@pytest.mark.parametrize("model", ["arm_1dof_ball", "arm_2dof_ball", "arm_2dof_reach"])
@pytest.mark.parametrize("kind", ["huxley", "hill_expanded", "hill_simple"])
def test_series_equals_contractile_plus_parallel(model, kind):
    """F_SE = F_CE + F_PE within 1e-3 F_max through a 2 s perturbed run of every arm and model."""
    sim = Simulation.load(model, kind=kind)
    joint = "shoulder" if model == "arm_1dof_ball" else "elbow"
    rec = rollout(sim, 2.0, excitation=lambda t: 0.4 * (np.asarray(t) >= 0.1),
                  events=[Event(0.25, dqvel={joint: 0.005 * PI})])
    sim.close()
    f_max = np.array([b.muscle.params.f_max for b in sim.muscles.muscles])
    assert np.all(np.isfinite(rec.f_se))
    assert np.max(np.abs(rec.f_se - rec.f_ce - rec.f_pe) / f_max) < 1e-3
    assert rec.force[-1].min() > 0.2 * 0.4 * f_max.min() * 0.1  # the muscles are pulling


def test_rollout_schedule_is_the_python_loop():
    """The compiled schedule and recorder give bit-identical results to set_excitation + mj_step."""
    rng = np.random.default_rng(3)
    n = 400
    u = rng.uniform(0, 1, size=(n, 6))
    a = Simulation.load("arm_2dof_ball", kind="huxley")
    rec = rollout(a, n * a.model.opt.timestep, excitation=u)
    b = Simulation.load("arm_2dof_ball", kind="huxley")
    qpos = [b.data.qpos.copy()]
    force = [b.outputs()[:, 0]]
    for k in range(n):
        b.set_excitation(u[k])
        b.step()
        b.sync()
        qpos.append(b.data.qpos.copy())
        force.append(b.outputs()[:, 0])
    a.close()
    b.close()
    assert np.array_equal(rec.qpos, np.array(qpos))
    assert np.array_equal(rec.force, np.array(force))
    assert rec.t[-1] == pytest.approx(n * a.model.opt.timestep)


def test_recorded_activation_follows_first_order_dynamics():
    """Excitation 1 from t = 0: a(t) = 1 - exp(-t / 40 ms) (Raasch & Zajac, t_act = 40 ms)."""
    sim = Simulation.load("arm_1dof_ball", kind="hill_expanded")
    rec = rollout(sim, 0.2, excitation=1.0)
    sim.close()
    assert np.allclose(rec.activation[:, 0], 1.0 - np.exp(-rec.t / 0.040), atol=1e-12)


def test_wrist_ramp_and_hold_servo_tracks_reference():
    """Perturbator: ctrl = ramp speed for 0.15 rad / speed; the handle reaches -0.15 rad and holds."""
    sim = Simulation.load("wrist_perturbator", kind="huxley", activation=0.1)
    speed = 1.95
    t_ramp = 0.15 / speed
    rec = rollout(sim, 0.3, excitation=0.1,
                  controls={"perturbator": lambda t: np.where((t >= 0.05) & (t < 0.05 + t_ramp), -speed, 0.0)})
    sim.close()
    handle, _ = rec.joint("handle")
    wrist, _ = rec.joint("wrist")
    start = handle[np.searchsorted(rec.t, 0.049)]
    assert handle[-1] - start == pytest.approx(-0.15, abs=2e-3)
    assert wrist[-1] < wrist[0] - 0.1          # the hand followed the handle (extension)
    f0 = rec.force[np.searchsorted(rec.t, 0.049), 0]
    during = (rec.t > 0.05) & (rec.t < 0.05 + t_ramp)
    assert rec.force[during, 0].max() > 1.1 * f0  # the stretch raised the flexor force
