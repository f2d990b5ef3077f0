"""Domain ``arm2dof``: upper and lower arm, six muscles (thesis Exp 2b and Exp 3).

Models (through ``musclesim.resources``; physics step 0.25 ms, RK4; control step 10 ms = 40 physics
steps):

* ``stabilise`` — ``models/arm_2dof_ball.xml``: the arm upright in the x-z plane with a ball at the
  hand, gravity -z; keep the ball upright through random angular-velocity kicks of the elbow (the
  joint that carries the ball), :class:`musclesim.envs.arms.BallStabilise`. Episodes of 5 s.
* ``reach`` — ``models/arm_2dof_reach.xml``: the same arm in the horizontal x-y plane, no gravity;
  bring the hand to a target drawn uniformly at distance 0.30-0.60 m from the shoulder and
  direction 45-135 deg from +x (y = forward), :class:`Reach`. Episodes of 1 s.
* ``reach_fh`` — the same with the fixed target :data:`FH_TARGET`, a Flash & Hogan style 0.2 m
  lateral point-to-point reach from the model's start pose (hand at (0, 0.4525) m). **Gap**: the
  seed does not give Flash & Hogan's (1985) start and end points; this pair is our choice.

The reach model gets one visual-only site ``target`` (no mass, no collision, MJCF group 2) added
through ``MjSpec`` before compilation; every physical value is the shipped model's.

Action (``BoundedArray`` (6,), float64, [0, 1], clipped): excitation of

===== ====== ============================= ============================================
index muscle actuator (MJCF)               role (thesis table A.2)
===== ====== ============================= ============================================
0     m1     ``m1_shoulder_flexor``        shoulder flexor, r = 0.03 m
1     m2     ``m2_shoulder_extensor``      shoulder extensor
2     m3     ``m3_elbow_flexor``           elbow flexor, r = 0.03 m
3     m4     ``m4_elbow_extensor``         elbow extensor
4     m5     ``m5_biarticular_flexor``     bi-articular flexor, r = 0.025 / 0.04 m
5     m6     ``m6_biarticular_extensor``   bi-articular extensor
===== ====== ============================= ============================================

Observations (all float64; ``stabilise`` / ``reach`` rows marked):

===================== ===== ====== ===========================================================
key                   shape unit   what (MJCF element)
===================== ===== ====== ===========================================================
``joint_angle``       (2,)  rad    ``qpos`` of ``shoulder`` (absolute), ``elbow`` (relative)
``joint_velocity``    (2,)  rad/s  ``qvel`` of ``shoulder``, ``elbow``
``ball_position``     (2,)  m      stabilise: site ``ball``, (x, z) from the shoulder
``target``            (2,)  m      stabilise: the ball's upright position; reach: site ``target``
``hand_position``     (2,)  m      reach: site ``hand``, (x, y) from the shoulder
``hand_to_target``    (2,)  m      reach: target - hand
``muscle_length``     (6,)  m      l_MTC (thesis eq. 2.4)
``muscle_velocity``   (6,)  m/s    v_MTC, positive = lengthening
``muscle_activation`` (6,)  1      activation, 0-1
``muscle_force``      (6,)  N      MTC tension (positive = pulling)
``muscle_stiffness``  (6,)  N/m    CE stiffness dF_CE/dl_CE (Huxley: short-range stiffness)
===================== ===== ====== ===========================================================

Reach reward (terms in [0, 1], weights sum to 1): ``reach`` (0.8) = ``tolerance(|target - hand|,
bounds=(0, 0.01 m), margin=0.1 m, gaussian)``, ``effort`` (0.2) = ``1 - mean(excitation)**2``.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import mujoco
import numpy as np
from dm_control.rl import control
from dm_control.utils import containers

from .arms import ArmPhysics, BallStabilise
from .base import MuscleKind
from .rewards import Tolerance, effort_term, norm
from .task import MuscleTask, make_environment

_STABILISE_MODEL = "arm_2dof_ball"
_REACH_MODEL = "arm_2dof_reach"
_STABILISE_TIME_LIMIT = 5.0   # s
_REACH_TIME_LIMIT = 1.0       # s (the thesis reach lasts 0.35 s; the rest is holding)
_CONTROL_TIMESTEP = 0.01      # s

#: fixed target (x, y) m of ``reach_fh`` (gap: our choice, see the module docstring)
FH_TARGET = (-0.2, 0.4525)
#: random targets: distance (m) and direction (rad from +x) ranges, from the shoulder
TARGET_DISTANCE = (0.30, 0.60)
TARGET_DIRECTION = (np.pi / 4, 3 * np.pi / 4)

SUITE = containers.TaggedTasks()

_REACH_TOLERANCE = Tolerance((0.0, 0.01), margin=0.1, sigmoid="gaussian")


class Physics(ArmPhysics):
    """The 2-DoF ball arm (Exp 2b): joints [shoulder, elbow], plane x-z."""

    JOINTS = ("shoulder", "elbow")
    PLANE = (0, 2)


class ReachPhysics(ArmPhysics):
    """The 2-DoF reach arm (Exp 3): joints [shoulder, elbow], horizontal plane x-y."""

    JOINTS = ("shoulder", "elbow")
    PLANE = (0, 1)

    def hand_position(self) -> np.ndarray:
        """The hand site's (x, y) (m)."""
        return self.site_position("hand")

    def target_position(self) -> np.ndarray:
        """The target site's (x, y) (m); it is a worldbody site, so its ``site_pos`` is its position."""
        return self._raw[0].site_pos.take(self._site_flat["target"])

    def target_coordinates(self) -> tuple[float, float]:
        """:meth:`target_position` as two floats."""
        pos, (i, j) = self._raw[0].site_pos, self._site_flat_ij["target"]
        return (pos.item(i), pos.item(j))

    def set_target(self, xy: Sequence[float]) -> None:
        """Move the target site to ``xy`` (m, in the arm's plane)."""
        self._raw[0].site_pos[self._site_ids["target"], self._plane] = np.asarray(xy, dtype=np.float64)


def _add_target_site(spec: mujoco.MjSpec) -> None:
    # visual only: a site has no mass and never collides; group 2 like dm_control's markers
    # green: distinct from every colour of the muscles' grey-to-red activation map
    spec.worldbody.add_site(name="target", pos=[FH_TARGET[0], FH_TARGET[1], 0.0], size=[0.02, 0.0, 0.0],
                            rgba=[0.1, 0.7, 0.2, 0.6], group=2)


class Reach(MuscleTask):
    """Bring the hand to a target and hold it there.

    Args:
        target: fixed (x, y) target (m), or None for a random target per episode.
        start_angle: each joint starts at its reference angle + ``U(-start_angle, start_angle)`` rad.
        initial_activation: muscles start at the isometric equilibrium with this activation (0.05,
            the lowest excitation of the thesis's feedback law, eq. 2.48).
    """

    REWARD_WEIGHTS = {"reach": 0.8, "effort": 0.2}

    def __init__(self, *, target: Sequence[float] | None = None, start_angle: float = 0.01,
                 initial_activation: float = 0.05, random=None):
        super().__init__(random=random, initial_activation=initial_activation)
        if not start_angle >= 0:
            raise ValueError(f"start_angle = {start_angle!r}: must be >= 0")
        if target is not None:
            target = tuple(float(v) for v in target)
            if len(target) != 2 or not 0.05 < float(np.hypot(*target)) < 0.64:
                raise ValueError(f"target = {target!r}: must be (x, y) in m at 0.05-0.64 m from the shoulder "
                                 f"(the arm is 2 x 0.32 m)")
        self._target = target
        self._start_angle = float(start_angle)

    def initialize_pose(self, physics: ReachPhysics) -> None:
        """Random start angles around the reference pose, at rest; a random (or the fixed) target."""
        n = len(physics.JOINTS)
        physics.set_joint_state(physics.reference_joint_angles()
                                + self.random.uniform(-self._start_angle, self._start_angle, n), 0.0)
        if self._target is None:
            dist = self.random.uniform(*TARGET_DISTANCE)
            ang = self.random.uniform(*TARGET_DIRECTION)
            physics.set_target((dist * np.cos(ang), dist * np.sin(ang)))
        else:
            physics.set_target(self._target)

    def task_observation_sizes(self, physics: ReachPhysics) -> tuple[tuple[str, int], ...]:
        """Joint angles and velocities (one per joint), hand and target positions and their difference (2 each)."""
        n = len(physics.JOINTS)
        return (("joint_angle", n), ("joint_velocity", n), ("hand_position", 2), ("target", 2), ("hand_to_target", 2))

    def task_observation_values(self, physics: ReachPhysics) -> list[float]:
        hx, hy = physics.site_coordinates("hand")
        tx, ty = physics.target_coordinates()
        return [*physics.joint_state_values(), hx, hy, tx, ty, tx - hx, ty - hy]

    def reward_terms(self, physics: ReachPhysics) -> dict[str, float]:
        """``reach`` (1 within 1 cm of the target, gaussian margin 10 cm) and ``effort``."""
        d = norm(physics.target_position() - physics.hand_position())
        reach = _REACH_TOLERANCE(d)
        return {"reach": reach, "effort": effort_term(physics)}


@SUITE.add("benchmarking")
def stabilise(time_limit: float = _STABILISE_TIME_LIMIT, random=None, muscle: MuscleKind = "huxley",
              muscle_overrides: Mapping[str, Mapping[str, Any]] | None = None,
              environment_kwargs: Mapping[str, Any] | None = None, **task_kwargs) -> control.Environment:
    """Keep the ball upright (Exp 2b arm); ``task_kwargs`` go to :class:`BallStabilise`."""
    physics = Physics.load(_STABILISE_MODEL, muscle=muscle, muscle_overrides=muscle_overrides)
    task = BallStabilise(kick_joint="elbow", random=random, **task_kwargs)
    return make_environment(physics, task, time_limit=time_limit, control_timestep=_CONTROL_TIMESTEP,
                            environment_kwargs=environment_kwargs)


def _reach_env(target, time_limit, random, muscle, muscle_overrides, environment_kwargs, task_kwargs):
    physics = ReachPhysics.load(_REACH_MODEL, muscle=muscle, muscle_overrides=muscle_overrides,
                                edit=_add_target_site)
    task = Reach(target=target, random=random, **task_kwargs)
    return make_environment(physics, task, time_limit=time_limit, control_timestep=_CONTROL_TIMESTEP,
                            environment_kwargs=environment_kwargs)


@SUITE.add("benchmarking")
def reach(time_limit: float = _REACH_TIME_LIMIT, random=None, muscle: MuscleKind = "huxley",
          muscle_overrides: Mapping[str, Mapping[str, Any]] | None = None,
          environment_kwargs: Mapping[str, Any] | None = None, target: Sequence[float] | None = None,
          **task_kwargs) -> control.Environment:
    """Reach a random target per episode (or ``target`` (x, y) m); ``task_kwargs`` go to :class:`Reach`."""
    return _reach_env(target, time_limit, random, muscle, muscle_overrides, environment_kwargs, task_kwargs)


@SUITE.add("benchmarking")
def reach_fh(time_limit: float = _REACH_TIME_LIMIT, random=None, muscle: MuscleKind = "huxley",
             muscle_overrides: Mapping[str, Mapping[str, Any]] | None = None,
             environment_kwargs: Mapping[str, Any] | None = None, **task_kwargs) -> control.Environment:
    """Reach the fixed target :data:`FH_TARGET`; ``task_kwargs`` go to :class:`Reach`."""
    if "target" in task_kwargs:
        raise ValueError("reach_fh has the fixed target FH_TARGET; for another fixed target use task 'reach' "
                         "with task_kwargs={'target': (x, y)}")
    return _reach_env(FH_TARGET, time_limit, random, muscle, muscle_overrides, environment_kwargs, task_kwargs)
