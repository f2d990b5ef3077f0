"""Muscle objects, packing of parameters for the kernels, and prescribed-kinematics simulation."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import kernels as K
from .guard import first_absurd
from .params import HillParams, HillSrsParams, HuxleyDMParams, HuxleyParams, HuxleyThesisParams, MuscleParams

__all__ = ["Muscle", "SimResult", "create", "simulate", "KINDS", "KIND_SUMMARY", "pack", "thelen_toe", "params_class"]

KINDS = ("huxley", "hill_expanded", "hill_simple", "huxley_thesis", "huxley_dm", "hill_srs")

#: parameter class of each kind (Hill_simple is Hill_expanded with options; see create)
_PARAMS = {"huxley": HuxleyParams, "hill_expanded": HillParams, "hill_simple": HillParams,
           "huxley_thesis": HuxleyThesisParams, "huxley_dm": HuxleyDMParams, "hill_srs": HillSrsParams}


#: one line per kind, for ``musclesim list`` and the docs
KIND_SUMMARY = {
    "huxley": "Huxley cross-bridge CE (Vardy state space, moving finite-volume grid), Thelen tendon and PE",
    "hill_expanded": "Hill-type CE (Stroeve / Winters-Stark force-velocity), compliant tendon and PE",
    "hill_simple": "Hill_expanded with a rigid tendon and no parallel element",
    "huxley_thesis": "control: the Huxley model with the thesis's numerics (random bins, forward Euler)",
    "huxley_dm": "control: Zahalak's distribution-moment approximation of Huxley (3 moments, Gaussian closure)",
    "hill_srs": "control: Hill_expanded plus De Groote et al. 2017's short-range stiffness element",
}


def params_class(kind: str) -> type[MuscleParams]:
    """The parameter dataclass of muscle kind ``kind`` (one of :data:`KINDS`)."""
    if kind not in _PARAMS:
        raise ValueError(f"unknown muscle kind {kind!r}; kinds: {', '.join(KINDS)}")
    return _PARAMS[kind]


def thelen_toe(f_toe: float, shape: float, strain: float) -> tuple[float, float]:
    """Toe strain and normalised linear stiffness of the Thelen tendon ([T] eq. 2.36-2.38).

    They make the curve and its slope continuous at the toe and give F_SE(strain) = F_max."""
    e = math.exp(shape)
    A = f_toe * shape * e - f_toe * e + f_toe + e - 1.0
    eps_toe = f_toe * shape * e * strain / A
    k_lin = A / (strain * (e - 1.0))
    return eps_toe, k_lin


def _pack_shared(prm: MuscleParams, n: int) -> np.ndarray:
    p = np.zeros(n)
    eps_toe, k_lin = thelen_toe(prm.se_f_toe, prm.se_shape, prm.se_strain)
    p[K.P_FMAX] = prm.f_max
    p[K.P_LOPT] = prm.l_ce_opt
    p[K.P_FLW] = prm.fl_width
    p[K.P_USE_FL] = float(prm.force_length)
    p[K.P_RIGID] = float(prm.tendon == "rigid")
    p[K.P_LT] = prm.resolved_l_t
    p[K.P_SE_EXP] = float(prm.se_curve == "exponential")
    p[K.P_SE_SLACK] = prm.resolved_l_se_slack
    p[K.P_SE_SH] = prm.se_shape
    p[K.P_SE_XM] = prm.se_strain
    p[K.P_SE_FTOE] = prm.se_f_toe
    p[K.P_SE_EPS_TOE] = eps_toe
    p[K.P_SE_KLIN] = k_lin
    p[K.P_USE_PE] = float(prm.parallel_element)
    p[K.P_PE_SLACK] = prm.resolved_l_pe_slack
    p[K.P_PE_SH] = prm.pe_shape
    p[K.P_PE_XM] = prm.pe_strain
    p[K.P_TACT] = prm.t_act
    p[K.P_TDEACT] = prm.t_deact
    p[K.P_SE_DEN] = math.exp(prm.se_shape) - 1.0
    p[K.P_PE_DEN] = math.exp(prm.pe_shape) - 1.0
    return p


def _pack_thesis(prm: HuxleyThesisParams) -> np.ndarray:
    """The Huxley slots, then the seeded uniform positions on [-2h, 4h] (ascending); C2 from the
    trapezoid rule over them ([T] eq. 2.33)."""
    p = pack(HuxleyParams(**{f.name: getattr(prm, f.name) for f in dataclasses.fields(HuxleyParams)}))
    rng = np.random.default_rng(int(prm.seed))
    x0 = np.sort(rng.uniform(-2.0 * prm.h, 4.0 * prm.h, int(prm.n_bins)))
    n0 = np.where((x0 > 0.0) & (x0 <= prm.h), prm.f1 / (prm.f1 + prm.g1), 0.0)
    y = x0 * n0
    p[K.P_C2] = prm.f_max / float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(x0)))
    return np.concatenate([p, x0])


def _pack_dm(prm: HuxleyDMParams) -> np.ndarray:
    """The rate slots of ``huxley`` and the DM's isometric moments (the fixed point of its closed
    moment equations, :func:`.huxley_dm.dm_steady_state`); C2 normalises its force to F_max."""
    p = _pack_shared(prm, K.N_P_DM)
    c = prm.f1 / (prm.f1 + prm.g1)
    p[K.P_F1], p[K.P_G1], p[K.P_G2], p[K.P_G3] = prm.f1, prm.g1, prm.g2, prm.g3
    p[K.P_H] = prm.h
    p[K.P_LAM] = prm.lam
    p[K.P_C] = c
    m = K.dm_steady_state(p, 0.0, np.array([c, c / 2.0, c / 3.0]))  # from the Huxley moments
    if not np.all(np.isfinite(m)) or m[0] <= 0.0 or m[1] <= 0.0:
        raise ValueError(f"huxley_dm: no isometric steady state of the moment equations for f1 = {prm.f1:g}, "
                         f"g1 = {prm.g1:g}, g2 = {prm.g2:g}, g3 = {prm.g3:g} 1/s")
    h = prm.h
    p[K.P_DM_Q0], p[K.P_DM_Q1], p[K.P_DM_Q2] = m[0] * h, m[1] * h * h, m[2] * h ** 3
    p[K.P_C2] = prm.f_max / p[K.P_DM_Q1]
    return p


def pack(prm: MuscleParams) -> np.ndarray:
    """Flat float64 parameter vector read by the kernels (slots named in :mod:`.kernels`)."""
    if isinstance(prm, HuxleyThesisParams):
        return _pack_thesis(prm)
    if isinstance(prm, HuxleyDMParams):
        return _pack_dm(prm)
    if isinstance(prm, HuxleyParams):
        p = _pack_shared(prm, K.N_P_HUXLEY)
        nb = int(prm.n_bins)
        dx = 6.0 * prm.h / nb
        c = prm.f1 / (prm.f1 + prm.g1)
        # X of the isometric state on the aligned grid (midpoint rule, exact for x*c on [0, h])
        centres = -2.0 * prm.h + (np.arange(nb) + 0.5) * dx
        x_iso = float(np.sum(centres[(centres >= 0.0) & (centres <= prm.h)]) * c * dx)
        p[K.P_F1], p[K.P_G1], p[K.P_G2], p[K.P_G3] = prm.f1, prm.g1, prm.g2, prm.g3
        p[K.P_H] = prm.h
        p[K.P_LAM] = prm.lam
        p[K.P_NB] = nb
        p[K.P_DX] = dx
        p[K.P_C2] = prm.f_max / x_iso
        p[K.P_C] = c
        return p
    if isinstance(prm, HillSrsParams):
        hill = pack(HillParams(**{f.name: getattr(prm, f.name) for f in dataclasses.fields(HillParams)}))
        p = np.concatenate([hill, np.zeros(K.N_P_HILL_SRS - hill.size)])
        p[K.P_SRS_GAMMA], p[K.P_SRS_RANGE], p[K.P_SRS_TAU] = prm.srs_gamma, prm.srs_range, prm.srs_tau
        return p
    if isinstance(prm, HillParams):
        p = _pack_shared(prm, K.N_P_HILL)
        p[K.P_USE_FV] = float(prm.force_velocity)
        p[K.P_VVM] = prm.resolved_v_vm
        p[K.P_VER] = prm.v_er
        p[K.P_VML] = prm.v_ml
        p[K.P_VSH] = prm.v_sh
        p[K.P_VSHL] = prm.v_shl
        p[K.P_AMIN] = prm.a_min
        return p
    raise TypeError(f"unknown parameter set {type(prm).__name__}")


class Muscle:
    """One muscle-tendon complex: a parameter set plus the kernels that advance its state.

    Attributes: ``kind`` (one of :data:`KINDS`), ``params`` (frozen dataclass), ``kind_id``
    (kernel dispatch id), ``p`` (packed parameters), ``state_size``.
    """

    def __init__(self, kind: str, params: MuscleParams):
        self.kind = kind
        self.params = params
        if isinstance(params, HuxleyThesisParams):
            self.kind_id = K.KIND_HUXLEY_THESIS
        elif isinstance(params, HuxleyDMParams):
            self.kind_id = K.KIND_HUXLEY_DM
        elif isinstance(params, HillSrsParams):
            self.kind_id = K.KIND_HILL_SRS
        else:
            self.kind_id = K.KIND_HUXLEY if isinstance(params, HuxleyParams) else K.KIND_HILL
        self.p = pack(params)
        n_bins = int(params.n_bins) if isinstance(params, HuxleyParams) else 0
        self.state_size = K.state_size(self.kind_id, n_bins)

    @property
    def min_l_mtc(self) -> float:
        """MTC lengths (m) must exceed this: the tendon's slack length (a rigid tendon's length), the MTC
        length at which the contractile element's length reaches zero."""
        prm = self.params
        return prm.resolved_l_t if prm.tendon == "rigid" else prm.resolved_l_se_slack

    @property
    def _tendon_what(self) -> str:
        return "rigid tendon's length l_t" if self.params.tendon == "rigid" else "tendon slack length l_se_slack"

    def __repr__(self) -> str:
        return f"Muscle({self.kind!r}, f_max={self.params.f_max:g} N, l_ce_opt={self.params.l_ce_opt:g} m)"

    def initial_state(self, l_mtc: float, activation: float) -> np.ndarray:
        """State at the isometric equilibrium for MTC length ``l_mtc`` (m) and ``activation``."""
        l_mtc = _finite_scalar("l_mtc", l_mtc)
        a = _finite_scalar("activation", activation)
        if not 0.0 <= a <= 1.0:
            raise ValueError(f"activation = {a!r}: allowed range is [0, 1]")
        if l_mtc <= self.min_l_mtc:
            raise ValueError(f"l_mtc = {l_mtc!r} m: must be > {self.min_l_mtc:g} m, the {self._tendon_what} "
                             f"(shorter, the contractile element would have a negative length)")
        s = np.zeros(self.state_size)
        K.init_any(self.kind_id, self.p, s, l_mtc, a)
        return s

    def step(self, state: np.ndarray, l_mtc_next: float, v_mtc: float, u: float, dt: float, *,
             u_is_activation: bool = False) -> np.ndarray:
        """Advance ``state`` in place by ``dt`` (s); returns the outputs at the end of the step."""
        out = np.empty(K.N_OUT)
        K.step_any(self.kind_id, self.p, state, float(l_mtc_next), float(v_mtc), float(u),
                   bool(u_is_activation), float(dt), out)
        return out

    def evaluate(self, state: np.ndarray, l_mtc: float) -> np.ndarray:
        """Outputs (:data:`N_OUT` values, slots ``OUT_*``) of ``state`` at MTC length ``l_mtc``."""
        out = np.empty(K.N_OUT)
        K.evaluate_any(self.kind_id, self.p, state, float(l_mtc), out)
        return out


_OUT_COLUMN = dict(K.OUTPUTS)
#: the series file's columns (README, "What a results folder holds"): the inputs, then the outputs
_COLUMNS = (("t", "t_s"), ("l_mtc", "l_mtc_m"), ("excitation", "excitation")) + tuple(
    (name, _OUT_COLUMN[name]) for name in ("activation", "force", "f_ce", "f_pe", "f_se", "l_ce", "v_ce", "stiffness"))


@dataclass(frozen=True)
class SimResult:
    """Arrays (shape ``(n,)``, one value per time in ``t``) of a prescribed-kinematics run.

    ``force`` is the MTC force (N); ``v_ce`` is positive for lengthening; ``stiffness`` is the CE
    stiffness dF_CE/dl_CE (N/m) -- for Huxley from the bound population (short-range stiffness).
    ``excitation`` is NaN where activation was prescribed."""

    muscle: str
    t: np.ndarray
    l_mtc: np.ndarray
    excitation: np.ndarray
    activation: np.ndarray
    force: np.ndarray
    f_ce: np.ndarray
    f_pe: np.ndarray
    f_se: np.ndarray
    l_ce: np.ndarray
    v_ce: np.ndarray
    stiffness: np.ndarray

    def as_dict(self) -> dict[str, np.ndarray]:
        """Columns keyed by name with unit, e.g. ``force_N``, ``l_ce_m``."""
        return {col: getattr(self, attr) for attr, col in _COLUMNS}


def create(kind: str, **overrides: Any) -> Muscle:
    """Make a muscle: ``kind`` in ``"huxley"``, ``"hill_expanded"``, ``"hill_simple"``,
    ``"huxley_thesis"`` (Huxley with the thesis's numerics: random bins, forward Euler, no drift
    correction; :class:`HuxleyThesisParams`), ``"huxley_dm"`` (Zahalak's distribution-moment
    approximation of Huxley: three moments, Gaussian closure; :class:`HuxleyDMParams`), ``"hill_srs"``
    (Hill_expanded plus the short-range stiffness element of De Groote et al. 2017; :class:`HillSrsParams`).

    ``overrides`` are parameter/option names of :class:`HuxleyParams` or :class:`HillParams`,
    e.g. ``f_max=900.0, l_ce_opt=0.28, n_bins=1200, tendon="rigid", parallel_element=False,
    force_length=False, force_velocity=False``. Hill_simple is Hill_expanded with
    ``tendon="rigid"`` and ``parallel_element=False`` (both may still be overridden).
    """
    if kind not in KINDS:
        raise ValueError(f"unknown muscle kind {kind!r}; valid kinds: {', '.join(KINDS)}")
    cls = _PARAMS[kind]
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(overrides) - names)
    if unknown:
        raise ValueError(f"unknown parameter(s) {', '.join(unknown)} for muscle kind {kind!r}; valid: "
                         f"{', '.join(sorted(names))}")
    base: dict[str, Any] = {}
    if kind == "hill_simple":
        base = {"tendon": "rigid", "parallel_element": False}
    base.update(overrides)
    return Muscle(kind, cls(**base))


def _finite_scalar(name: str, value: Any) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r}: expected a number") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} = {value!r}: must be finite")
    return v


def _as_series(name: str, value: Any, n: int, lo: float | None = None, hi: float | None = None) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.ndim != 1:
        raise ValueError(f"{name}: expected a scalar or a 1-D array, got shape {arr.shape}")
    if arr.shape[0] != n:
        raise ValueError(f"{name}: length {arr.shape[0]} does not match len(t) = {n}")
    bad = ~np.isfinite(arr)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(f"{name}[{i}] = {float(arr[i])!r}: NaN or inf is not allowed")
    if lo is not None and (arr < lo).any() or hi is not None and (arr > hi).any():
        i = int(np.flatnonzero((arr < (lo if lo is not None else -np.inf)) | (arr > (hi if hi is not None else np.inf)))[0])
        raise ValueError(f"{name}[{i}] = {float(arr[i])!r}: allowed range is [{lo}, {hi}]")
    return np.ascontiguousarray(arr)


def simulate(muscle: Muscle, t: Any, l_mtc: Any, *, excitation: Any = None, activation: Any = None) -> SimResult:
    """Drive ``muscle`` with prescribed MTC length ``l_mtc(t)`` (m) and excitation or activation.

    ``t`` (s) must be strictly increasing; the MTC velocity over each interval is the finite
    difference of ``l_mtc``, i.e. ``l_mtc`` is taken piecewise linear. An excitation is held
    constant over ``[t_k, t_k+1)``. The run starts from the isometric equilibrium at ``l_mtc[0]``
    with activation ``activation[0]`` (or ``excitation[0]``). Returns a :class:`SimResult`.
    """
    if not isinstance(muscle, Muscle):
        raise TypeError(f"muscle must be a Muscle from musclesim.muscles.create(), got {type(muscle).__name__}")
    if (excitation is None) == (activation is None):
        raise ValueError("give exactly one of excitation= or activation=")
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.shape[0] < 2:
        raise ValueError(f"t: expected a 1-D array of at least 2 times (s), got shape {t.shape}")
    t = _as_series("t", t, t.shape[0])
    dt = np.diff(t)
    if (dt <= 0).any():
        i = int(np.flatnonzero(dt <= 0)[0])
        raise ValueError(f"t must be strictly increasing: t[{i}] = {float(t[i])!r}, t[{i + 1}] = {float(t[i + 1])!r}")
    n = t.shape[0]
    l = _as_series("l_mtc", l_mtc, n)
    if (l <= muscle.min_l_mtc).any():
        i = int(np.flatnonzero(l <= muscle.min_l_mtc)[0])
        raise ValueError(f"l_mtc[{i}] = {float(l[i])!r} m: must be > {muscle.min_l_mtc:g} m, the "
                         f"{muscle._tendon_what} (shorter, the contractile element would have a negative length)")
    is_act = activation is not None
    u = _as_series("activation" if is_act else "excitation", activation if is_act else excitation, n, 0.0, 1.0)
    s = muscle.initial_state(l[0], u[0])
    out = np.empty((n, K.N_OUT))
    bad = K.run(muscle.kind_id, muscle.p, s, t, l, u, is_act, out)
    if bad >= 0:
        raise FloatingPointError(f"{muscle.kind} muscle produced a non-finite force at t = {t[bad]:.6g} s "
                                 f"(step {bad}); check the time step and the inputs")
    absurd = first_absurd(out, muscle.params.f_max)  # musclesim.muscles.guard: the one validity rule
    if absurd is not None:
        k, _, _, why = absurd
        raise FloatingPointError(f"{muscle.kind} muscle: {why} at t = {t[k]:.6g} s (step {k}): a numerical "
                                 f"blow-up; reduce the time step (dt = {t[min(k, n - 1)] - t[max(k - 1, 0)]:.3g} s "
                                 f"there) or check the inputs")
    return SimResult(muscle=muscle.kind, t=t, l_mtc=l,
                     excitation=np.full(n, np.nan) if is_act else u,
                     **{name: out[:, i].copy() for i, name in enumerate(K.OUTPUT_NAMES)})
