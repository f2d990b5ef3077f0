"""Static-stiffness bound of Experiment 2: the least activation at which the arm's linearised joint
stiffness (muscles + tendons + passive joint torques) exceeds the gravitational de-stiffening.

An upright arm with no feedback is an inverted pendulum held by its muscles. Linearised about the
start pose ``q0`` with every muscle at its isometric equilibrium for activation ``a``, the net
joint stiffness matrix (N m/rad) is::

    K(a) = sum_i c_i c_i^T k_i(a)  +  K_passive  +  H_gravity

* ``c_i`` -- muscle i's moment arms (the fixed-tendon coefficients of the MJCF, m); ``k_i`` -- the
  static MTC stiffness dF/dl_MTC (N/m): the CE's static slope ``a F_max F_L'(l_CE) + F_PE'(l_CE)``
  in series with the tendon ``F_SE'(l_SE)`` (Hill_simple: rigid tendon, the CE alone). For every
  model the *static* CE force is ``a F_L F_max`` (Huxley: the isometric bond distribution does not
  depend on the length; Hill: F_V(0) = 1), so the static slope is the F_L slope.
* ``K_passive`` -- minus the derivative of the passive joint torques of [T] eq. 2.45 (2b only).
* ``H_gravity`` -- the Hessian of the gravitational potential ``-sum_b m_b g . p_b(q)`` over the
  muscle-spanned hinges (negative definite upright: gravity de-stiffens).

Where the smallest eigenvalue of the symmetric part of ``K`` is negative, the linearised system has
a real positive root whatever its damping (the constant term of its characteristic polynomial is
``det K`` up to a positive factor, and no damping changes it): no excitation below the bound can pass
the stability criterion, unless the divergence is too slow to leave the band within the horizon.

Everything comes from the model's own objects: the muscle set of :mod:`musclesim.sim` (moment arms,
offsets, passive-torque rows, per-muscle parameters with the scenario's overrides), the muscles'
equilibrium solver and element functions of :mod:`musclesim.muscles`, MuJoCo's body masses and poses.
:func:`static_torque` is the independent check: the net static joint torque MuJoCo computes with the
control callback at a displaced pose, whose finite difference must equal ``-K``.
"""

from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

import numpy as np

from musclesim.sim import passive

__all__ = ["Arm", "JointStiffness", "joint_stiffness", "static_torque", "least_activation", "bound_for"]


class JointStiffness(dict):
    """``K`` (net), ``K_muscle``, ``K_passive``, ``K_gravity`` (``(n, n)`` lists, N m/rad), ``joints``
    (names), ``lambda_min`` (smallest eigenvalue of the symmetric part of K), ``k_mtc`` (N/m per
    muscle), ``k_ce`` (static CE slope, N/m), ``k_se`` (tendon stiffness, N/m; None for a rigid
    tendon), ``l_ce`` (m), ``force`` (N), ``activation``; ``k_srs`` (N/m per muscle: the stretched-side
    stiffness of De Groote's SRS element, which the bound leaves out: hill_srs with
    ``srs_reference = "onset"``, else 0) and ``lambda_min_srs`` (lambda_min with half of it added to
    each CE, the two-sided average a +-kick linearisation sees; None where every k_srs is 0)."""


def _load(model: str, kind: str, overrides: Mapping[str, Mapping[str, Any]] | None):
    import mujoco

    from musclesim.sim import MuscleSet, load_model, read_spec, spec_path

    m, path = load_model(model)
    ms = MuscleSet(m, read_spec(spec_path(path)), kind=kind, overrides=overrides)
    return m, mujoco.MjData(m), ms


def _muscle_joints(m, ms) -> list[int]:
    import mujoco

    ids: list[int] = []
    for b in ms.muscles:
        for jn in b.moment_arms:
            j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, jn)
            if j not in ids:
                ids.append(j)
    for j in ids:
        if m.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE:
            raise ValueError(f"joint {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j)!r}: the bound "
                             f"handles hinges only")
    return sorted(ids)


def _static_mtc(muscle, l_mtc: float, a: float) -> dict[str, Any]:
    """Isometric equilibrium of one muscle and its static stiffnesses (N/m)."""
    from musclesim.muscles import kernels as K

    p = muscle.p
    s = muscle.initial_state(l_mtc, a)
    out = muscle.evaluate(s, l_mtc)
    l_ce = float(out[K.OUT_L_CE])
    fl, dfl = K.force_length(p, l_ce)
    f_ce = float(out[K.OUT_F_CE])
    if muscle.kind_id in (K.KIND_HILL, K.KIND_HILL_SRS) and a * fl < p[K.P_AMIN]:
        k_act = 0.0  # the CE carries the a_min floor, independent of the length
    else:
        k_act = f_ce * dfl / fl if fl > 0 else 0.0  # = a F_max F_L' (static force a F_L F_max)
    k_ce = k_act + float(K.parallel_element(p, l_ce)[1])
    if p[K.P_RIGID] != 0.0:
        k_se, k = None, k_ce
    else:
        k_se = float(K.series_element(p, l_mtc - l_ce)[1])
        den = k_ce + k_se
        if k_ce == 0.0 or k_se == 0.0:
            k = 0.0  # a slack tendon or an unloaded CE transmits no stiffness
        else:
            k = k_ce * k_se / den if den != 0.0 else math.inf
    k_srs = 0.0  # De Groote's element (onset reference): a spring on the stretched side, not in the bound
    if muscle.kind_id == K.KIND_HILL_SRS and p[K.P_SRS_ONSET] != 0.0:
        k_srs = float(p[K.P_SRS_GAMMA] * p[K.P_FMAX] * a * fl / p[K.P_LOPT])
    return {"l_ce": l_ce, "force": float(out[K.OUT_FORCE]), "k_ce": k_ce, "k_se": k_se, "k_mtc": k,
            "k_srs": k_srs}


def _series(k_ce: float, k_se: float | None) -> float:
    """Stiffness (N/m) of a CE of stiffness ``k_ce`` in series with a tendon ``k_se`` (None: rigid)."""
    if k_se is None:
        return k_ce
    if k_ce == 0.0 or k_se == 0.0:
        return 0.0
    den = k_ce + k_se
    return k_ce * k_se / den if den != 0.0 else math.inf


def _gravity_hessian(m, d, joints: Sequence[int]) -> np.ndarray:
    """Hessian of V(q) = -sum_b m_b g . p_b(q) over ``joints`` (hinges), at the pose in ``d``
    (after mj_kinematics). For hinge k below (or equal to) hinge j on the chain, with r = p_b - p_k:
    d2 p_b / dq_j dq_k = (a_j x a_k) x r + a_k x (a_j x r), summed over the bodies b below k."""
    g = np.asarray(m.opt.gravity, dtype=float)
    n = len(joints)
    H = np.zeros((n, n))

    def below(body: int, top: int) -> bool:
        while body > 0:
            if body == top:
                return True
            body = int(m.body_parentid[body])
        return top == 0

    for ia, ja in enumerate(joints):
        for ib, jb in enumerate(joints):
            bj, bk = int(m.jnt_bodyid[ja]), int(m.jnt_bodyid[jb])
            # order the pair so that k is the deeper hinge (j its ancestor or the same body)
            if below(bk, bj):
                j, k = ja, jb
            elif below(bj, bk):
                j, k = jb, ja
            else:
                continue
            aj, ak = d.xaxis[j], d.xaxis[k]
            pk = d.xanchor[k]
            top = int(m.jnt_bodyid[k])
            for b in range(1, m.nbody):
                if not below(b, top):
                    continue
                r = d.xipos[b] - pk
                dd = np.cross(np.cross(aj, ak), r) + np.cross(ak, np.cross(aj, r))
                H[ia, ib] += -float(m.body_mass[b]) * float(g @ dd)
    return H


def _passive_stiffness(m, d, ms, joints: Sequence[int]) -> np.ndarray:
    """-d(passive torque)/dq over ``joints`` from the muscle set's rows of [T] eq. 2.45."""
    n = len(joints)
    Kp = np.zeros((n, n))
    dof = {int(m.jnt_qposadr[j]): i for i, j in enumerate(joints)}
    for row in ms.joint_passive:
        adrs = [int(row[passive.ADR + k]) for k in range(int(row[passive.N_JOINTS]))]
        dev = passive.angle(row, d.qpos) - row[passive.REST]
        k = passive.stiffness(dev, passive.scale(row[passive.T_MAX], row[passive.SHAPE]), row[passive.SHAPE],
                              row[passive.RANGE])
        jt = int(m.actuator_trnid[int(row[passive.ACT]), 0])
        row_i = dof.get(int(m.jnt_qposadr[jt]))
        if row_i is None:
            continue
        for a in adrs:
            if a in dof:
                Kp[row_i, dof[a]] += k
    return Kp


class Arm:
    """A model's muscle set at one pose (default the start pose ``qpos0``), ready for
    :meth:`stiffness` at any activation; loads and compiles the model once."""

    def __init__(self, model: str, kind: str, overrides: Mapping[str, Mapping[str, Any]] | None, *,
                 qpos: Sequence[float] | None = None):
        import mujoco

        self.m, self.d, self.ms = _load(model, kind, overrides)
        if qpos is not None:
            self.d.qpos[:] = qpos
        mujoco.mj_kinematics(self.m, self.d)
        mujoco.mj_tendon(self.m, self.d)
        self.joint_ids = _muscle_joints(self.m, self.ms)
        self.joints = [mujoco.mj_id2name(self.m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in self.joint_ids]
        self.l_mtc = self.ms.l_mtc(self.d)
        self.arms = [np.array([b.moment_arms.get(n, 0.0) for n in self.joints]) for b in self.ms.muscles]
        self.K_passive = _passive_stiffness(self.m, self.d, self.ms, self.joint_ids)
        self.K_gravity = _gravity_hessian(self.m, self.d, self.joint_ids)
        self._stiffness: dict[float, JointStiffness] = {}

    def stiffness(self, activation: float) -> JointStiffness:
        """:class:`JointStiffness` at ``activation`` (kept: the bound's search and the reports ask
        for the same activations again; treat the result as read-only)."""
        a = float(activation)
        if a not in self._stiffness:
            self._stiffness[a] = self._compute(a)
        return self._stiffness[a]

    def _compute(self, activation: float) -> JointStiffness:
        n = len(self.joints)
        Km = np.zeros((n, n))
        Ks = np.zeros((n, n))
        per: dict[str, list[Any]] = {"k_mtc": [], "k_ce": [], "k_se": [], "l_ce": [], "force": [], "k_srs": []}
        for i, b in enumerate(self.ms.muscles):
            st = _static_mtc(b.muscle, float(self.l_mtc[i]), float(activation))
            Km += np.outer(self.arms[i], self.arms[i]) * st["k_mtc"]
            Ks += np.outer(self.arms[i], self.arms[i]) * _series(st["k_ce"] + 0.5 * st["k_srs"], st["k_se"])
            for key in per:
                per[key].append(st[key])
        K = Km + self.K_passive + self.K_gravity
        lam = float(np.min(np.linalg.eigvalsh(0.5 * (K + K.T))))
        lam_srs = None
        if any(per["k_srs"]):
            K2 = Ks + self.K_passive + self.K_gravity
            lam_srs = float(np.min(np.linalg.eigvalsh(0.5 * (K2 + K2.T))))
        return JointStiffness(K=K.tolist(), K_muscle=Km.tolist(), K_passive=self.K_passive.tolist(),
                              K_gravity=self.K_gravity.tolist(), joints=list(self.joints), lambda_min=lam,
                              lambda_min_srs=lam_srs, activation=float(activation), muscles=list(self.ms.names),
                              **per)


def joint_stiffness(model: str, kind: str, overrides: Mapping[str, Mapping[str, Any]] | None,
                    activation: float, *, qpos: Sequence[float] | None = None) -> JointStiffness:
    """Linearised net joint stiffness at pose ``qpos`` (default the model's start pose ``qpos0``)
    with every muscle at its isometric equilibrium for ``activation`` (see the module docstring)."""
    return Arm(model, kind, overrides, qpos=qpos).stiffness(activation)


def static_torque(model: str, kind: str, overrides: Mapping[str, Mapping[str, Any]] | None,
                  activation: float, qpos: Sequence[float], joints: Sequence[str]) -> np.ndarray:
    """Net generalised force (N m) on ``joints`` at rest at ``qpos`` as the simulation computes it:
    a :class:`musclesim.sim.Simulation` with every muscle at its isometric equilibrium there, one
    ``mj_forward`` (the control callback writes the muscle tensions and passive torques), then
    ``qfrc_actuator + qfrc_passive - qfrc_bias`` (zero velocity: the bias is gravity)."""
    import mujoco

    from musclesim.sim import Simulation

    m, d, ms = _load(model, kind, overrides)
    d.qpos[:] = qpos
    d.qvel[:] = 0.0
    sim = Simulation(ms, data=d, activation=float(activation))
    try:
        mujoco.mj_forward(m, d)
        tau = d.qfrc_actuator + d.qfrc_passive - d.qfrc_bias
        ids = [int(m.jnt_dofadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j)]) for j in joints]
        return np.array([tau[i] for i in ids])
    finally:
        sim.close()


def least_activation(lam_of: Any, *, n_grid: int = 101, xtol: float = 1e-6) -> float | None:
    """Least ``a`` in [0, 1] with ``lam_of(a) > 0``: the first sign change on an ``n_grid`` grid,
    refined by bisection to ``xtol``; 0 if already positive at 0, None if nowhere on the grid."""
    grid = np.linspace(0.0, 1.0, n_grid)
    prev = None
    for a in grid:
        v = lam_of(float(a))
        if v > 0:
            if prev is None:
                return 0.0
            lo, hi = prev, float(a)
            while hi - lo > xtol:
                mid = 0.5 * (lo + hi)
                if lam_of(mid) > 0:
                    hi = mid
                else:
                    lo = mid
            return hi
        prev = float(a)
    return None


def bound_for(model: str, kind: str, overrides: Mapping[str, Mapping[str, Any]] | None) -> dict[str, Any]:
    """The static bound of one (model, region): ``activation`` (None where no a <= 1 reaches it),
    the net stiffness at a = 0 and a = 1, and the breakdown at the bound (JSON-able)."""
    arm = Arm(model, kind, overrides)
    js = arm.stiffness
    a_star = least_activation(lambda a: js(a)["lambda_min"])
    at = js(a_star) if a_star is not None else None
    one = js(1.0)
    return {"activation": a_star, "lambda_min_at_0": js(0.0)["lambda_min"], "lambda_min_at_1": one["lambda_min"],
            "joints": one["joints"], "K_gravity": one["K_gravity"],
            "at_bound": None if at is None else {k: at[k] for k in ("K_muscle", "K_passive", "k_mtc", "k_ce",
                                                                        "k_se", "l_ce", "force")},
            "at_1": {k: one[k] for k in ("K_muscle", "k_mtc", "k_ce", "k_se", "l_ce")}}


# ---- Experiment 2: the bound beside the measured threshold ----------------------------------------
def _mass_matrix(arm: Arm) -> np.ndarray:
    import mujoco

    m, d = arm.m, arm.d
    mujoco.mj_kinematics(m, d)
    mujoco.mj_comPos(m, d)
    mujoco.mj_crb(m, d)
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    dofs = [int(m.jnt_dofadr[j]) for j in arm.joint_ids]
    return M[np.ix_(dofs, dofs)]


def time_scale(K: np.ndarray, M: np.ndarray) -> dict[str, float]:
    """Smallest generalised eigenvalue ``mu`` of ``K v = mu M v`` (1/s^2) and what it means without
    damping: ``period_s`` = 2 pi / sqrt(mu) where mu > 0, else ``efold_s`` = 1 / sqrt(-mu), a lower
    bound on the e-folding time of the divergence (damping only slows it)."""
    from scipy.linalg import eigh

    Ks = 0.5 * (K + K.T)
    mu = float(np.min(eigh(Ks, M, eigvals_only=True)))
    if mu > 0:
        return {"mu_per_s2": mu, "period_s": 2.0 * math.pi / math.sqrt(mu)}
    return {"mu_per_s2": mu, "efold_s": math.inf if mu == 0 else 1.0 / math.sqrt(-mu)}


def compare(cfg: Mapping[str, Any], variants: Sequence[str], regions: Sequence[str],
            searches: Mapping[str, Mapping[str, Any]], verdicts: Mapping[str, Mapping[str, Any]], *,
            task_args: Any) -> dict[str, Any]:
    """Per (model, region): the static bound, whether the measured threshold sits on it within the
    search tolerance, and, where it does not, the numbers that say why (JSON-able).

    ``searches``: ``ThresholdSearch.result()`` per ``"model/region"``; ``verdicts``: the recorded
    verdict of every evaluated excitation, ``verdicts[sk][exc_key(e)]``; ``task_args(cfg, model,
    region, e)``: the protocol's simulation arguments (``model``, ``kind``, ``overrides``), so that
    the bound sees exactly the muscles the simulation does."""
    from .stability import exc_key

    tol = float(cfg["search"]["tolerance"])
    crit = cfg["stability"]
    bound: dict[str, dict[str, Any]] = {}
    detail: dict[str, dict[str, Any]] = {}
    for m in variants:
        bound[m], detail[m] = {}, {}
        for r in regions:
            sk = f"{m}/{r}"
            a = task_args(cfg, m, r, 0.0)
            arm = Arm(a["model"], a["kind"], a["overrides"])
            M = _mass_matrix(arm)
            js = arm.stiffness
            b = least_activation(lambda e: js(e)["lambda_min"])
            res = searches[sk]
            thr = res["min_excitation"]
            if b is None or thr is None:
                agree = b is None and thr is None
            else:
                agree = abs(thr - b) <= tol
            row: dict[str, Any] = {"bound": b, "threshold": thr, "bracket": res["bracket"], "agrees": agree,
                                   "tolerance": tol, "lambda_min_at_1": js(1.0)["lambda_min"],
                                   "K_gravity": js(1.0)["K_gravity"], "joints": js(1.0)["joints"]}
            if b is not None:
                row["k_mtc_at_bound"] = js(b)["k_mtc"]
                row["k_ce_at_bound"] = js(b)["k_ce"]
                row["k_se_at_bound"] = js(b)["k_se"]
            if not agree:
                # the evaluated runs that contradict the bound: stable below it, or unstable above it
                ev = []
                for e, stable in res["evaluated"]:
                    statically_stable = b is not None and e >= b
                    if bool(stable) != statically_stable:
                        v = verdicts.get(sk, {}).get(exc_key(e), {})
                        K = np.array(js(e)["K"])
                        lam, vec = np.linalg.eigh(0.5 * (K + K.T))
                        inertia = float(vec[:, 0] @ M @ vec[:, 0])  # along the softest direction
                        t_end = float(cfg["stability"]["t_end"])
                        # damping a 1-DoF I s^2 + B s + lambda = 0 needs for its root to be 1 / t_end
                        b_need = (-lam[0] - inertia / t_end ** 2) * t_end if lam[0] < 0 else None
                        ev.append({"excitation": e, "stable": bool(stable), "lambda_min": js(e)["lambda_min"],
                                   "lambda_min_srs": js(e)["lambda_min_srs"], "k_srs_N_per_m": list(js(e)["k_srs"]),
                                   "k_ce_N_per_m": list(js(e)["k_ce"]),
                                   **time_scale(K, M), "inertia_kg_m2": inertia,
                                   "damping_for_efold_t_end_N_m_s_per_rad": b_need, "reason": v.get("reason"),
                                   "max_dev_window_m": v.get("max_dev_window_m"),
                                   "outward_velocity_rad_per_s": v.get("outward_velocity_rad_per_s"),
                                   "t_stop_s": v.get("t_stop_s")})
                row["contradicting_runs"] = ev
                row["kind"] = a["kind"]
                row["why"] = why(row, crit)
            bound[m][r] = b
            detail[m][r] = row
    return {"stability_bound": bound, "stability_bound_detail": detail,
            "stability_bound_agrees": {m: {r: detail[m][r]["agrees"] for r in regions} for m in variants}}


def why(row: Mapping[str, Any], crit: Mapping[str, Any], linear: Mapping[str, Any] | None = None) -> str:
    """One sentence with numbers for a threshold off the bound. ``linear``: the linear verdict at the
    threshold (``exp2.stable_thresholds``' ``stability_verdict`` entry); where it says stable
    (``agreement == "agree"``), a run stable below the bound is not a horizon effect and the sentence
    says what the bound leaves out instead of "too slow to show"."""
    runs = row["contradicting_runs"]
    band, vtol, t_end = crit["band"], crit["outward_velocity_tol"], crit["t_end"]
    parts = []
    below = [x for x in runs if x["stable"]]
    above = [x for x in runs if not x["stable"]]
    if below:
        x = min(below, key=lambda r: r["excitation"])
        static = (f"stable below the static bound: at u = {x['excitation']:.4g} the net stiffness is negative "
                  f"(lambda_min = {x['lambda_min']:.3g} N m/rad; undamped e-folding time >= "
                  f"{x.get('efold_s', math.nan):.3g} s; an e-folding time of {t_end:g} s needs a joint damping of "
                  f"{x.get('damping_for_efold_t_end_N_m_s_per_rad') or math.nan:.3g} N m s/rad along the softest "
                  f"direction)")
        at = (linear or {}).get("linear_at") or {}
        g = at.get("growth_rate_per_s")
        if linear is not None and linear.get("agreement") == "agree" and g is not None and -1.0 / g > t_end:
            # stable, but slower than the horizon, against a negative static stiffness: not settled
            parts.append(f"{static}; the linearised system is only marginally stable at the threshold u = "
                         f"{linear['at']} (growth rate {g:+.3g} 1/s: decay time {-1.0 / g:.3g} s, longer than the "
                         f"{t_end:g} s horizon), which a negative static stiffness contradicts unless the model has "
                         f"one the bound leaves out: marginal, not settled by either")
        elif linear is not None and linear.get("agreement") == "agree":
            txt = (f"{static}, yet not a horizon effect: the linearised system with the muscle states is stable "
                   f"at the threshold u = {linear['at']} (growth rate {at.get('growth_rate_per_s', math.nan):+.3g} 1/s), "
                   f"so the model has a restoring stiffness the static bound leaves out")
            ks = [k for k in x.get("k_srs_N_per_m") or [] if k]
            if ks:
                kc = [abs(k) for k in x.get("k_ce_N_per_m") or []]
                txt += (f": De Groote's SRS element (reference fixed at the onset, no turnover), k_SRS = "
                        f"{min(ks):.3g}-{max(ks):.3g} N/m per muscle at u = {x['excitation']:.4g}"
                        + (f" against a static CE slope of at most {max(kc):.3g} N/m" if kc else "")
                        + f"; with half of it in each CE (the +-kick average) lambda_min = "
                        f"{x['lambda_min_srs']:.3g} N m/rad" + (" > 0" if (x.get("lambda_min_srs") or 0) > 0 else ""))
            parts.append(txt)
        else:
            parts.append(
                f"{static} and the divergence is too slow to show within {t_end:g} s: the ball stayed within "
                f"{1e3 * (x['max_dev_window_m'] or 0):.3g} mm (band {1e3 * band:g} mm) and drifted outward at "
                f"{x['outward_velocity_rad_per_s'] or 0:.2g} rad/s (tolerance {vtol:.3g})")
    if above:
        x = max(above, key=lambda r: r["excitation"])
        if x["reason"] is None:
            what = "was unstable (its verdict's details are not in the record)"
        elif x["reason"] == "fell":
            what = f"fell at t = {x['t_stop_s']:.3g} s"
        elif x["reason"] == "outside_band":
            what = f"was still {1e3 * x['max_dev_window_m']:.3g} mm from neutral in the last window (band {1e3 * band:g} mm)"
        else:
            what = (f"drifted outward at {x['outward_velocity_rad_per_s']:.2g} rad/s in the last window "
                    f"(tolerance {vtol:.3g})")
        per = x.get("period_s")
        parts.append(
            f"unstable above the static bound: at u = {x['excitation']:.4g} the net stiffness is positive "
            f"(lambda_min = {x['lambda_min']:.3g} N m/rad"
            + (f", undamped period {per:.3g} s" if per else "") + f") but the run {what}: too little restoring "
            f"stiffness to bring the ball back within {t_end:g} s, not a static instability")
    if not runs:
        parts.append("no evaluated run contradicts the bound; the threshold differs only by the search grid")
    out = "; ".join(parts)
    if row.get("kind") == "huxley_thesis":
        out = ("the bound assumes the continuum equilibrium F_SE = F_CE + F_PE with a static CE force a F_L F_max; "
               "huxley_thesis integrates the CE velocity without drift correction ([T] 2.1.2), so its static force "
               "need not follow it (exp1b: its equilibrium residual) -- " + out)
    return out


def figure(folder: Any, summary: Mapping[str, Any]) -> str | None:
    """Measured threshold (filled, with its bracket) beside the static bound (open) per region."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .base import save_figure
    from .variants import VARIANTS

    res = summary["results"]
    if "stability_bound_detail" not in res:
        return None
    cfg = summary["parameters"]["config"]
    regions = [r["id"] for r in cfg["regions"]]
    labels = {r["id"]: r["label"] for r in cfg["regions"]}
    models = summary["models"]
    fig, ax = plt.subplots(figsize=(9, 4.5))
    w = 0.8 / max(len(models), 1)
    for k, m in enumerate(models):
        c = VARIANTS[m].color
        for i, r in enumerate(regions):
            d = res["stability_bound_detail"][m][r]
            x = i - 0.4 + (k + 0.5) * w
            thr, b = d["threshold"], d["bound"]
            if thr is None:
                ax.plot(x - 0.1 * w, 1.05, "x", color=c, ms=8, mew=2)
            else:
                lo, hi = d["bracket"]
                ax.errorbar(x - 0.1 * w, hi, yerr=[[hi - lo], [0]], fmt="o", color=c, ms=6, capsize=2)
            if b is None:
                ax.plot(x + 0.1 * w, 1.05, "+", color=c, ms=10, mew=2)
            else:
                ax.plot(x + 0.1 * w, b, "s", mfc="none", mec=c, ms=8, mew=1.5)
        ax.plot([], [], "o", color=c, label=f"{VARIANTS[m].label}: measured threshold")
        ax.plot([], [], "s", mfc="none", mec=c, label=f"{VARIANTS[m].label}: static bound")
    ax.axhline(1.0, color="0.5", lw=0.8, ls=":")
    ax.set_xticks(range(len(regions)), [labels[r] for r in regions])
    ax.set(ylim=(0, 1.12), ylabel="least stabilising excitation",
           title=f"{summary['scenario']}: threshold vs static-stiffness bound (x / +: none <= 1; "
                 f"tolerance {cfg['search']['tolerance']:g})")
    ax.grid(alpha=0.3, axis="y")
    ax.legend(fontsize=7, ncol=2, loc="lower right")
    return save_figure(fig, folder, f"{summary['scenario']}_stability_bound.png")


def notes(summary: Mapping[str, Any]) -> str:
    """The report's table: threshold, bound, agreement and the reason for each disagreement."""
    res = summary["results"]
    det = res.get("stability_bound_detail")
    if not det:
        return ""
    lines = ["Static-stiffness bound (least activation at which the net joint stiffness, muscles in series "
             "with their tendons + passive joint torque + gravity, is positive definite; below it no damping "
             "can hold the upright arm): threshold vs bound, agreement within the search tolerance.", "",
             "| model | region | threshold (bracket) | static bound | agrees | why not |", "|---|---|---|---|---|---|"]
    f = lambda v: "none <= 1" if v is None else f"{v:.4f}"  # noqa: E731
    for m, rows in det.items():
        for r, d in rows.items():
            br = "" if d["bracket"] is None else f" ({d['bracket'][0]:.4f}, {d['bracket'][1]:.4f}]"
            lines.append(f"| {m} | {r} | {f(d['threshold'])}{br} | {f(d['bound'])} | "
                         f"{'yes' if d['agrees'] else '**no**'} | {d.get('why', '')} |")
    return "\n".join(lines)
