"""Pieces shared by the arm domains: a planar-arm ``Physics`` and the ball stabilisation task.

Not a domain itself: :mod:`musclesim.envs.arm1dof` and :mod:`musclesim.envs.arm2dof` use these.
"""

from __future__ import annotations

from typing import ClassVar

import mujoco
import numpy as np

from .base import MusclePhysics
from .rewards import Tolerance, effort_term, norm
from .task import MuscleTask

__all__ = ["ArmPhysics", "BallStabilise"]

_UPRIGHT_TOLERANCE = Tolerance((0.0, 0.001), margin=0.05, sigmoid="gaussian")


class ArmPhysics(MusclePhysics):
    """A planar arm. ``JOINTS``: the actuated hinges, proximal first; ``PLANE``: the two world axes
    (indices into x, y, z) of the plane the arm moves in."""

    JOINTS: ClassVar[tuple[str, ...]] = ()
    PLANE: ClassVar[tuple[int, int]] = (0, 2)
    _ref_cache: dict[str, np.ndarray] | None = None

    def _bind(self, *args) -> None:
        super()._bind(*args)
        # addresses of the named elements, looked up once (dm_control's named indexing costs
        # microseconds per access, several accesses per control step)
        m = self.model.ptr
        jid = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in self.JOINTS]
        self._qadr = np.array([m.jnt_qposadr[j] for j in jid], dtype=np.intp)
        self._vadr = np.array([m.jnt_dofadr[j] for j in jid], dtype=np.intp)
        self._plane = np.array(self.PLANE, dtype=np.intp)
        self._dof = {j: int(m.jnt_dofadr[i]) for j, i in zip(self.JOINTS, jid)}
        self._site_ids = {m.site(i).name: i for i in range(m.nsite)}
        d = self._raw[1]
        self._qpos, self._qvel, self._site_xpos = d.qpos, d.qvel, d.site_xpos
        # flat indices of each site's in-plane coordinates into site_xpos (n_site, 3)
        self._site_flat = {name: np.array([3 * i + a for a in self.PLANE], dtype=np.intp)
                           for name, i in self._site_ids.items()}
        self._site_flat_ij = {name: tuple(idx.tolist()) for name, idx in self._site_flat.items()}
        self._qadr_list, self._vadr_list = self._qadr.tolist(), self._vadr.tolist()

    def joint_angles(self) -> np.ndarray:
        """``qpos`` of :attr:`JOINTS` (rad), shape ``(n_joints,)``."""
        return self._qpos[self._qadr]

    def joint_velocities(self) -> np.ndarray:
        """``qvel`` of :attr:`JOINTS` (rad/s), shape ``(n_joints,)``."""
        return self._qvel[self._vadr]

    def reference_joint_angles(self) -> np.ndarray:
        """``qpos0`` of :attr:`JOINTS` (rad): the model's reference pose."""
        return self.model.ptr.qpos0[self._qadr]

    def set_joint_state(self, angles: np.ndarray | float, velocities: np.ndarray | float) -> None:
        """Set ``qpos`` and ``qvel`` of :attr:`JOINTS` (rad, rad/s; arrays of ``(n_joints,)`` or scalars)."""
        self._qpos[self._qadr] = angles
        self._qvel[self._vadr] = velocities

    def kick(self, joint: str, dv: float) -> None:
        """Add ``dv`` (rad/s) to the velocity of ``joint``."""
        self._qvel[self._dof[joint]] += dv

    def site_position(self, site: str) -> np.ndarray:
        """Position (m) of ``site`` in the arm's plane, shape ``(2,)``."""
        return self._site_xpos.take(self._site_flat[site])

    def site_coordinates(self, site: str) -> tuple[float, float]:
        """:meth:`site_position` as two floats."""
        xpos, (i, j) = self._site_xpos, self._site_flat_ij[site]
        return (xpos.item(i), xpos.item(j))

    def joint_state_values(self) -> list[float]:
        """:meth:`joint_angles` then :meth:`joint_velocities`, as floats."""
        qpos, qvel = self._qpos, self._qvel
        return [qpos.item(i) for i in self._qadr_list] + [qvel.item(i) for i in self._vadr_list]

    def site_reference_position(self, site: str) -> np.ndarray:
        """Where ``site`` is at the model's reference pose ``qpos0`` (the drawn pose), shape ``(2,)``."""
        return self._site_reference(site).copy()

    def _site_reference(self, site: str) -> np.ndarray:
        """:meth:`site_reference_position` itself (computed once; not to be modified)."""
        cache = self._ref_cache
        if cache is None:
            d = mujoco.MjData(self.model.ptr)  # qpos = qpos0; kinematics only, never stepped
            mujoco.mj_kinematics(self.model.ptr, d)
            cache = self._ref_cache = {self.model.id2name(i, "site"): d.site_xpos[i][list(self.PLANE)].copy()
                                       for i in range(self.model.nsite)}
        return cache[site]


class BallStabilise(MuscleTask):
    """Keep a ball-carrying arm upright (its reference pose) through random angular-velocity kicks.

    Episode start: every joint at its upright angle plus ``U(-start_angle, start_angle)`` rad, every
    joint velocity ``U(-kick, kick)`` rad/s, muscles at the isometric equilibrium there with
    ``initial_activation``. During the episode, at each control step with probability
    ``kick_rate * control_timestep``, the velocity of ``kick_joint`` (the joint carrying the ball)
    changes by ``U(-kick, kick)`` rad/s.

    Reward (each term in [0, 1], weights sum to 1): ``upright`` (0.8) = ``tolerance(d, bounds=(0,
    0.001 m), margin=0.05 m, gaussian)`` of the ball's distance d from its upright position (1 mm:
    the thesis's stability criterion, §2.4); ``effort`` (0.2) = ``1 - mean(excitation)**2``.
    Termination (discount 0): the ball is more than ``fall_distance`` (m) from upright.
    """

    REWARD_WEIGHTS = {"upright": 0.8, "effort": 0.2}

    def __init__(self, *, kick_joint: str, start_angle: float = 0.01, kick: float = 0.1, kick_rate: float = 0.5,
                 fall_distance: float = 0.15, initial_activation: float = 0.1, random=None):
        super().__init__(random=random, initial_activation=initial_activation)
        for name, val in (("start_angle", start_angle), ("kick", kick), ("kick_rate", kick_rate)):
            if not val >= 0:
                raise ValueError(f"{name} = {val!r}: must be >= 0")
        if not fall_distance > 0:
            raise ValueError(f"fall_distance = {fall_distance!r} m: must be > 0")
        self._kick_joint = kick_joint
        self._start_angle = float(start_angle)
        self._kick = float(kick)
        self._kick_rate = float(kick_rate)
        self._fall = float(fall_distance)
        self.control_timestep = 0.01  # set by make_environment from the environment
        self._distance: tuple | None = None  # (physics, ball position, its distance)

    def initialize_pose(self, physics: ArmPhysics) -> None:
        """Random start angles around upright and a random kick of every joint's velocity."""
        n = len(physics.JOINTS)
        angles = physics.reference_joint_angles() + self.random.uniform(-self._start_angle, self._start_angle, n)
        physics.set_joint_state(angles, self.random.uniform(-self._kick, self._kick, n))

    def before_physics(self, physics: ArmPhysics) -> None:
        # one draw per control step whatever happens, so the RNG stream does not depend on the policy
        hit, dv = self.random.uniform(), self.random.uniform(-self._kick, self._kick)
        if hit < self._kick_rate * self.control_timestep:
            physics.kick(self._kick_joint, dv)

    def ball_offset(self, physics: ArmPhysics) -> np.ndarray:
        """The ball site's displacement from its upright position (m, in the arm's plane)."""
        return physics.site_position("ball") - physics._site_reference("ball")

    def ball_distance(self, physics: ArmPhysics) -> float:
        """``norm(ball_offset)`` (m); the reward and the termination of a step read it from the
        same ball position, so it is kept for that position (it depends on nothing else)."""
        key = physics.site_coordinates("ball")
        cached = self._distance
        if cached is not None and cached[0] is physics and cached[1] == key:
            return cached[2]
        d = norm(self.ball_offset(physics))
        self._distance = (physics, key, d)
        return d

    def task_observation_sizes(self, physics: ArmPhysics) -> tuple[tuple[str, int], ...]:
        """Joint angles and velocities (one per joint), the ball's position and its upright position (2 each)."""
        n = len(physics.JOINTS)
        return (("joint_angle", n), ("joint_velocity", n), ("ball_position", 2), ("target", 2))

    def task_observation_values(self, physics: ArmPhysics) -> list[float]:
        return [*physics.joint_state_values(), *physics.site_coordinates("ball"),
                *physics._site_reference("ball").tolist()]

    def reward_terms(self, physics: ArmPhysics) -> dict[str, float]:
        """``upright`` (1 within 1 mm of upright, the thesis's criterion; gaussian margin 5 cm) and ``effort``."""
        upright = _UPRIGHT_TOLERANCE(self.ball_distance(physics))
        return {"upright": upright, "effort": effort_term(physics)}

    def get_termination(self, physics: ArmPhysics):
        if self.ball_distance(physics) > self._fall:
            return 0.0
        return None
