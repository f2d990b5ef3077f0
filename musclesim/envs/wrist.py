"""Domain ``wrist``: the Vardy et al. wrist set-up, one lumped wrist flexor against a perturbator.

Model: ``models/wrist_perturbator.xml`` (+ ``.muscles.toml``) through ``musclesim.resources``: a
stiff position servo (perturbator) turns a handle, the hand is coupled to the handle by a torsional
spring-damper (hand-handle interaction), the lumped flexor acts on the wrist. Physics step 0.1 ms
(RK4); control step 2 ms (20 physics steps); episodes of 1 s.

Task ``hold``: exert a target flexion torque on the handle and keep it through a ramp-and-hold
extension of the handle (Vardy's protocol: 0.15 rad at 0.65-3.25 rad/s). Episode start: target
torque drawn from ``U(*target_torque)`` (default 0.9-2.1 N m, the range of Vardy's
initial torques 0.9, 1.5, 2.1 N m), the hand and handle at
the static equilibrium of that torque (handle at ``T/kp``, wrist at ``T/kp + T/k`` with the servo
gain kp and the interaction stiffness k read from the MJCF), the muscle at its isometric
equilibrium with activation ``T / (F_max r)`` (the activation that holds T: the lumped flexor has
no force-length relation and no parallel element). The ramp speed is drawn from ``ramp_speeds``,
its onset from ``U(onset)`` s.

The perturbator's ``ctrl`` is its reference velocity (the servo integrates it). The task sets it
once per control step to the mean reference velocity over that step, so the reference is exact
at every control step and piecewise linear in between.

Action (``BoundedArray`` (1,), float64, [0, 1], clipped): excitation of muscle ``wrist_flexor``
(actuator ``wrist_flexor``).

Observations (all float64):

======================= ===== ====== ========================================================
key                     shape unit   what (MJCF element)
======================= ===== ====== ========================================================
``wrist_angle``         (1,)  rad    ``qpos`` of hinge ``wrist`` (+ = flexion)
``wrist_velocity``      (1,)  rad/s  ``qvel`` of ``wrist``
``handle_angle``        (1,)  rad    ``qpos`` of hinge ``handle``
``handle_velocity``     (1,)  rad/s  ``qvel`` of ``handle``
``interaction_torque``  (1,)  N m    flexion torque of the hand on the handle, k (q_w - q_h) +
                                     b (dq_w - dq_h) of tendon ``hand_handle``
``target_torque``       (1,)  N m    the torque to hold
``muscle_length``       (1,)  m      l_MTC of the flexor
``muscle_velocity``     (1,)  m/s    v_MTC, positive = lengthening
``muscle_activation``   (1,)  1      activation, 0-1
``muscle_force``        (1,)  N      MTC tension
``muscle_stiffness``    (1,)  N/m    CE stiffness dF_CE/dl_CE (Huxley: short-range stiffness)
======================= ===== ====== ========================================================

Reward (terms in [0, 1], weights sum to 1): ``torque`` (0.8) = ``tolerance(|T - T_target|,
bounds=(0, 0.05 N m), margin=0.5 N m, gaussian)``, ``effort`` (0.2) = ``1 - excitation**2``.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import mujoco
import numpy as np
from dm_control.rl import control
from dm_control.utils import containers

from .base import MuscleKind, MusclePhysics
from .rewards import Tolerance, effort_term
from .task import MuscleTask, make_environment

_MODEL = "wrist_perturbator"
_DEFAULT_TIME_LIMIT = 1.0   # s
_CONTROL_TIMESTEP = 0.002   # s (20 physics steps of 0.1 ms)

#: Vardy et al.: range of the initial flexion torques (N m), ramp speeds (rad/s), ramp amplitude (rad)
TARGET_TORQUE = (0.9, 2.1)
RAMP_SPEEDS = (0.65, 1.30, 1.95, 2.60, 3.25)
RAMP_AMPLITUDE = 0.15

SUITE = containers.TaggedTasks()

_TORQUE_TOLERANCE = Tolerance((0.0, 0.05), margin=0.5, sigmoid="gaussian")

_OBSERVATION_SIZES = tuple((key, 1) for key in ("wrist_angle", "wrist_velocity", "handle_angle", "handle_velocity",
                                                "interaction_torque", "target_torque"))


class Physics(MusclePhysics):
    """The wrist set-up; accessors of the wrist, the handle, the servo and the interaction torque."""

    def _bind(self, *args) -> None:
        super()._bind(*args)
        # addresses of the named elements, looked up once (dm_control's named indexing costs
        # microseconds per access, a dozen accesses per control step)
        m, d = self._raw
        ids = {name: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name) for name in ("wrist", "handle")}
        self._jq = {k: int(m.jnt_qposadr[j]) for k, j in ids.items()}
        self._jv = {k: int(m.jnt_dofadr[j]) for k, j in ids.items()}
        self._tid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_TENDON, "hand_handle")
        self._aid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, "perturbator")
        self._d = d
        # wrist angle, wrist velocity, handle angle, handle velocity: their indices into qpos, qvel
        self._joint_state_at = (d.qpos, d.qvel, self._jq["wrist"], self._jv["wrist"], self._jq["handle"],
                                self._jv["handle"])
        self._spring = (m.tendon_stiffness, m.tendon_damping, d.ten_length, d.ten_velocity)
        self._act = int(m.actuator_actadr[self._aid])  # the servo's integrator state in act

    def wrist_angle(self) -> float:
        """``qpos`` of the wrist (rad, + = flexion)."""
        return float(self._d.qpos[self._jq["wrist"]])

    def wrist_velocity(self) -> float:
        """``qvel`` of the wrist (rad/s)."""
        return float(self._d.qvel[self._jv["wrist"]])

    def handle_angle(self) -> float:
        """``qpos`` of the handle (rad)."""
        return float(self._d.qpos[self._jq["handle"]])

    def handle_velocity(self) -> float:
        """``qvel`` of the handle (rad/s)."""
        return float(self._d.qvel[self._jv["handle"]])

    def servo_reference(self) -> float:
        """The perturbator's reference angle (rad): its integrator state ``act``."""
        return float(self._d.act[self._act])

    def interaction_stiffness(self) -> float:
        """k of the hand-handle spring (N m/rad), from the MJCF tendon ``hand_handle``."""
        return float(self._raw[0].tendon_stiffness[self._tid])

    def servo_stiffness(self) -> float:
        """kp of the perturbator (N m/rad), from the MJCF actuator ``perturbator``."""
        return float(self._raw[0].actuator_gainprm[self._aid, 0])

    def joint_state(self) -> tuple[float, float, float, float]:
        """(:meth:`wrist_angle`, :meth:`wrist_velocity`, :meth:`handle_angle`, :meth:`handle_velocity`)."""
        qpos, qvel, qw, vw, qh, vh = self._joint_state_at
        return (qpos.item(qw), qvel.item(vw), qpos.item(qh), qvel.item(vh))

    def interaction_torque(self) -> float:
        """Flexion torque (N m) the hand exerts on the handle through the spring-damper."""
        k, b, length, velocity = self._spring
        t = self._tid
        return k.item(t) * length.item(t) + b.item(t) * velocity.item(t)

    def flexor_torque_per_activation(self) -> float:
        """F_max * r (N m): the isometric flexion torque of the flexor at activation 1."""
        b = self.simulation.muscles.muscles[0]
        return float(b.muscle.params.f_max * abs(b.moment_arms["wrist"]))

    def set_pose(self, wrist: float, handle: float, servo_reference: float) -> None:
        """Wrist and handle angles (rad), both at rest, and the servo's reference angle (rad)."""
        d = self._d
        d.qpos[self._jq["handle"]] = handle
        d.qpos[self._jq["wrist"]] = wrist
        d.qvel[self._jv["handle"]] = d.qvel[self._jv["wrist"]] = 0.0
        d.act[self._act] = servo_reference

    def set_servo_velocity(self, velocity: float) -> None:
        """The perturbator's reference velocity (rad/s), its ``ctrl``."""
        self._d.ctrl[self._aid] = velocity


class Hold(MuscleTask):
    """Hold a target torque through a ramp-and-hold extension of the handle.

    Args:
        target_torque: the target is drawn from ``U(lo, hi)`` (N m, flexion).
        ramp_speeds: the ramp speed is drawn from these (rad/s).
        amplitude: ramp amplitude (rad, extension).
        onset: the ramp starts at ``U(*onset)`` s.
    """

    REWARD_WEIGHTS = {"torque": 0.8, "effort": 0.2}

    def __init__(self, *, target_torque: tuple[float, float] = TARGET_TORQUE,
                 ramp_speeds: Sequence[float] = RAMP_SPEEDS, amplitude: float = RAMP_AMPLITUDE,
                 onset: tuple[float, float] = (0.1, 0.3), random=None):
        super().__init__(random=random, initial_activation=0.0)
        self._torque_range = (float(target_torque[0]), float(target_torque[1]))
        self._speeds = tuple(float(v) for v in ramp_speeds)
        if not 0 <= self._torque_range[0] <= self._torque_range[1]:
            raise ValueError(f"target_torque = {target_torque!r} N m: must be (lo, hi) with 0 <= lo <= hi")
        if not self._speeds or not all(v > 0 for v in self._speeds):
            raise ValueError(f"ramp_speeds = {ramp_speeds!r}: give one or more values > 0 rad/s")
        if not amplitude >= 0:
            raise ValueError(f"amplitude = {amplitude!r} rad: must be >= 0")
        if not 0 <= onset[0] <= onset[1]:
            raise ValueError(f"onset = {onset!r} s: must be (lo, hi) with 0 <= lo <= hi")
        self._amplitude = float(amplitude)
        self._onset_range = (float(onset[0]), float(onset[1]))
        self.target_torque = self._torque_range[0]
        self.ramp_speed = self._speeds[0]
        self.onset = self._onset_range[0]
        self.control_timestep = _CONTROL_TIMESTEP  # set by make_environment from the environment

    def initialize_pose(self, physics: Physics) -> None:
        """Random target torque, ramp speed and onset; the handle and wrist at the static equilibrium that holds the target torque."""
        self.target_torque = float(self.random.uniform(*self._torque_range))
        self.ramp_speed = float(self._speeds[self.random.randint(len(self._speeds))])
        self.onset = float(self.random.uniform(*self._onset_range))
        t = self.target_torque
        q_handle = t / physics.servo_stiffness()
        physics.set_pose(wrist=q_handle + t / physics.interaction_stiffness(), handle=q_handle, servo_reference=0.0)
        physics.set_servo_velocity(0.0)

    def initial_activation(self, physics: Physics) -> float:
        """The flexor activation that holds the target torque (a ``ValueError`` if it needs more than 1)."""
        a = self.target_torque / physics.flexor_torque_per_activation()
        if a > 1.0:
            raise ValueError(f"target torque {self.target_torque} N m needs activation {a:.3g} > 1")
        return a

    def reference(self, t: float) -> float:
        """Servo reference angle (rad) at time ``t`` (s): 0, a ramp of -speed, then -amplitude."""
        dur = self._amplitude / self.ramp_speed
        x = t - self.onset
        # np.clip(x, 0.0, dur) on scalars, its comparisons exactly (max then min; -0.0 becomes 0.0)
        x = x if x > 0.0 else 0.0
        x = x if x < dur else dur
        return -self.ramp_speed * x

    def before_physics(self, physics: Physics) -> None:
        t, dt = physics.time(), self.control_timestep
        physics.set_servo_velocity((self.reference(t + dt) - self.reference(t)) / dt)

    def task_observation_sizes(self, physics: Physics) -> tuple[tuple[str, int], ...]:
        """Wrist and handle angles and velocities, the interaction torque and the target torque, one value each."""
        return _OBSERVATION_SIZES

    def task_observation_values(self, physics: Physics) -> list[float]:
        return [*physics.joint_state(), physics.interaction_torque(), self.target_torque]

    def reward_terms(self, physics: Physics) -> dict[str, float]:
        """``torque`` (1 within 0.05 N m of the target, gaussian margin 0.5 N m) and ``effort``."""
        err = abs(physics.interaction_torque() - self.target_torque)
        torque = _TORQUE_TOLERANCE(err)
        return {"torque": torque, "effort": effort_term(physics)}


@SUITE.add("benchmarking")
def hold(time_limit: float = _DEFAULT_TIME_LIMIT, random=None, muscle: MuscleKind = "huxley",
         muscle_overrides: Mapping[str, Mapping[str, Any]] | None = None,
         environment_kwargs: Mapping[str, Any] | None = None, **task_kwargs) -> control.Environment:
    """Hold a target torque through a ramp-and-hold perturbation; ``task_kwargs`` go to :class:`Hold`."""
    physics = Physics.load(_MODEL, muscle=muscle, muscle_overrides=muscle_overrides)
    task = Hold(random=random, **task_kwargs)
    return make_environment(physics, task, time_limit=time_limit, control_timestep=_CONTROL_TIMESTEP,
                            environment_kwargs=environment_kwargs)
