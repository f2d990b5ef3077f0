"""musclesim.envs: dm_control suite conformance of every task x muscle kind, and the coupling rules.

Reduced fidelity (Huxley with 150 bins, episodes of a few control steps) keeps this file fast.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from dm_env import specs

from musclesim import envs
from musclesim.muscles import KINDS

FAST = {"huxley": {"*": {"n_bins": 150}}}
SHORT = {"arm1dof": 0.08, "arm2dof": 0.08, "wrist": 0.03}  # s: 8 arm / 15 wrist control steps


def make(domain, task, kind="hill_simple", seed=0, time_limit=None, environment_kwargs=None, **task_kwargs):
    return envs.load(domain, task, muscle=kind, muscle_overrides=FAST.get(kind),
                     task_kwargs=dict(random=seed, time_limit=time_limit or SHORT[domain], **task_kwargs),
                     environment_kwargs=environment_kwargs)


def actions(env, n, seed=123):
    spec = env.action_spec()
    rng = np.random.RandomState(seed)
    return [rng.uniform(spec.minimum, spec.maximum, spec.shape) for _ in range(n)]


def rollout(env, acts):
    """Observations (dicts), rewards, discounts of reset + one step per action (stops at LAST)."""
    ts = env.reset()
    obs, rew, disc = [ts.observation], [], []
    for a in acts:
        ts = env.step(a)
        obs.append(ts.observation)
        rew.append(ts.reward)
        disc.append(ts.discount)
        if ts.last():
            break
    return obs, rew, disc


def flat(obs_list):
    return np.concatenate([np.concatenate([np.ravel(v) for v in o.values()]) for o in obs_list])


# huxley_thesis (15 000 random bins per muscle) once, on the smallest task: it is a control kind
CASES = [(d, t, k) for d, t in envs.ALL_TASKS for k in KINDS if k != "huxley_thesis"]
CASES.append(("arm1dof", "stabilise", "huxley_thesis"))


@pytest.mark.parametrize("domain,task,kind", CASES, ids=[f"{d}-{t}-{k}" for d, t, k in CASES])
def test_conformance(domain, task, kind):
    env = make(domain, task, kind)
    phys = env.physics
    # action: excitation per muscle, [0, 1], float64, named like dm_control's actuator specs
    aspec = env.action_spec()
    assert isinstance(aspec, specs.BoundedArray)
    assert aspec.shape == (phys.n_muscles,) and aspec.dtype == np.float64
    assert np.all(aspec.minimum == 0.0) and np.all(aspec.maximum == 1.0)
    assert aspec.name.split("\t") == list(phys.muscle_names)
    assert set(phys.muscle_kinds) == {kind}
    ospec = env.observation_spec()
    n_steps = int(round(SHORT[domain] / env.control_timestep()))
    obs, rew, disc = rollout(env, actions(env, n_steps + 5))
    assert len(rew) <= n_steps and (len(rew) == n_steps or disc[-1] == 0.0)  # time limit or termination
    for o in obs:
        assert list(o) == list(ospec)
        for key, val in o.items():
            ospec[key].validate(val)
            assert val.dtype == np.float64, key
            assert np.all(np.isfinite(val)), key
    for a, b in zip(obs[:-1], obs[1:]):  # consecutive observations share no memory
        for key in a:
            assert not np.shares_memory(a[key], b[key]), key
    assert all(0.0 <= r <= 1.0 for r in rew)
    assert all(0.0 <= d <= 1.0 for d in disc)
    # per-muscle observations have one entry per muscle
    for key in ("muscle_length", "muscle_velocity", "muscle_activation", "muscle_force", "muscle_stiffness"):
        assert obs[0][key].shape == (phys.n_muscles,)
    assert np.all((obs[-1]["muscle_activation"] >= 0) & (obs[-1]["muscle_activation"] <= 1))
    # reward terms: each in [0, weight], their plain sum is the reward exactly
    terms = env.task.last_reward_terms
    assert set(terms) == set(env.task.REWARD_WEIGHTS)
    assert math.isclose(sum(env.task.REWARD_WEIGHTS.values()), 1.0)
    assert sum(terms.values()) == rew[-1]
    assert all(0.0 <= v <= env.task.REWARD_WEIGHTS[k] for k, v in terms.items())
    # same seed -> identical episode; another seed -> another initial state
    acts = actions(env, n_steps)
    o1, r1, _ = rollout(make(domain, task, kind, seed=7), acts)
    o2, r2, _ = rollout(make(domain, task, kind, seed=7), acts)
    assert np.array_equal(flat(o1), flat(o2)) and r1 == r2
    o3, _, _ = rollout(make(domain, task, kind, seed=8), acts[:1])
    assert not np.array_equal(flat(o1[:1]), flat(o3[:1]))


@pytest.mark.parametrize("domain,task", envs.ALL_TASKS)
def test_every_mjcf_element_named_and_two_cameras(domain, task):
    m = make(domain, task).physics.model.ptr
    objs = {mujoco.mjtObj.mjOBJ_BODY: m.nbody, mujoco.mjtObj.mjOBJ_JOINT: m.njnt, mujoco.mjtObj.mjOBJ_GEOM: m.ngeom,
            mujoco.mjtObj.mjOBJ_SITE: m.nsite, mujoco.mjtObj.mjOBJ_TENDON: m.ntendon,
            mujoco.mjtObj.mjOBJ_ACTUATOR: m.nu, mujoco.mjtObj.mjOBJ_CAMERA: m.ncam,
            mujoco.mjtObj.mjOBJ_SENSOR: m.nsensor, mujoco.mjtObj.mjOBJ_LIGHT: m.nlight}
    for obj, n in objs.items():
        first = 1 if obj == mujoco.mjtObj.mjOBJ_BODY else 0
        assert all(mujoco.mj_id2name(m, obj, i) for i in range(first, n)), obj
    assert m.ncam >= 2


def test_unknown_names_list_what_exists():
    with pytest.raises(ValueError, match="arm1dof, arm2dof, wrist"):
        envs.load("leg", "walk")
    with pytest.raises(ValueError, match="stabilise, reach, reach_fh"):
        envs.load("arm2dof", "swim")
    with pytest.raises(ValueError, match="huxley, hill_expanded, hill_simple"):
        envs.load("arm1dof", "stabilise", muscle="hill")
    env = make("arm1dof", "stabilise")
    env.reset()
    with pytest.raises(ValueError, match="not finite"):
        env.step([np.nan, 0.2])
    with pytest.raises(ValueError, match=r"expected \(2,\)"):
        env.step([0.2, 0.2, 0.2])


def test_per_muscle_kinds_and_clipping():
    env = envs.load("arm1dof", "stabilise", muscle={"m1": "huxley", "m2": "hill_simple"},
                    muscle_overrides={"m1": {"n_bins": 150}}, task_kwargs={"random": 0})
    assert env.physics.muscle_kinds == ("huxley", "hill_simple")
    env.reset()
    env.step([1.7, -0.3])
    assert env.physics.excitation().tolist() == [1.0, 0.0]


def _trajectory(env, acts):
    obs, _, _ = rollout(env, acts)
    return np.concatenate([flat(obs), env.physics.get_state()])


@pytest.mark.parametrize("domain,task", [("arm1dof", "stabilise"), ("wrist", "hold")])
def test_legacy_step_trap(domain, task):
    """The action never acts as a muscle tension, whatever legacy_step, integrator or task do.

    dm_control's legacy Euler step starts with mj_step2, which uses ctrl as it is: an action in a
    muscle actuator's ctrl would be a force on that sub-step. Its legacy step also ends with
    mj_step1, which MuJoCo 4.0.1 counts as a step: the muscles must still advance once per
    physics step."""
    acts = actions(make(domain, task), 6)
    for integrator in (mujoco.mjtIntegrator.mjINT_RK4, mujoco.mjtIntegrator.mjINT_EULER):
        runs = []
        for legacy in (True, False):
            env = make(domain, task, environment_kwargs={"legacy_step": legacy})
            env.physics.model.opt.integrator = integrator
            adv0 = env.physics.simulation.advances
            runs.append(_trajectory(env, acts))
            n_sub = int(round(env.control_timestep() / env.physics.timestep()))
            assert env.physics.simulation.advances - adv0 == n_sub * len(acts)
        assert np.array_equal(runs[0], runs[1]), integrator
        # a task that writes the action into the muscle actuators' ctrl changes nothing
        env = make(domain, task, environment_kwargs={"legacy_step": True})
        env.physics.model.opt.integrator = integrator
        naive = env.task.before_physics

        def before_physics(physics, naive=naive):
            naive(physics)
            physics.data.ctrl[physics.muscle_actuator_ids] = physics.excitation()  # the trap
        env.task.before_physics = before_physics
        assert np.array_equal(_trajectory(env, acts), runs[0]), integrator
    # dm_control's base.Task.before_step calls physics.set_control(action): that is excitation too
    env = make(domain, task)
    env.reset()
    env.step(acts[0])
    ids = env.physics.muscle_actuator_ids
    env.physics.set_control(acts[1])
    assert np.array_equal(env.physics.excitation(), acts[1])
    assert np.array_equal(env.physics.data.ctrl[ids], env.physics.muscle_forces())
    assert not np.allclose(env.physics.data.ctrl[ids], acts[1])


@pytest.mark.parametrize("kind", ["huxley", "hill_expanded"])
def test_muscles_advance_every_physics_substep(kind):
    """n sub-steps per control step == n control steps of one sub-step with the same excitation."""
    n = 8
    acts = actions(make("arm2dof", "reach"), 4)
    a = make("arm2dof", "reach", kind, environment_kwargs={"n_sub_steps": n})
    b = make("arm2dof", "reach", kind, environment_kwargs={"n_sub_steps": 1})
    a.reset()
    b.reset()
    adv0 = a.physics.simulation.advances
    for act in acts:
        ta = a.step(act)
        for _ in range(n):
            tb = b.step(act)
        assert np.array_equal(flat([ta.observation]), flat([tb.observation]))
    assert a.physics.simulation.advances - adv0 == n * len(acts)
    assert np.array_equal(a.physics.get_state(), b.physics.get_state())


def test_two_environments_in_one_process_are_independent():
    acts = actions(make("arm2dof", "stabilise"), 6)
    alone = [_trajectory(make("arm2dof", "stabilise", "huxley", seed=s), acts) for s in (1, 2)]
    e1, e2 = make("arm2dof", "stabilise", "huxley", seed=1), make("arm2dof", "stabilise", "huxley", seed=2)
    obs = [[e1.reset().observation], [e2.reset().observation]]
    for act in acts:  # alternate
        for i, e in enumerate((e1, e2)):
            ts = e.step(act)
            obs[i].append(ts.observation)
    for i, e in enumerate((e1, e2)):
        assert np.array_equal(np.concatenate([flat(obs[i]), e.physics.get_state()]), alone[i])


def test_state_save_restore_and_copy_include_the_muscles():
    env = make("arm2dof", "reach", "huxley", time_limit=1.0)
    acts = actions(env, 10)
    env.reset()
    for act in acts[:3]:
        env.step(act)
    phys = env.physics
    saved = phys.get_state()
    assert saved.size == phys.model.nq + phys.model.nv + phys.model.na + phys.muscle_state().size
    twin = phys.copy()
    rest = []
    for act in acts[3:]:
        env.step(act)
        rest.append(phys.get_state())
    # restore and replay: identical, muscle state included
    with phys.reset_context():
        phys.set_state(saved)
    for act, want in zip(acts[3:], rest):
        env.step(act)
        assert np.array_equal(phys.get_state(), want)
    # the copy has its own MjData and muscle state and replays the same way
    assert twin.data.ptr is not phys.data.ptr and twin.simulation is not phys.simulation
    for act, want in zip(acts[3:], rest):
        twin.set_excitation(act)
        twin.step(int(round(env.control_timestep() / twin.timestep())))
        assert np.array_equal(twin.get_state(), want)


@pytest.mark.parametrize("domain,task,kind", CASES, ids=[f"{d}-{t}-{k}" for d, t, k in CASES])
def test_reset_is_the_isometric_equilibrium_of_the_new_pose(domain, task, kind):
    env = make(domain, task, kind, seed=3)
    env.reset()
    phys = env.physics
    out = phys.simulation.outputs()  # force, f_ce, f_pe, f_se, ...
    np.testing.assert_allclose(out[:, 3], out[:, 1] + out[:, 2], rtol=1e-6, atol=1e-6)  # F_SE = F_CE + F_PE
    assert np.all(out[:, 1] > 0)
    # the equilibrium of *this* pose: the reference pose's lengths differ
    q = phys.named.data.qpos
    joint = "shoulder" if domain != "wrist" else "wrist"
    assert q[joint][0] != phys.named.model.qpos0[joint][0]


def test_wrist_servo_reference_is_the_ramp_and_hold():
    env = make("wrist", "hold", time_limit=0.5, onset=(0.05, 0.05), ramp_speeds=(3.25,))
    ts = env.reset()
    a0 = ts.observation["muscle_activation"]
    t_end = 0.05 + 0.15 / 3.25
    while not ts.last():
        ts = env.step(a0)
        t = env.physics.time()
        assert math.isclose(env.physics.servo_reference(), env.task.reference(t), abs_tol=1e-12)
    assert math.isclose(env.physics.servo_reference(), -0.15, abs_tol=1e-12) and env.physics.time() > t_end
    assert ts.observation["handle_angle"][0] == pytest.approx(-0.15 + env.task.target_torque / 2570.0, abs=2e-3)


def test_gymnasium_through_shimmy():
    shimmy = pytest.importorskip("shimmy")
    gym_envs = [shimmy.DmControlCompatibilityV0(make("arm1dof", "stabilise", seed=s)) for s in (0, 0)]
    firsts = [g.reset(seed=11)[0] for g in gym_envs]
    assert set(firsts[0]) == set(gym_envs[0].observation_space.spaces)
    assert np.array_equal(np.concatenate(list(firsts[0].values())), np.concatenate(list(firsts[1].values())))
    assert gym_envs[0].action_space.shape == (2,)
    obs, reward, terminated, truncated, info = gym_envs[0].step(np.full(2, 0.1))
    assert gym_envs[0].observation_space.contains(obs)
    assert 0.0 <= reward <= 1.0 and not terminated
