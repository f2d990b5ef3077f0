"""Muscle objects, packing of parameters for the kernels, and prescribed-kinematics simulation."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import kernels as K
from .entry import EntryPoints, entry_points
from .kinds import KIND_SUMMARY, KINDS, for_params, params_class, spec
from .packing import thelen_toe
from .params import MuscleParams
from .guard import first_absurd

__all__ = ["Muscle", "SimResult", "create", "simulate", "KINDS", "KIND_SUMMARY", "pack", "thelen_toe", "params_class"]


def pack(prm: MuscleParams) -> np.ndarray:
    """Flat float64 parameter vector read by the kernels (slots named in :mod:`.kernels`), written by
    the packer of the parameter set's kind (:func:`.kinds.for_params`)."""
    return for_params(prm).pack(prm)


class Muscle:
    """One muscle-tendon complex: a parameter set plus the kernels that advance its state.

    Attributes: ``kind`` (one of :data:`KINDS`), ``params`` (frozen dataclass), ``kind_id``
    (kernel dispatch id), ``kernels`` (the kind's compiled entry points, ``KindSpec.kernels``:
    ``init``, ``step``, ``evaluate``, ``run``), ``p`` (packed parameters), ``state_size``,
    ``table_size`` (of which the last values are derived tables, ``KindSpec.table_size``).
    """

    def __init__(self, kind: str, params: MuscleParams):
        ks = spec(kind)
        if for_params(params).params is not ks.params:
            raise TypeError(f"muscle kind {kind!r} takes {ks.params.__name__}, got {type(params).__name__}")
        self.kind = kind
        self.params = params
        self.kind_id = ks.code
        self.p = ks.pack(params)
        self.state_size = ks.state_size(params)
        self.table_size = ks.table_size(params)

    @property
    def kernels(self) -> EntryPoints:
        """The kind's compiled entry points (``KindSpec.kernels``; not an attribute, so that a
        pickled muscle carries no compiled code)."""
        return entry_points(self.kind_id)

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
        self.kernels.init(self.p, s, l_mtc, a)
        return s

    def srs_onset(self, state: np.ndarray) -> None:
        """Mark now as the stretch onset of a ``hill_srs`` muscle's short-range stiffness element: its
        reference becomes the current CE length (``state`` is changed in place; the element is unstrained
        after it, :mod:`.srs`). The turnover variant has no fixed reference and other kinds no element:
        nothing changes."""
        if self.kind_id == K.KIND_HILL_SRS and self.p[K.P_SRS_ONSET] != 0.0:
            state[K.S_SRS_X] = 0.0

    def step(self, state: np.ndarray, l_mtc_next: float, v_mtc: float, u: float, dt: float, *,
             u_is_activation: bool = False) -> np.ndarray:
        """Advance ``state`` in place by ``dt`` (s); returns the outputs at the end of the step."""
        out = np.empty(K.N_OUT)
        self.kernels.step(self.p, state, float(l_mtc_next), float(v_mtc), float(u),
                   bool(u_is_activation), float(dt), out)
        return out

    def evaluate(self, state: np.ndarray, l_mtc: float) -> np.ndarray:
        """Outputs (:data:`N_OUT` values, slots ``OUT_*``) of ``state`` at MTC length ``l_mtc``."""
        out = np.empty(K.N_OUT)
        self.kernels.evaluate(self.p, state, float(l_mtc), out)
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
    """Make a muscle of ``kind``, one of :data:`KINDS` (the table :mod:`.kinds`; ``musclesim list
    --kinds``): ``"huxley"``, ``"hill_expanded"``, ``"hill_simple"``, ``"huxley_thesis"`` (Huxley with
    the thesis's numerics: random bins, forward Euler, no drift correction; :class:`HuxleyThesisParams`),
    ``"huxley_dm"`` (Zahalak's distribution-moment approximation of Huxley: three moments, Gaussian
    closure; :class:`HuxleyDMParams`), ``"hill_srs"`` (Hill_expanded plus the short-range stiffness
    element of De Groote et al. 2017; :class:`HillSrsParams`).

    ``overrides`` are field names of the kind's parameter class (:func:`params_class`), e.g.
    ``f_max=900.0, l_ce_opt=0.28, n_bins=1200, tendon="rigid", parallel_element=False,
    force_length=False, force_velocity=False``. Hill_simple is Hill_expanded with
    ``tendon="rigid"`` and ``parallel_element=False`` (its ``KindSpec.base``; both may still be
    overridden).
    """
    ks = spec(kind)
    return Muscle(kind, ks.make_params(**overrides))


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


def simulate(muscle: Muscle, t: Any, l_mtc: Any, *, excitation: Any = None, activation: Any = None,
             srs_onset: float | None = None) -> SimResult:
    """Drive ``muscle`` with prescribed MTC length ``l_mtc(t)`` (m) and excitation or activation.

    ``t`` (s) must be strictly increasing; the MTC velocity over each interval is the finite
    difference of ``l_mtc``, i.e. ``l_mtc`` is taken piecewise linear. An excitation is held
    constant over ``[t_k, t_k+1)``. The run starts from the isometric equilibrium at ``l_mtc[0]``
    with activation ``activation[0]`` (or ``excitation[0]``). ``srs_onset`` (s): the stretch onset
    of a ``hill_srs`` element (:meth:`Muscle.srs_onset` at the first ``t_k >= srs_onset``; default:
    the start). Returns a :class:`SimResult`.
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
    k0 = 0 if srs_onset is None else int(np.searchsorted(t, float(srs_onset) - 1e-12 * max(1.0, abs(t[-1]))))
    if 0 < k0 < n:  # to the onset, mark it, then on (the sample at the onset shows the marked state)
        bad = muscle.kernels.run(muscle.p, s, t[:k0 + 1], l[:k0 + 1], u[:k0 + 1], is_act, out[:k0 + 1])
        if bad < 0:
            muscle.srs_onset(s)
            bad = muscle.kernels.run(muscle.p, s, t[k0:], l[k0:], u[k0:], is_act, out[k0:])
            bad = bad + k0 if bad >= 0 else bad
    else:
        bad = muscle.kernels.run(muscle.p, s, t, l, u, is_act, out)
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
