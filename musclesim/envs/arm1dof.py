"""Domain ``arm1dof``: one upright segment carrying a ball, two antagonist muscles (thesis Exp 2a).

Model: ``models/arm_1dof_ball.xml`` (+ ``.muscles.toml``), through ``musclesim.resources``; the arm
moves in the x-z plane, gravity -z, physics step 0.25 ms (RK4). Control step 10 ms (40 physics
steps), episodes of 5 s.

Task ``stabilise``: keep the ball upright through random angular-velocity kicks
(:class:`musclesim.envs.arms.BallStabilise`).

Action (``BoundedArray`` (2,), float64, [0, 1], clipped): excitation of

===== ======= ===================== ==============================================
index muscle  actuator (MJCF)       role
===== ======= ===================== ==============================================
0     m1      ``m1_flexor``         flexor (shortens as the shoulder angle grows)
1     m2      ``m2_extensor``       extensor
===== ======= ===================== ==============================================

Observations (all float64):

===================== ===== ====== =========================================================
key                   shape unit   what (MJCF element)
===================== ===== ====== =========================================================
``joint_angle``       (1,)  rad    ``qpos`` of hinge ``shoulder`` (absolute; pi/2 = upright)
``joint_velocity``    (1,)  rad/s  ``qvel`` of ``shoulder``
``ball_position``     (2,)  m      site ``ball``, (x, z) from the shoulder
``target``            (2,)  m      the ball's upright position (0, 0.32)
``muscle_length``     (2,)  m      l_MTC of m1, m2 (thesis eq. 2.4)
``muscle_velocity``   (2,)  m/s    v_MTC, positive = lengthening
``muscle_activation`` (2,)  1      activation, 0-1
``muscle_force``      (2,)  N      MTC tension (positive = pulling)
``muscle_stiffness``  (2,)  N/m    CE stiffness dF_CE/dl_CE (Huxley: short-range stiffness)
===================== ===== ====== =========================================================

The ball's own free hinge ``ball_spin`` does not couple to the arm and is not observed.
"""

from __future__ import annotations

from typing import Any, Mapping

from dm_control.rl import control
from dm_control.utils import containers

from .arms import ArmPhysics, BallStabilise
from .base import MuscleKind
from .task import make_environment

_MODEL = "arm_1dof_ball"
_DEFAULT_TIME_LIMIT = 5.0    # s
_CONTROL_TIMESTEP = 0.01     # s (40 physics steps of 0.25 ms)

SUITE = containers.TaggedTasks()


class Physics(ArmPhysics):
    """The 1-DoF ball arm: :meth:`joint_angles` = [shoulder], plane x-z."""

    JOINTS = ("shoulder",)
    PLANE = (0, 2)


@SUITE.add("benchmarking")
def stabilise(time_limit: float = _DEFAULT_TIME_LIMIT, random=None, muscle: MuscleKind = "huxley",
              muscle_overrides: Mapping[str, Mapping[str, Any]] | None = None,
              environment_kwargs: Mapping[str, Any] | None = None, **task_kwargs) -> control.Environment:
    """Keep the ball upright; ``task_kwargs`` go to :class:`BallStabilise` (kick, kick_rate, ...)."""
    physics = Physics.load(_MODEL, muscle=muscle, muscle_overrides=muscle_overrides)
    task = BallStabilise(kick_joint="shoulder", random=random, **task_kwargs)
    return make_environment(physics, task, time_limit=time_limit, control_timestep=_CONTROL_TIMESTEP,
                            environment_kwargs=environment_kwargs)
