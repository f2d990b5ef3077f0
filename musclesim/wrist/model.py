"""The Vardy wrist model: perturbator-driven handle -> hand-handle spring-damper -> hand inertia ->
lumped wrist flexor (Huxley muscle-tendon complex), in two implementations of the same equations.

* :func:`simulate_reduced` -- the standalone model used by the fitting loop. Input: the handle angle
  ``q_h(t)`` (rad, measured or simulated); states: wrist angle ``q`` and velocity ``w`` of the hand
  and the Huxley muscle state. Per step of ``dt`` the hand equation

      m_hand * dw/dt = r * F_MTC - k_hand * (q - q_h) - b_hand * (w - dq_h/dt)

  is solved **exactly** (closed-form matrix exponential plus a particular solution) with the muscle
  force held over the step and ``q_h`` the cubic Hermite interpolant of the sampled angle and
  velocity; then the muscle is advanced with ``l_MTC = l_off - r q`` and
  ``v_MTC = -r w`` at the end of the step (the same order as the MuJoCo coupling: zero-order hold of
  the muscle force, advance with the new length). Output: the interaction torque the hand exerts on
  the handle, ``tau = k_hand (q - q_h) + b_hand (w - dq_h/dt)`` (N m, + = flexion).
* :func:`simulate_mujoco` -- the MuJoCo model ``models/wrist_perturbator.xml`` (servo, handle, hand,
  tendon) with the hand parameters and the muscle parameters of one subject, driven by the
  ramp-and-hold reference; used to make synthetic recordings.

Conventions (docs/coupling.md): angles in rad, + = wrist flexion; the flexor shortens with flexion;
a ramp-and-hold *extension* (negative ramp) stretches it. ``m_hand`` is the hand's rotational
inertia about the wrist axis (kg m^2; Vardy calls it the hand "mass").

The activation is constant over a trial and chosen so that the muscle holds the initial torque
``tau0``: without force-length relation and PE ([V] II.B) the isometric force is ``a F_max``, hence
``a = tau0 / (r F_max)`` exactly.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Any, Mapping

import mujoco
import numpy as np
from numba import njit
from scipy.optimize import brentq

from musclesim.muscles import OUT_F_CE, OUT_F_PE, OUT_F_SE, HuxleyParams, Muscle, create
from musclesim.muscles import kernels as K
from musclesim.muscles.jitcache import maintain_beside
from musclesim.sim import MuscleSet, Simulation, load_model, read_spec, rollout, spec_path

from .signal import derivative

# _run is cached on disk; numba keys the cache on this file only, not on the kernels it calls:
# musclesim.muscles.jitcache drops its entries whenever a kernel source changes (before numba next
# compiles or loads anything: maintain_beside only records this module).
maintain_beside(__file__)

__all__ = ["HUXLEY_NAMES", "nominal_huxley", "warm", "HAND_NAMES", "HandParams", "WristSetup", "load_setup", "mjcf_hand", "activation_for",
           "equilibrium_state", "simulate_reduced", "simulate_mujoco", "ramp_reference"]

#: the Huxley parameters estimated per condition ([V] II.B; g2 is unused under stretch)
HUXLEY_NAMES = ("h", "f1", "g1", "g3")
#: the hand-handle parameters estimated per subject, shared across conditions ([V] II.B, III)
HAND_NAMES = ("m_hand", "k_hand", "b_hand")

MODEL_NAME = "wrist_perturbator"
MUSCLE_NAME = "wrist_flexor"


@dataclass(frozen=True)
class HandParams:
    """Hand-handle interaction of one subject ([V] Fig. 2; values estimated, not printed: gap).

    ``m_hand`` kg m^2 (rotational inertia of the hand about the wrist), ``k_hand`` N m/rad,
    ``b_hand`` N m s/rad."""

    m_hand: float
    k_hand: float
    b_hand: float

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"HandParams.{f.name} = {v!r}: must be a finite number > 0")

    def as_dict(self) -> dict[str, float]:
        """The parameters as ``{name: value}``."""
        return {f.name: float(getattr(self, f.name)) for f in dataclasses.fields(self)}


@dataclass(frozen=True)
class WristSetup:
    """What is fixed (not estimated): the lumped flexor and its geometry, read from the shipped
    ``wrist_perturbator.xml`` / ``.muscles.toml`` so that both implementations use the same data.

    ``moment_arm`` m; ``l_rest`` m (MTC length at wrist angle 0); ``muscle`` the keyword arguments of
    :func:`musclesim.muscles.create` (F_max, lengths, tendon shape, no PE, no F_L, ``n_bins``);
    ``servo_kp`` N m/rad of the perturbator (to start MuJoCo at equilibrium)."""

    moment_arm: float
    l_rest: float
    muscle: Mapping[str, Any]
    servo_kp: float

    @property
    def f_max(self) -> float:
        """The flexor's maximal isometric force (N)."""
        return float(self.muscle["f_max"])

    def huxley(self, theta: Mapping[str, float]) -> Muscle:
        """A Huxley muscle with this set-up and the cross-bridge parameters ``theta`` (h, f1, g1, g3)."""
        return create("huxley", **{**self.muscle, **{k: float(theta[k]) for k in HUXLEY_NAMES}})

    def replace(self, **changes: Any) -> "WristSetup":
        """A copy with ``changes`` applied (``dataclasses.replace``)."""
        return dataclasses.replace(self, **changes)


@lru_cache(maxsize=4)
def _setup_cached(n_bins: int | None) -> WristSetup:


    model, path = load_model(MODEL_NAME)
    spec = read_spec(spec_path(path))
    ms = next(m for m in spec.muscles if m.name == MUSCLE_NAME)
    params = ms.overrides_for("huxley")
    if n_bins is not None:
        params["n_bins"] = int(n_bins)
    tid = model.tendon(ms.tendon).id
    adr = model.tendon_adr[tid]
    coef = float(model.wrap_prm[adr])  # l_MTC = l_rest + coef * q_wrist, coef = -r
    aid = model.actuator("perturbator").id
    return WristSetup(moment_arm=-coef, l_rest=float(ms.l_rest), muscle=params,
                      servo_kp=float(model.actuator_gainprm[aid, 0]))


def mjcf_hand() -> HandParams:
    """The hand parameters written in ``wrist_perturbator.xml`` (starting values, docs/coupling.md).

    ``m_hand`` is the hand body's inertia about the wrist axis, ``I_yy + m d^2`` (the MJCF's
    0.003 kg m^2 is about the hand's centre of mass, 0.07 m from the axis: 0.00496 kg m^2 in all)."""


    model, _ = load_model(MODEL_NAME)
    hid = model.body("hand").id
    d2 = float(model.body_ipos[hid, 0] ** 2 + model.body_ipos[hid, 2] ** 2)
    tid = model.tendon("hand_handle").id
    return HandParams(m_hand=float(model.body_inertia[hid, 1] + model.body_mass[hid] * d2),
                      k_hand=float(model.tendon_stiffness[tid]), b_hand=float(model.tendon_damping[tid]))


def load_setup(*, n_bins: int | None = None) -> WristSetup:
    """The :class:`WristSetup` of the shipped wrist model (optionally with another Huxley grid)."""
    return _setup_cached(None if n_bins is None else int(n_bins))


def activation_for(setup: WristSetup, tau0: float) -> float:
    """Activation that holds the initial torque ``tau0`` (N m): ``tau0 / (r F_max)`` (see module doc)."""
    a = float(tau0) / (setup.moment_arm * setup.f_max)
    if not 0.0 < a <= 1.0:
        raise ValueError(f"initial torque {tau0!r} N m needs activation {a:.4g}, outside (0, 1]; the lumped "
                         f"flexor (F_max {setup.f_max:g} N, moment arm {setup.moment_arm:g} m) holds at most "
                         f"{setup.f_max * setup.moment_arm:.3g} N m")
    return a


def equilibrium_state(muscle: Muscle, l_mtc: float, a: float) -> np.ndarray:
    """Isometric state with ``F_SE = F_CE + F_PE`` at ``l_mtc`` (m) and activation ``a``.

    ``Muscle.initial_state`` is used as is when it already satisfies the equilibrium. It does not for
    this muscle in the current core (a > 0, compliant tendon, no F_L and no PE: its initial Newton
    step starts at the slack tendon, where every stiffness is 0, and returns the slack tendon, so
    F_SE = 0 while F_CE = a F_max; reported to the core's owner). Then the CE length alone is solved
    here (the bound population is the isometric one and does not depend on the CE length)."""
    s = muscle.initial_state(l_mtc, a)
    out = muscle.evaluate(s, l_mtc)
    fmax = muscle.params.f_max
    if abs(out[OUT_F_SE] - out[OUT_F_CE] - out[OUT_F_PE]) <= 1e-9 * fmax:
        return s

    def resid(l_ce: float) -> float:
        s[K.S_LCE] = l_ce
        o = muscle.evaluate(s, l_mtc)
        return o[OUT_F_SE] - o[OUT_F_CE] - o[OUT_F_PE]

    slack = muscle.params.resolved_l_se_slack
    hi = l_mtc - slack            # slack tendon: residual < 0 when the CE carries force
    lo = hi - slack * 4.0 * muscle.params.se_strain
    if resid(lo) <= 0.0:
        raise ValueError(f"no isometric equilibrium at l_MTC = {l_mtc} m, activation {a}")
    s[K.S_LCE] = brentq(resid, lo, hi, xtol=1e-16, rtol=4 * np.finfo(float).eps, maxiter=200)
    return s


def _hand_propagator(hand: HandParams, dt: float) -> np.ndarray:
    """Exact step of ``m y'' = -k y - b y'`` over ``dt``: the 2x2 matrix exponential on ``(y, y')``,
    in closed form (eigenvalues ``sigma +- mu`` of the damped oscillator)."""
    A = np.array([[0.0, 1.0], [-hand.k_hand / hand.m_hand, -hand.b_hand / hand.m_hand]])
    sigma = -0.5 * hand.b_hand / hand.m_hand
    disc = sigma * sigma - hand.k_hand / hand.m_hand
    B = A - sigma * np.eye(2)
    mu = math.sqrt(abs(disc))
    if mu * dt < 1e-8:
        c, sm = 1.0, dt
    elif disc < 0.0:
        c, sm = math.cos(mu * dt), math.sin(mu * dt) / mu
    else:
        c, sm = math.cosh(mu * dt), math.sinh(mu * dt) / mu
    return np.ascontiguousarray(math.exp(sigma * dt) * (c * np.eye(2) + sm * B))


@njit(cache=True)  # stale entries dropped (maintain_beside above) when the kernels change
def _run(kind, p, s, qh, vh, dt, phi, k, b, mh, r, l_off, q0, tau_out, f_out, q_out):
    n = qh.shape[0]
    out = np.empty(K.N_OUT)
    K.evaluate_any(kind, p, s, l_off - r * q0, out)
    F = out[K.OUT_FORCE]
    q = q0
    w = vh[0]  # the hand moves with the handle at the start (at rest: 0)
    tau_out[0] = k * (q - qh[0])
    f_out[0] = F
    q_out[0] = q
    for i in range(n - 1):
        # handle over the step: the cubic Hermite interpolant of (qh, vh) at both ends, whose
        # acceleration is a0 + a1 t; e = q - qh obeys m e'' + b e' + k e = r F - m (a0 + a1 t)
        dq = qh[i + 1] - qh[i]
        a0 = (6.0 * dq - dt * (4.0 * vh[i] + 2.0 * vh[i + 1])) / (dt * dt)
        a1 = (-12.0 * dq + 6.0 * dt * (vh[i] + vh[i + 1])) / (dt * dt * dt)
        c1 = -mh * a1 / k                      # particular solution e_p = c0 + c1 t
        c0 = (r * F - mh * a0 - b * c1) / k
        y = q - qh[i] - c0
        yd = w - vh[i] - c1
        y1 = phi[0, 0] * y + phi[0, 1] * yd
        yd1 = phi[1, 0] * y + phi[1, 1] * yd
        e1 = c0 + c1 * dt + y1
        ed1 = c1 + yd1
        q = qh[i + 1] + e1
        w = vh[i + 1] + ed1
        # the flag as a run-time bool (kernels: "one compile per kernel")
        K.step_any(kind, p, s, l_off - r * q, -r * w, s[K.S_ACT], np.bool_(True), dt, out)
        F = out[K.OUT_FORCE]
        if not math.isfinite(F):
            return i + 1
        tau_out[i + 1] = k * e1 + b * ed1
        f_out[i + 1] = F
        q_out[i + 1] = q
    return -1


def simulate_reduced(setup: WristSetup, theta: Mapping[str, float], hand: HandParams, qh: np.ndarray,
                     dt: float, tau0: float, *, vh: np.ndarray | None = None, muscle: Muscle | None = None,
                     return_wrist: bool = False) -> tuple[np.ndarray, ...]:
    """Torque response of the reduced wrist model.

    Args:
        theta: Huxley ``h`` (m), ``f1``, ``g1``, ``g3`` (1/s).
        qh: handle angle (rad), shape ``(n,)``, on a uniform grid of step ``dt`` (s); the system is at
            rest (isometric equilibrium holding ``tau0``) at ``qh[0]``.
        tau0: initial flexion torque (N m); sets the activation (:func:`activation_for`).
        vh: handle velocity (rad/s) at the same samples; default
            :func:`musclesim.wrist.signal.derivative` (fourth-order central differences). Between
            samples the handle follows the cubic Hermite interpolant of both.
        muscle: a prebuilt muscle (skips :meth:`WristSetup.huxley`).

    Returns ``(tau, F)``: interaction torque (N m) and MTC force (N), each ``(n,)`` (and the wrist
    angle, rad, with ``return_wrist``). Raises
    ``FloatingPointError`` if the muscle produced a non-finite force."""
    qh = np.ascontiguousarray(qh, dtype=float)
    vh = derivative(qh, float(dt)) if vh is None else np.ascontiguousarray(vh, dtype=float)
    if vh.shape != qh.shape:
        raise ValueError(f"vh has shape {vh.shape}, qh {qh.shape}: give one velocity per angle sample")
    m = setup.huxley(theta) if muscle is None else muscle
    a = activation_for(setup, tau0)
    r = setup.moment_arm
    q0 = float(qh[0]) + tau0 / hand.k_hand
    l_off = setup.l_rest
    s = equilibrium_state(m, l_off - r * q0, a)
    tau = np.empty(qh.shape[0])
    F = np.empty(qh.shape[0])
    q = np.empty(qh.shape[0])
    bad = _run(m.kind_id, m.p, s, qh, vh, float(dt), _hand_propagator(hand, float(dt)), hand.k_hand, hand.b_hand,
               hand.m_hand, r, l_off, q0, tau, F, q)
    if bad >= 0:
        raise FloatingPointError(f"Huxley muscle force not finite at step {bad} (theta {dict(theta)})")
    if return_wrist:
        return tau, F, q
    return tau, F


def nominal_huxley() -> dict[str, float]:
    """Starting values: the thesis' table A.1 set ([T], the HuxleyParams defaults)."""
    d = HuxleyParams()
    return {k: float(getattr(d, k)) for k in HUXLEY_NAMES}


def warm() -> None:
    """Load (on a cold cache: compile) :func:`_run`, the reduced wrist model's compiled loop, with
    three samples (:func:`musclesim.sim.warm.warm_up` calls it where an experiment names it in its
    ``WARM``; the fit calls it before it forks workers)."""
    simulate_reduced(load_setup(n_bins=60), nominal_huxley(), mjcf_hand(), np.zeros(3), 1e-4, 1.0)


def ramp_reference(t: np.ndarray, onset: float, velocity: float, amplitude: float) -> np.ndarray:
    """Ramp-and-hold reference angle (rad): 0 before ``onset``, then ``-velocity`` (extension,
    stretching the flexor) until ``amplitude`` is reached, then held."""
    return -np.clip((np.asarray(t) - onset) * velocity, 0.0, amplitude)


def simulate_mujoco(setup: WristSetup, theta: Mapping[str, float], hand: HandParams, *, tau0: float,
                    velocity: float, amplitude: float, onset: float, duration: float, kind: str = "huxley",
                    muscle: Mapping[str, Any] | None = None, moment_arm: float | None = None
                    ) -> dict[str, np.ndarray]:
    """One ramp-and-hold trial on the MuJoCo wrist model, starting at rest holding ``tau0`` (N m).

    The perturbator's reference is its integrator state (ctrl = reference velocity, see the MJCF):
    ``-velocity`` (rad/s) from ``onset`` for ``amplitude / velocity`` s, then 0. The model's hand
    inertia, hand-handle stiffness and damping are set to ``hand`` (the MJCF's are starting values).

    ``kind`` / ``muscle``: the muscle kind and its parameters (default: ``huxley`` with
    ``setup.muscle``; e.g. ``huxley_thesis`` with 3 000 random bins for data the fitted model did not
    generate); ``moment_arm`` (m): replaces the MJCF's (and ``setup.moment_arm`` in the activation),
    for a model whose geometry differs from the fitted one's.

    Returns the samples ``t`` (s, one per step), ``angle`` (handle, rad), ``angle_velocity`` (rad/s),
    ``wrist`` (rad), ``torque``
    (interaction torque, N m), ``force`` (MTC force, N), ``reference`` (rad)."""


    model, path = load_model(MODEL_NAME)
    spec = read_spec(spec_path(path))
    over = dict(setup.muscle if muscle is None else muscle)
    over.update({k: float(theta[k]) for k in HUXLEY_NAMES})
    if moment_arm is not None:
        if not (math.isfinite(moment_arm) and moment_arm > 0):
            raise ValueError(f"moment_arm = {moment_arm!r} m: must be a finite number > 0")
        model.wrap_prm[model.tendon_adr[model.tendon(MUSCLE_NAME).id]] = -float(moment_arm)
        setup = setup.replace(moment_arm=float(moment_arm))
    ms = MuscleSet(model, spec, kind=kind, overrides={MUSCLE_NAME: over})
    # equilibrium start (see equilibrium_state): wrap the muscle so that the binding's initial
    # state satisfies F_SE = F_CE + F_PE
    ms.muscles = [dataclasses.replace(bm, muscle=_EquilibriumMuscle(bm.muscle)) for bm in ms.muscles]
    # hand parameters of this subject
    hid = model.body("hand").id
    d_com = float(np.hypot(model.body_ipos[hid, 0], model.body_ipos[hid, 2]))
    i_yy = hand.m_hand - model.body_mass[hid] * d_com ** 2
    if i_yy <= 0:
        raise ValueError(f"m_hand = {hand.m_hand} kg m^2 is below the point-mass part "
                         f"{model.body_mass[hid] * d_com ** 2:.4g} of the MJCF hand")
    model.body_inertia[hid, 1] = i_yy
    tid = model.tendon("hand_handle").id
    model.tendon_stiffness[tid] = hand.k_hand
    model.tendon_damping[tid] = hand.b_hand
    a = activation_for(setup, tau0)
    d = mujoco.MjData(model)
    jw = model.jnt_qposadr[model.joint("wrist").id]
    jh = model.jnt_qposadr[model.joint("handle").id]
    d.qpos[jw] = tau0 / hand.k_hand      # spring carries the initial torque
    d.qpos[jh] = 0.0
    d.act[0] = -tau0 / setup.servo_kp    # servo holds the handle at 0 against the spring
    sim = Simulation(ms, data=d, activation=a)
    try:
        t_ramp = amplitude / velocity
        rec = rollout(sim, duration, excitation=a,
                      controls={"perturbator": lambda t: np.where((t >= onset - 1e-12) & (t < onset + t_ramp - 1e-12),
                                                                  -velocity, 0.0)})
    finally:
        sim.close()
    qw, vw = rec.joint("wrist")
    qh, vh = rec.joint("handle")
    tau = hand.k_hand * (qw - qh) + hand.b_hand * (vw - vh)
    return {"t": rec.t.copy(), "angle": qh.copy(), "angle_velocity": vh.copy(), "wrist": qw.copy(), "torque": tau,
            "force": rec.force[:, 0].copy(), "reference": ramp_reference(rec.t, onset, velocity, amplitude)}


class _EquilibriumMuscle(Muscle):
    """A :class:`Muscle` whose ``initial_state`` is :func:`equilibrium_state` (same parameters)."""

    def __init__(self, base: Muscle):
        super().__init__(base.kind, base.params)

    def initial_state(self, l_mtc: float, activation: float) -> np.ndarray:  # type: ignore[override]
        return equilibrium_state(Muscle(self.kind, self.params), l_mtc, activation)
