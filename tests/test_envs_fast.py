"""The environment step's fast paths give dm_control's numbers bit for bit: the scalar reward
``tolerance``, the cached accessors (against dm_control's named indexing) and the excitation."""

from __future__ import annotations

import numpy as np
import pytest
from dm_control.utils import rewards

from musclesim import envs
from musclesim.envs.base import tolerance


@pytest.mark.parametrize("bounds,margin,sigmoid,vam", [
    ((0.0, 0.001), 0.05, "gaussian", 0.1), ((0.0, 0.01), 0.1, "gaussian", 0.1),
    ((0.0, 0.05), 0.5, "gaussian", 0.1), ((0.0, 0.0), 1.0, "quadratic", 0.0),
    ((-0.3, 0.2), 0.7, "gaussian", 0.37), ((0.1, 0.2), 2.0, "quadratic", 0.5),
    ((0.0, 1.0), 0.5, "long_tail", 0.1),  # handed to dm_control
])
def test_tolerance_equals_dm_control_bit_for_bit(bounds, margin, sigmoid, vam):
    rng = np.random.RandomState(0)
    xs = np.concatenate([rng.uniform(-2, 2, 4000), rng.exponential(0.01, 2000), [0.0, -0.0, bounds[0], bounds[1],
                                                                                  bounds[1] + margin, 1e-300]])
    for x in xs.tolist():
        ref = rewards.tolerance(x, bounds=bounds, margin=margin, sigmoid=sigmoid, value_at_margin=vam)
        got = tolerance(x, bounds=bounds, margin=margin, sigmoid=sigmoid, value_at_margin=vam)
        assert type(got) is float and got == ref, (x, got, ref)


@pytest.mark.parametrize("domain,task", envs.ALL_TASKS)
def test_cached_accessors_equal_named_indexing(domain, task):
    env = envs.load(domain, task, muscle="hill_simple", task_kwargs={"random": 2})
    try:
        env.reset()
        for _ in range(3):
            env.step(np.full(env.action_spec().shape, 0.3))
        ph = env.physics
        sim = ph.simulation
        assert np.array_equal(ph.muscle_lengths(), sim.l_mtc())
        assert np.array_equal(ph.muscle_velocities(), ph.named.data.ten_velocity[list(sim.muscles.muscles[i].tendon
                                                                                     for i in range(ph.n_muscles))])
        for name, fn in (("activation", ph.muscle_activations), ("force", ph.muscle_forces),
                         ("stiffness", ph.muscle_stiffness)):
            assert np.array_equal(fn(), sim.output(name))
        assert np.array_equal(ph.excitation(), sim.excitation)
        assert ph.mean_excitation() == float(np.mean(sim.excitation))
        if hasattr(ph, "JOINTS"):
            j = list(ph.JOINTS)
            assert np.array_equal(ph.joint_angles(), ph.named.data.qpos[j])
            assert np.array_equal(ph.joint_velocities(), ph.named.data.qvel[j])
            for site in ("ball", "hand"):
                if site in ph.named.data.site_xpos.axes.row.names:
                    assert np.array_equal(ph.site_position(site), ph.named.data.site_xpos[site][list(ph.PLANE)])
        else:
            assert ph.wrist_angle() == float(ph.named.data.qpos["wrist"][0])
            assert ph.handle_velocity() == float(ph.named.data.qvel["handle"][0])
            k, b = ph.named.model.tendon_stiffness["hand_handle"], ph.named.model.tendon_damping["hand_handle"]
            assert ph.interaction_torque() == float(k * ph.named.data.ten_length["hand_handle"]
                                                    + b * ph.named.data.ten_velocity["hand_handle"])
        # observations are fresh float64 arrays (a caller may keep or modify them)
        obs = env.task.get_observation(ph)
        obs2 = env.task.get_observation(ph)
        for key, v in obs.items():
            assert v.dtype == np.float64 and not np.shares_memory(v, obs2[key])
    finally:
        env.close()


def test_excitation_is_clipped_in_place_and_bad_values_raise():
    env = envs.load("arm2dof", "reach", muscle="hill_simple", task_kwargs={"random": 0})
    try:
        ph = env.physics
        ph.set_excitation([-0.5, 0.2, 1.5, 1e300, -1e300, 0.7])
        assert ph.excitation().tolist() == [0.0, 0.2, 1.0, 1.0, 0.0, 0.7]
        for bad in (np.inf, -np.inf, np.nan):
            with pytest.raises(ValueError, match="not finite"):
                ph.set_excitation([0.1, 0.1, bad, 0.1, 0.1, 0.1])
        with pytest.raises(ValueError, match="shape"):
            ph.set_excitation([0.1, 0.2])
    finally:
        env.close()


def test_wrist_reference_equals_np_clip():
    env = envs.load("wrist", "hold", muscle="hill_simple", task_kwargs={"random": 0})
    try:
        task = env.task
        env.reset()
        dur = task._amplitude / task.ramp_speed
        for t in np.concatenate([np.linspace(0, 1, 997), [task.onset, task.onset + dur, -0.0]]).tolist():
            ref = -task.ramp_speed * float(np.clip(t - task.onset, 0.0, dur))
            got = task.reference(t)
            assert got == ref and np.signbit(got) == np.signbit(ref), t
    finally:
        env.close()


def test_norm_equals_np_linalg_norm():
    from musclesim.envs.base import norm
    rng = np.random.RandomState(4)
    for n in (2, 3, 6):
        for v in rng.normal(size=(500, n)) * rng.exponential(1.0, (500, 1)):
            assert norm(v) == float(np.linalg.norm(v))


def test_a_failed_muscle_still_raises_physics_error():
    from dm_control.rl import control
    env = envs.load("arm1dof", "stabilise", muscle="hill_simple", task_kwargs={"random": 0})
    try:
        env.reset()
        env.step(np.full(2, 0.2))
        assert not env.physics.simulation.failed
        env.physics.simulation._s[:] = np.nan  # a corrupted muscle state: the next advance is non-finite
        with pytest.raises(control.PhysicsError, match="non-finite"):
            env.step(np.full(2, 0.2))
        assert env.physics.simulation.failed
    finally:
        env.close()


def test_float_square_is_numpy_scalar_square():
    """Tolerance squares floats: ``x ** 2`` of a float and of a numpy float64 are both libm's pow
    (not always ``x * x``), so the reward keeps dm_control's last bit."""
    rng = np.random.RandomState(7)
    xs = np.concatenate([rng.uniform(-30, 30, 100_000), rng.normal(size=50_000) * 1e-3, [0.0, -0.0, 1e-160, 1e154]])
    assert all(x ** 2 == np.float64(x) ** 2 for x in xs.tolist())


@pytest.mark.parametrize("n", [1, 2, 6])
def test_mean_excitation_is_np_mean(n):
    rng = np.random.RandomState(n)
    env = envs.load("wrist" if n == 1 else "arm1dof" if n == 2 else "arm2dof",
                    "hold" if n == 1 else "stabilise" if n == 2 else "reach", muscle="hill_simple",
                    task_kwargs={"random": 0})
    try:
        ph = env.physics
        values = [rng.uniform(0, 1, n) for _ in range(3000)] + [np.zeros(n), np.full(n, 1.0), np.full(n, 1e-300)]
        for u in values:
            ph.set_excitation(u)
            got = ph.mean_excitation()
            assert type(got) is float and got == float(np.mean(ph.excitation())), u
    finally:
        env.close()


def test_excitation_fast_path_equals_np_clip():
    """An excitation in (0, 1] is copied as it is, anything else clipped: np.clip's values and signs."""
    env = envs.load("arm2dof", "reach", muscle="hill_simple", task_kwargs={"random": 0})
    try:
        ph = env.physics
        special = [0.0, -0.0, 1.0, 5e-324, -5e-324, 1 - 2 ** -53, 1 + 2 ** -52, 0.5, -1.0, 2.0]
        rng = np.random.RandomState(3)
        for row in [np.array(special[i:i + 6] + [0.3] * max(0, i - 4)) for i in range(5)] + \
                [rng.uniform(-0.5, 1.5, 6) for _ in range(200)] + [rng.uniform(0, 1, 6) for _ in range(200)]:
            ph.set_excitation(row)
            ref = np.clip(row, 0.0, 1.0)
            got = ph.excitation()
            assert np.array_equal(got, ref) and np.array_equal(np.signbit(got), np.signbit(ref)), row
    finally:
        env.close()
