"""Experiment 3 building blocks: the minimum-jerk reach, the arm's kinematics, the per-muscle feedback
law and the two trajectory costs.

Everything here is plain NumPy and independent of MuJoCo, so that each piece can be checked against
a closed form (tests/test_exp3.py). Conventions are those of ``models/arm_2dof_reach.xml``
(docs/coupling.md): the arm moves in the x-y plane, ``q = (q_shoulder, q_elbow)`` with q_shoulder
the upper arm's angle from +x (thesis α1) and q_elbow the *relative* elbow angle (α2 − α1, 0 =
straight, > 0 = flexed counter-clockwise). Lengths in m, angles in rad, times in s.

Sources: [FH] Flash & Hogan 1985, J. Neurosci. 5:1688-1703 (minimum-jerk hand trajectory, eq. 2 and
appendix); [T] Gründemann thesis §2.5 (eq. 2.47-2.49).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


__all__ = ["min_jerk", "PlanarArm", "Reference", "reference", "feedback", "radial_cost", "euclidean_cost",
           "integrate"]


# ---- minimum-jerk point-to-point movement ([FH] eq. 2 / appendix A) -----------------------------------
def min_jerk(t: np.ndarray, p0: np.ndarray, p1: np.ndarray, duration: float
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position, velocity and acceleration of the minimum-jerk move from ``p0`` to ``p1``.

    ``p(t) = p0 + (p1 − p0)·s(τ)``, ``τ = t / duration`` clipped to [0, 1],
    ``s = 10τ³ − 15τ⁴ + 6τ⁵`` ([FH] eq. 2 with zero velocity and acceleration at both ends).
    ``t`` (n,) s; ``p0``, ``p1`` (k,) m. Returns three ``(n, k)`` arrays (m, m/s, m/s²); before 0 and
    after ``duration`` the hand rests at ``p0`` / ``p1``. The peak speed is ``1.875·|p1 − p0| / duration``
    at ``τ = 1/2``.
    """
    if not duration > 0:
        raise ValueError(f"duration = {duration!r} s: must be > 0")
    t = np.asarray(t, dtype=float)
    p0 = np.asarray(p0, dtype=float)
    dp = np.asarray(p1, dtype=float) - p0
    tau = np.clip(t / duration, 0.0, 1.0)[:, None]
    inside = ((t >= 0) & (t <= duration))[:, None]
    s = tau ** 3 * (10.0 - 15.0 * tau + 6.0 * tau ** 2)
    ds = 30.0 * tau ** 2 * (1.0 - tau) ** 2 / duration
    dds = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / duration ** 2
    return p0 + dp * s, np.where(inside, dp * ds, 0.0), np.where(inside, dp * dds, 0.0)


# ---- kinematics of the two-link planar arm --------------------------------------------------------
@dataclass(frozen=True)
class PlanarArm:
    """Two links in the x-y plane: shoulder at ``origin`` (m), upper arm ``l1``, lower arm ``l2`` (m).

    Read the numbers from the compiled model (:meth:`from_model`), not from here."""

    l1: float
    l2: float
    origin: tuple[float, float] = (0.0, 0.0)

    @classmethod
    def from_model(cls, model, *, elbow_body: str = "lower_arm", hand_site: str = "hand",
                   shoulder_body: str = "upper_arm") -> "PlanarArm":
        """Link lengths from an ``arm_2dof_reach``-like MjModel: ``|pos|`` of the lower-arm body in the
        upper arm's frame and ``|pos|`` of the hand site in the lower arm's frame."""
        # MuJoCo's named accessors raise KeyError naming the valid names
        sid = model.site(hand_site).id
        sh, el = model.body(shoulder_body).id, model.body(elbow_body).id
        l1 = float(np.linalg.norm(model.body_pos[el][:2]))
        l2 = float(np.linalg.norm(model.site_pos[sid][:2]))
        o = model.body_pos[sh]
        return cls(l1=l1, l2=l2, origin=(float(o[0]), float(o[1])))

    def fk(self, q: np.ndarray) -> np.ndarray:
        """Hand position (m), ``q`` (..., 2) -> (..., 2)."""
        q = np.asarray(q, dtype=float)
        a1, a2 = q[..., 0], q[..., 0] + q[..., 1]
        x = self.origin[0] + self.l1 * np.cos(a1) + self.l2 * np.cos(a2)
        y = self.origin[1] + self.l1 * np.sin(a1) + self.l2 * np.sin(a2)
        return np.stack([x, y], axis=-1)

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """``d hand / d q`` (..., 2, 2)."""
        q = np.asarray(q, dtype=float)
        a1, a2 = q[..., 0], q[..., 0] + q[..., 1]
        s1, c1, s2, c2 = np.sin(a1), np.cos(a1), np.sin(a2), np.cos(a2)
        J = np.empty(q.shape[:-1] + (2, 2))
        J[..., 0, 0] = -self.l1 * s1 - self.l2 * s2
        J[..., 0, 1] = -self.l2 * s2
        J[..., 1, 0] = self.l1 * c1 + self.l2 * c2
        J[..., 1, 1] = self.l2 * c2
        return J

    def ik(self, p: np.ndarray, *, elbow: int = +1) -> np.ndarray:
        """Joint angles (..., 2) that put the hand at ``p`` (..., 2); ``elbow`` = +1 for the flexed
        (q_elbow > 0, counter-clockwise) branch, −1 for the other. Raises for unreachable points."""
        p = np.asarray(p, dtype=float)
        x, y = p[..., 0] - self.origin[0], p[..., 1] - self.origin[1]
        r2 = x * x + y * y
        c = (r2 - self.l1 ** 2 - self.l2 ** 2) / (2.0 * self.l1 * self.l2)
        if np.any(np.abs(c) > 1.0):
            raise ValueError(f"hand position(s) out of reach: distance from the shoulder must lie in "
                             f"[{abs(self.l1 - self.l2):g}, {self.l1 + self.l2:g}] m")
        q2 = elbow * np.arccos(np.clip(c, -1.0, 1.0))
        q1 = np.arctan2(y, x) - np.arctan2(self.l2 * np.sin(q2), self.l1 + self.l2 * np.cos(q2))
        return np.stack([q1, q2], axis=-1)

    def joint_velocity(self, q: np.ndarray, p_dot: np.ndarray) -> np.ndarray:
        """``q̇ = J(q)⁻¹ ṗ`` (..., 2); singular (straight arm) poses raise."""
        J = self.jacobian(q)
        if np.any(np.abs(np.linalg.det(J)) < 1e-12):
            raise ValueError("the reach passes through a singular (straight or folded) arm pose")
        return np.linalg.solve(J, np.asarray(p_dot, dtype=float)[..., None])[..., 0]


# ---- the reference of one reach ------------------------------------------------------------------------
@dataclass(frozen=True)
class Reference:
    """The optimal movement sampled at the control instants ``t`` (n,) s.

    ``hand`` (n, 2) m and ``hand_vel`` (n, 2) m/s in the plane; ``q``, ``qd`` (n, 2) rad, rad/s
    (shoulder, elbow); ``l_mtc``, ``v_mtc`` (n, M) m, m/s: each muscle's ``l_mtc,opt``, ``v_mtc,opt``
    ([T] eq. 2.47)."""

    t: np.ndarray
    hand: np.ndarray
    hand_vel: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    l_mtc: np.ndarray
    v_mtc: np.ndarray


def reference(t: np.ndarray, arm: PlanarArm, start: np.ndarray, end: np.ndarray, duration: float, *,
              moment_arms: np.ndarray, l_offset: np.ndarray, elbow: int = +1) -> Reference:
    """Minimum-jerk hand path from ``start`` to ``end`` (m) over ``duration`` (s), its inverse kinematics
    and the muscle lengths it implies, ``l_mtc = l_offset + R q``, ``v_mtc = R q̇`` (thesis eq. 2.4 with
    the fixed-tendon coefficients ``R`` = ``moment_arms`` (M, 2), ``l_offset`` (M,) m)."""
    p, pd, _ = min_jerk(t, np.asarray(start, float), np.asarray(end, float), duration)
    q = arm.ik(p, elbow=elbow)
    qd = arm.joint_velocity(q, pd)
    R = np.asarray(moment_arms, dtype=float)
    return Reference(t=np.asarray(t, float), hand=p, hand_vel=pd, q=q, qd=qd,
                     l_mtc=np.asarray(l_offset, float)[None, :] + q @ R.T, v_mtc=qd @ R.T)


# ---- the feedback law ([T] eq. 2.48) --------------------------------------------------------------------
def feedback(params: np.ndarray, l: np.ndarray, v: np.ndarray, l_opt: np.ndarray, v_opt: np.ndarray,
             u: np.ndarray, *, lo: float = 0.05, hi: float = 1.0) -> np.ndarray:
    """``u_next = clip(a·(l − l_opt) + b·(v − v_opt) + c·u + d, lo, hi)`` per muscle ([T] eq. 2.48).

    ``params`` = (a [1/m], b [s/m], c [-], d [-]), shared by all muscles; the other arrays (M,)."""
    a, b, c, d = params
    return np.clip(a * (l - l_opt) + b * (v - v_opt) + c * u + d, lo, hi)


# ---- costs ([T] eq. 2.49 and the plain Euclidean reading) ---------------------------------------------
def integrate(t: np.ndarray, f: np.ndarray) -> float:
    """Trapezoidal ``∫ f dt`` over the samples."""
    t = np.asarray(t, dtype=float)
    f = np.asarray(f, dtype=float)
    return float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(t)))


def radial_cost(t: np.ndarray, hand: np.ndarray, hand_opt: np.ndarray, origin=(0.0, 0.0)) -> float:
    """[T] eq. 2.49: ``∫ (|p − o| − |p_opt − o|)² dt`` (m² s): only the hand's distance from the
    shoulder ``o`` is compared, not its direction."""
    o = np.asarray(origin, dtype=float)
    r = np.linalg.norm(np.asarray(hand) - o, axis=-1)
    r_opt = np.linalg.norm(np.asarray(hand_opt) - o, axis=-1)
    return integrate(t, (r - r_opt) ** 2)


def euclidean_cost(t: np.ndarray, hand: np.ndarray, hand_opt: np.ndarray) -> float:
    """``∫ |p − p_opt|² dt`` (m² s): the squared end-point error integrated over the reach."""
    e = np.asarray(hand) - np.asarray(hand_opt)
    return integrate(t, np.sum(e * e, axis=-1))
