"""Every environment step equals a plain reference, bit for bit: dm_control's ``Environment.step``
and ``reset`` written out from their documented semantics (dm_control's own ``Physics.reset`` and
``after_reset``), each task's episode start, action, perturbation, observations, reward and
termination computed from dm_control's named indexing, ``dm_control.utils.rewards`` and numpy (as
the domain docstrings specify them), on a twin environment driven by the same actions. The
environment's fast paths (one observation buffer, cached addresses, the step's warning check) must
give the same episodes, and no array it returns may change afterwards."""

from __future__ import annotations

import collections

import dm_env
import mujoco
import numpy as np
import pytest
from dm_control import mujoco as dm_mujoco
from dm_control.rl import control
from dm_control.utils import rewards

from musclesim import envs

FAST = {"huxley": {"*": {"n_bins": 150}}}
MUSCLE_KEYS = ("muscle_length", "muscle_velocity", "muscle_activation", "muscle_force", "muscle_stiffness")
#: per task: joints, plane (world axes), kick joint (ball tasks)
ARMS = {("arm1dof", "stabilise"): (("shoulder",), (0, 2), "shoulder"),
        ("arm2dof", "stabilise"): (("shoulder", "elbow"), (0, 2), "elbow"),
        ("arm2dof", "reach"): (("shoulder", "elbow"), (0, 1), None),
        ("arm2dof", "reach_fh"): (("shoulder", "elbow"), (0, 1), None)}
TIME_LIMIT = {"arm1dof": 0.3, "arm2dof": 0.2, "wrist": 0.03}  # s: episodes end within the rollout
TASK_KWARGS = {"wrist": {"onset": (0.0, 0.02)}}  # the ramp within the episode


def _load(domain, task, kind, environment_kwargs=None):
    return envs.load(domain, task, muscle=kind, muscle_overrides=FAST.get(kind),
                     task_kwargs={"random": 5, "time_limit": TIME_LIMIT[domain], **TASK_KWARGS.get(domain, {})},
                     environment_kwargs=environment_kwargs)


class Reference:
    """The documented step on ``env`` (a twin of the tested environment), from public pieces only."""

    def __init__(self, env, domain, task):
        self.env, self.domain, self.task_name = env, domain, task
        self.physics, self.task = env.physics, env.task
        self.n_sub = int(round(env.control_timestep() / self.physics.timestep()))
        self.step_limit = TIME_LIMIT[domain] / (self.physics.timestep() * self.n_sub)
        self.flat = env._flat_observation
        if domain != "wrist":
            joints, plane, kick_joint = ARMS[(domain, task)]
            self.joints, self.plane, self.kick_joint = list(joints), list(plane), kick_joint
            d0 = mujoco.MjData(self.physics.model.ptr)  # the reference pose qpos0
            mujoco.mj_kinematics(self.physics.model.ptr, d0)
            self.ball_ref = d0.site_xpos[self.physics.model.name2id("ball", "site")][self.plane].copy() \
                if kick_joint else None
        self.reset_next = True

    def reset(self):
        """dm_control's reset: its Physics.reset, the episode's pose (as each task's docstring
        draws it, from the task's RandomState), the muscles' isometric equilibrium, after_reset."""
        self.reset_next, self.count = False, 0
        ph, named, rs = self.physics, self.physics.named, self.task.random
        dm_mujoco.Physics.reset(ph)
        if self.domain == "wrist":
            self.target_torque = float(rs.uniform(0.9, 2.1))
            self.ramp_speed = float((0.65, 1.30, 1.95, 2.60, 3.25)[rs.randint(5)])
            self.onset = float(rs.uniform(0.0, 0.02))
            q_handle = self.target_torque / float(named.model.actuator_gainprm["perturbator"][0])
            named.data.qpos["handle"] = q_handle
            named.data.qpos["wrist"] = q_handle + self.target_torque / float(named.model.tendon_stiffness["hand_handle"])
            named.data.qvel[["handle", "wrist"]] = 0.0
            named.data.act["perturbator"] = 0.0
            named.data.ctrl["perturbator"] = 0.0
            activation = self.target_torque / ph.flexor_torque_per_activation()
        else:
            n = len(self.joints)
            named.data.qpos[self.joints] = named.model.qpos0[self.joints] + rs.uniform(-0.01, 0.01, n)
            if self.kick_joint is not None:
                named.data.qvel[self.joints] = rs.uniform(-0.1, 0.1, n)
                activation = 0.1
            else:
                named.data.qvel[self.joints] = 0.0
                if self.task_name == "reach":
                    dist, ang = rs.uniform(0.30, 0.60), rs.uniform(np.pi / 4, 3 * np.pi / 4)
                    target = (dist * np.cos(ang), dist * np.sin(ang))
                else:
                    target = (-0.2, 0.4525)
                named.model.site_pos["target", self.plane] = np.asarray(target, dtype=np.float64)
                activation = 0.05
        ph.equilibrate_muscles(activation)
        dm_mujoco.Physics.after_reset(ph)
        return dm_env.TimeStep(dm_env.StepType.FIRST, None, None, self._observation())

    def step(self, action):
        if self.reset_next:
            return self.reset()
        ph, named = self.physics, self.physics.named
        ph.simulation.set_excitation(np.clip(np.asarray(action, dtype=np.float64), 0.0, 1.0))
        dt = self.env.control_timestep()
        if self.domain == "wrist":
            t = ph.data.time
            named.data.ctrl["perturbator"] = (self._servo_reference(t + dt) - self._servo_reference(t)) / dt
        elif self.kick_joint is not None:
            hit, dv = self.task.random.uniform(), self.task.random.uniform(-0.1, 0.1)
            if hit < 0.5 * dt:
                named.data.qvel[self.kick_joint] += dv
        with ph.check_invalid_state():
            mujoco.mj_step(ph.model.ptr, ph.data.ptr, self.n_sub)
            mujoco.mj_forward(ph.model.ptr, ph.data.ptr)
        reward, self.terms = self._reward()
        obs = self._observation()
        self.count += 1
        discount = 1.0 if self.count >= self.step_limit else self._termination()
        if discount is not None:
            self.reset_next = True
            return dm_env.TimeStep(dm_env.StepType.LAST, reward, discount, obs)
        return dm_env.TimeStep(dm_env.StepType.MID, reward, 1.0, obs)

    # ---- the task as its docstring specifies it ------------------------------------------------
    def _servo_reference(self, t):
        return -self.ramp_speed * float(np.clip(t - self.onset, 0.0, 0.15 / self.ramp_speed))

    def _interaction_torque(self):
        named = self.physics.named
        return float(named.model.tendon_stiffness["hand_handle"] * named.data.ten_length["hand_handle"]
                     + named.model.tendon_damping["hand_handle"] * named.data.ten_velocity["hand_handle"])

    def _site(self, name):
        return self.physics.named.data.site_xpos[name][self.plane]

    def _target(self):
        return self.physics.named.model.site_pos["target"][self.plane]

    def _observation(self):
        ph, named = self.physics, self.physics.named
        obs = collections.OrderedDict()
        if self.domain == "wrist":
            for key, value in (("wrist_angle", named.data.qpos["wrist"]), ("wrist_velocity", named.data.qvel["wrist"]),
                               ("handle_angle", named.data.qpos["handle"]),
                               ("handle_velocity", named.data.qvel["handle"]),
                               ("interaction_torque", [self._interaction_torque()]),
                               ("target_torque", [self.target_torque])):
                obs[key] = np.array(value, dtype=np.float64)
        else:
            obs["joint_angle"] = named.data.qpos[self.joints].copy()
            obs["joint_velocity"] = named.data.qvel[self.joints].copy()
            if self.kick_joint is not None:
                obs["ball_position"] = self._site("ball").copy()
                obs["target"] = self.ball_ref.copy()
            else:
                obs["hand_position"] = self._site("hand").copy()
                obs["target"] = self._target().copy()
                obs["hand_to_target"] = obs["target"] - obs["hand_position"]
        sim = ph.simulation
        tendons = [b.tendon for b in sim.muscles.muscles]
        obs["muscle_length"] = sim.l_mtc()
        obs["muscle_velocity"] = named.data.ten_velocity[tendons].copy()
        for key, name in (("muscle_activation", "activation"), ("muscle_force", "force"),
                          ("muscle_stiffness", "stiffness")):
            obs[key] = np.array(sim.output(name), dtype=np.float64)
        return control.flatten_observation(obs) if self.flat else obs

    def _reward(self):
        effort = rewards.tolerance(float(np.mean(self.physics.simulation.excitation)), bounds=(0.0, 0.0),
                                   margin=1.0, value_at_margin=0.0, sigmoid="quadratic")
        if self.domain == "wrist":
            err = abs(self._interaction_torque() - self.target_torque)
            raw = {"torque": rewards.tolerance(err, bounds=(0.0, 0.05), margin=0.5, sigmoid="gaussian")}
        elif self.kick_joint is not None:
            d = float(np.linalg.norm(self._site("ball") - self.ball_ref))
            raw = {"upright": rewards.tolerance(d, bounds=(0.0, 0.001), margin=0.05, sigmoid="gaussian")}
        else:
            d = float(np.linalg.norm(self._target() - self._site("hand")))
            raw = {"reach": rewards.tolerance(d, bounds=(0.0, 0.01), margin=0.1, sigmoid="gaussian")}
        raw["effort"] = effort
        terms = {k: float(w * raw[k]) for k, w in self.task.REWARD_WEIGHTS.items()}
        return float(sum(terms.values())), terms

    def _termination(self):
        if self.domain != "wrist" and self.kick_joint is not None and np.linalg.norm(self._site("ball") - self.ball_ref) > 0.15:
            return 0.0
        return None


def _copy(obs):
    return {k: v.copy() for k, v in obs.items()} if isinstance(obs, dict) else obs.copy()


def _same_obs(a, b):
    if isinstance(a, dict):
        assert type(a) is collections.OrderedDict and list(a) == list(b)
        for key in a:
            assert a[key].dtype == np.float64 and a[key].shape == b[key].shape, key
            assert np.array_equal(a[key], b[key]), key
    else:
        assert a.dtype == b.dtype and np.array_equal(a, b)


CASES = [(d, t, k, None) for d, t in envs.ALL_TASKS for k in ("hill_simple", "huxley")]
CASES += [("arm1dof", "stabilise", "hill_srs", {"flat_observation": True}),
          ("arm2dof", "reach", "hill_expanded", {"legacy_step": True}),
          ("wrist", "hold", "huxley_dm", {"n_sub_steps": 7})]


@pytest.mark.parametrize("domain,task,kind,ekw", CASES, ids=[f"{d}-{t}-{k}-{e}" for d, t, k, e in CASES])
def test_steps_equal_the_reference(domain, task, kind, ekw):
    env, twin = _load(domain, task, kind, ekw), _load(domain, task, kind, ekw)
    ref = Reference(twin, domain, task)
    rng = np.random.RandomState(11)
    returned, kinds = [], collections.Counter()
    try:
        for i in range(70):
            action = rng.uniform(-0.2, 1.2, env.action_spec().shape)  # some outside [0, 1]: clipped
            if i % 9 == 4:
                action[0] = 0.0  # an exact 0 and -0 too
                action[-1] = -0.0
            ts = env.reset() if i == 0 else env.step(action)
            rt = ref.reset() if i == 0 else ref.step(action)
            assert ts.step_type == rt.step_type and ts.reward == rt.reward and ts.discount == rt.discount, i
            _same_obs(ts.observation, rt.observation)
            if ts.mid() or ts.last():
                assert env.task.last_reward_terms == ref.terms
            kinds[ts.step_type] += 1
            returned.append((ts.observation, _copy(ts.observation)))
        assert np.array_equal(env.physics.get_state(), twin.physics.get_state())
        assert kinds[dm_env.StepType.FIRST] >= 2  # the rollout crossed an episode end
        # nothing the environment returned was written again by a later step
        for obs, saved in returned:
            _same_obs(obs, saved)
    finally:
        env.close()
        twin.close()


def test_a_physics_warning_raises_or_logs_as_dm_control():
    env = _load("arm2dof", "reach", "hill_simple")
    try:
        env.reset()
        env.step(np.full(6, 0.2))
        env.physics.data.qvel[:] = 1e12  # diverges: MuJoCo warns (bad qacc) and resets the data
        with pytest.raises(control.PhysicsError, match="Physics state is invalid. Warning"):
            env.step(np.full(6, 0.2))
        env.reset()
        env.physics.data.qvel[:] = 1e12
        with env.physics.suppress_physics_errors():
            env.step(np.full(6, 0.2))  # logged, not raised
    finally:
        env.close()


def test_a_task_with_its_own_task_observations_gets_them_copied():
    env = _load("wrist", "hold", "hill_simple")
    try:
        task = env.task

        class Own(type(task)):
            def task_observations(self, physics):
                obs = super().task_observations(physics)
                obs["extra"] = [physics.time()]  # a list: copied into a float64 array
                return obs

        own = Own(random=0)
        own.target_torque = task.target_torque
        obs = own.get_observation(env.physics)
        fast = task.get_observation(env.physics)
        assert list(obs) == list(fast)[:6] + ["extra"] + list(MUSCLE_KEYS)
        for key in fast:
            assert np.array_equal(obs[key], fast[key]) and obs[key].dtype == np.float64
        assert obs["extra"].dtype == np.float64 and obs["extra"].shape == (1,)
    finally:
        env.close()
