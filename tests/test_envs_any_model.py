"""musclesim.envs.load_model: the pose task on any plugin-muscle model, with the bundled tasks'
conformance checks (dm_control specs, seeding, reward terms), dm_env's test mixin and Gymnasium's
check_env. A two-muscle arm written here runs everywhere; MyoSuite's myoElbow where myo-sim is
installed (reduced fidelity: Huxley with 150 bins, episodes of 0.1 s)."""

from __future__ import annotations

import importlib.util
import math
import unittest

import mujoco
import numpy as np
import pytest
from dm_env import specs, test_utils

import musclesim  # noqa: F401  (registers the plugins)
from musclesim import envs
from musclesim.envs.any_model import UNITS, PluginPhysics
from musclesim.render.paths import colour
from musclesim.sim.convert import convert_with_report

ARM = """
<mujoco model="two_muscle_arm">
  <compiler angle="radian"/>
  <option timestep="0.002"/>
  <worldbody>
    <site name="origin_f" pos="0.05 0 0.1"/> <site name="origin_e" pos="-0.05 0 0.1"/>
    <body name="forearm">
      <joint name="elbow" type="hinge" axis="0 1 0" range="-1 1" limited="true" damping="0.1"/>
      <geom name="forearm" type="capsule" fromto="0 0 0 0 0 -0.3" size="0.02" mass="1"/>
      <site name="insert_f" pos="0.02 0 -0.05"/> <site name="insert_e" pos="-0.02 0 -0.05"/>
    </body>
  </worldbody>
  <tendon>
    <spatial name="flexor_path"><site site="origin_f"/><site site="insert_f"/></spatial>
    <spatial name="extensor_path"><site site="origin_e"/><site site="insert_e"/></spatial>
  </tendon>
  <actuator>
    <muscle name="flexor" tendon="flexor_path" force="200"/>
    <muscle name="extensor" tendon="extensor_path" force="200"/>
  </actuator>
</mujoco>
"""
FAST = {"*": {"n_bins": 150}}
CASES = ["hill_expanded", "huxley"]


def arm_spec():
    return mujoco.MjSpec.from_string(ARM)


def make(kind="hill_expanded", seed=0, time_limit=0.1, model=None, **task_kwargs):
    return envs.load_model(model if model is not None else arm_spec(), "pose", muscle=kind,
                           muscle_overrides=FAST if kind == "huxley" else None,
                           task_kwargs=dict(random=seed, time_limit=time_limit, **task_kwargs))


def rollout(env, acts):
    ts = env.reset()
    obs, rew = [ts.observation], []
    for a in acts:
        ts = env.step(a)
        obs.append(ts.observation)
        rew.append(ts.reward)
        if ts.last():
            break
    return obs, rew


def flat(obs):
    return np.concatenate([np.concatenate([np.ravel(v) for v in o.values()]) for o in obs])


def actions(env, n, seed=5):
    rng = np.random.RandomState(seed)
    return [rng.uniform(0, 1, env.action_spec().shape) for _ in range(n)]


@pytest.mark.parametrize("kind", CASES)
def test_conformance_on_a_converted_arm(kind):
    env = make(kind)
    phys = env.physics
    aspec = env.action_spec()
    assert isinstance(aspec, specs.BoundedArray) and aspec.dtype == np.float64
    assert aspec.shape == (2,) and np.all(aspec.minimum == 0) and np.all(aspec.maximum == 1)
    assert aspec.name.split("\t") == ["flexor", "extensor"] == list(phys.muscle_names)
    assert phys.muscle_kinds == (kind, kind)
    ospec = env.observation_spec()
    assert set(ospec) <= set(UNITS) and env.task.observation_units == UNITS
    names = phys.observation_names()
    n_steps = int(round(0.1 / env.control_timestep()))
    obs, rew = rollout(env, actions(env, n_steps + 3))
    assert len(rew) == n_steps == 5  # 20 ms control step = 10 steps of 2 ms
    for o in obs:
        assert list(o) == list(ospec)
        for key, val in o.items():
            ospec[key].validate(val)
            assert val.dtype == np.float64 and np.all(np.isfinite(val)), key
            assert val.shape == (len(names[key]),), key
    for a, b in zip(obs[:-1], obs[1:]):
        assert not any(np.shares_memory(a[k], b[k]) for k in a)
    assert all(0.0 <= r <= 1.0 for r in rew)
    terms = env.task.last_reward_terms
    assert set(terms) == {"pose", "effort"} and sum(terms.values()) == rew[-1]
    assert math.isclose(sum(env.task.REWARD_WEIGHTS.values()), 1.0)
    # the target lies in the joint range; same seed -> same episode; another seed -> another target
    lo, hi = phys.pose_ranges[0]
    assert lo <= obs[0]["target"][0] <= hi
    acts = actions(env, n_steps)
    o1, r1 = rollout(make(kind, seed=7), acts)
    o2, r2 = rollout(make(kind, seed=7), acts)
    assert np.array_equal(flat(o1), flat(o2)) and r1 == r2
    o3, _ = rollout(make(kind, seed=8), acts[:1])
    assert o3[0]["target"][0] != o1[0]["target"][0]


def test_observations_are_the_model_values():
    """Each muscle observation is the engine's value: length = actuator length + the mapping's
    length_offset, force = -actuator_force, joint values = qpos / qvel."""
    _, maps = convert_with_report(arm_spec(), "hill_expanded")
    offsets = {mp.muscle.name: mp.length_offset for mp in maps}
    env = make("hill_expanded", time_limit=1.0)
    env.reset()
    for _ in range(3):
        ts = env.step([0.8, 0.1])
    p = env.physics
    d = p.data.ptr
    o = ts.observation
    assert np.allclose(o["muscle_length"], d.actuator_length + [offsets["flexor"], offsets["extensor"]], rtol=0, atol=1e-12)
    assert np.allclose(o["muscle_velocity"], d.actuator_velocity, rtol=0, atol=1e-12)
    assert np.array_equal(o["muscle_force"], -d.actuator_force)
    assert o["joint_position"][0] == d.qpos[0] and o["joint_velocity"][0] == d.qvel[0]
    assert o["muscle_activation"][0] > o["muscle_activation"][1] > 0  # first-order rise from 0 towards 0.8 / 0.1


def test_the_episode_starts_isometric_and_the_pose_reward_is_exact():
    env = make("hill_expanded", time_limit=1.0)
    ts = env.reset()
    p = env.physics
    assert ts.observation["joint_position"][0] == 0.0  # qpos0, inside the range
    assert np.array_equal(ts.observation["muscle_velocity"], [0.0, 0.0])
    assert np.array_equal(p.excitation(), p.muscle_activations())  # the start activation is held
    # at the target the pose term is 1; one range away it is below the Gaussian's 0.1 at the margin
    p.set_pose(env.task.target)
    mujoco.mj_forward(p.model.ptr, p.data.ptr)
    assert env.task.reward_terms(p)["pose"] == 1.0
    p.set_pose(env.task.target + 0.22 * np.diff(p.pose_ranges[0]))
    assert env.task.pose_error(p) == pytest.approx(0.22)
    assert env.task.reward_terms(p)["pose"] == pytest.approx(0.1, rel=1e-9)


def test_excitation_rule_and_bad_input():
    env = make()
    env.reset()
    env.step([1.7, -0.3])
    assert env.physics.excitation().tolist() == [1.0, 0.0]
    assert env.physics.data.ptr.ctrl.tolist() == [1.0, 0.0]
    with pytest.raises(ValueError, match="not finite"):
        env.step([np.nan, 0.2])
    with pytest.raises(ValueError, match=r"expected \(2,\)"):
        env.step([0.2, 0.2, 0.2])
    with pytest.raises(ValueError, match="unknown task 'walk'"):
        envs.load_model(arm_spec(), "walk", muscle="hill_expanded")
    with pytest.raises(Exception, match="no musclesim plugin muscles.*muscle=KIND"):
        envs.load_model(arm_spec(), "pose")  # MuJoCo muscles, not converted
    with pytest.raises(Exception, match="no_such.xml: no such file"):
        envs.load_model("/tmp/no_such.xml", muscle="huxley")


def test_a_model_file_with_plugin_muscles(tmp_path):
    """An MJCF written with plugin muscles loads as it is (muscle=None) and steps as the MjSpec does."""
    path = tmp_path / "arm.xml"
    from musclesim.sim.convert import convert
    path.write_text(convert(arm_spec(), "hill_expanded").to_xml())
    acts = actions(make(), 5)
    o1, r1 = rollout(envs.load_model(path, task_kwargs={"random": 3, "time_limit": 0.1}), acts)
    o2, r2 = rollout(make(seed=3), acts)
    assert np.allclose(flat(o1), flat(o2), rtol=1e-9, atol=1e-12) and np.allclose(r1, r2, rtol=1e-9)  # to_xml rounds


def test_state_round_trip_and_copy():
    env = make("huxley", time_limit=1.0)
    env.reset()
    for a in actions(env, 3):
        env.step(a)
    p = env.physics
    state = p.get_state()
    later = [env.step(a).observation for a in actions(env, 3, seed=9)]
    p.set_state(state)
    again = [env.step(a).observation for a in actions(env, 3, seed=9)]
    assert np.array_equal(flat(later), flat(again))
    twin = p.copy()  # own MjData, the muscle state with it: the two step the same, independently
    for phys in (p, twin):
        phys.set_excitation([0.7, 0.2])
        phys.step(10)
    assert np.array_equal(p.muscle_forces(), twin.muscle_forces()) and p.data.ptr is not twin.data.ptr


def test_tendons_coloured_by_activation():
    env = make(time_limit=1.0)
    env.reset()
    for _ in range(10):
        env.step([1.0, 0.0])
    p = env.physics
    p.colour_muscles()
    rgba = p.model.ptr.tendon_rgba
    a = p.muscle_activations()
    assert a[0] > 0.5 and a[1] < 0.05
    assert np.array_equal(rgba[0], colour(a[0])) and np.array_equal(rgba[1], colour(a[1]))


@pytest.mark.skipif(__import__("musclesim.render.gl", fromlist=["gl"]).available() is None, reason="no OpenGL backend")
def test_write_video_of_an_episode(tmp_path):
    import imageio.v3 as iio

    from musclesim.envs.any_model import write_video
    from musclesim.io import UserError

    env = make(time_limit=1.0)
    out = write_video(env, tmp_path / "arm.gif", policy=lambda ts: [1.0, 0.0], duration=0.2, fps=10, width=64,
                      height=48)
    frames = iio.imread(out)
    assert frames.shape == (3, 48, 64, 3)  # t = 0, 0.1, 0.2 s
    assert env.physics.muscle_activations()[0] > 0.5
    with pytest.raises(UserError, match="exists"):
        write_video(env, out, duration=0.1)


class ArmMixinTest(test_utils.EnvironmentTestMixin, unittest.TestCase):
    """dm_env's own conformance tests (reset, step, a longer random sequence) on the converted arm."""

    def make_object_under_test(self):
        return make("hill_simple", time_limit=0.2)


# ---- MyoSuite's myoElbow -----------------------------------------------------------------------------
needs_myo = pytest.mark.skipif(importlib.util.find_spec("myo_sim") is None, reason="MyoSuite's models: pip install --no-deps myo-sim==0.2.4")


@needs_myo
@pytest.mark.parametrize("kind", CASES)
def test_myoelbow_pose(kind):
    env = make(kind, model="myoelbow", time_limit=0.06)
    p = env.physics
    assert p.n_muscles == 6 and p.joint_names == ("r_elbow_flex",)
    obs, rew = rollout(env, actions(env, 5))
    assert len(rew) == 3 and all(0 <= r <= 1 for r in rew)
    assert np.all(np.isfinite(flat(obs)))
    assert 0.0 <= obs[0]["target"][0] <= 2.26893


@needs_myo
@pytest.mark.filterwarnings("ignore:.*Box observation space m:UserWarning")
def test_myoelbow_gymnasium_id_passes_check_env():
    gymnasium = pytest.importorskip("gymnasium")
    from gymnasium.utils.env_checker import check_env

    import musclesim.envs.gym  # noqa: F401  (registers the ids)
    assert "musclesim/MyoElbowPose-v0" in gymnasium.registry
    env = gymnasium.make("musclesim/MyoElbowPose-v0", muscle="hill_expanded", task_kwargs={"time_limit": 0.06},
                         render_mode="rgb_array", render_width=64, render_height=48)
    try:
        check_env(env.unwrapped, skip_render_check=True)
        obs, _ = env.reset(seed=3)
        again, _ = env.unwrapped.reset(seed=3)
        assert all(np.array_equal(obs[k], again[k]) for k in obs)
        _, r, terminated, truncated, info = env.step(env.action_space.sample())
        assert not terminated and set(info["reward_terms"]) == {"pose", "effort"}
    finally:
        env.close()
