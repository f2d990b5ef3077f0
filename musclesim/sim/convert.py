"""Turn MuJoCo's own muscles into musclesim plugin muscles: :func:`convert`.

Every actuator of an ``MjSpec`` whose dynamics, gain and bias are all MuJoCo's muscle ones (a
``<muscle>``, or a ``<general>`` with ``dyntype="muscle" gaintype="muscle" biastype="muscle"``)
becomes an ``<actuator><plugin>`` of a musclesim kind on the same transmission, with the same
``ctrl`` (excitation), gear and control range; every other actuator is left as it is. Parameters
come from MuJoCo's compiled model (docs/models.md, "MuJoCo's muscle -> musclesim"):

* ``f_max`` = ``force``, or ``scale / acc0`` where ``force < 0`` (``acc0`` as MuJoCo computes it);
* ``l_ce_opt`` = L0 = (lengthrange1 - lengthrange0) / (range1 - range0), MuJoCo's optimal length;
* the tendon length MuJoCo's rigid tendon implies, lengthrange0 - range0 L0, as the tendon slack
  length (``l_se_slack``, ``l_t``); where it is below :data:`MIN_TENDON` L0, a ``length_offset``
  lengthens the MTC so that the tendon is :data:`MIN_TENDON` L0 and the fibre length is unchanged;
  where the model reaches actuator lengths at which MuJoCo's normalisation gives a fibre shorter
  than :data:`MIN_FIBRE` L0 (:func:`length_extremes`), the MTC is lengthened further, moving that
  muscle's force-length curve (reported);
* ``fl_width``: the Gaussian closest (least squares) to MuJoCo's force-length curve over the
  muscle's working range (its lengthrange, widened to the lengths found in the model's poses);
* the parallel element: slack at MuJoCo's L = 1 (bias parameters); shape and strain the Thelen
  exponential closest (least squares) to MuJoCo's passive force over the part of the working range
  beyond L = 1; where that part is shorter than :data:`MIN_PASSIVE_SPAN` L0, the exponential through
  MuJoCo's passive force at L = b = (1 + lmax)/2 (0.5 ``fpmax`` F0) and L = lmax (1.5 ``fpmax`` F0);
* Hill kinds: ``v_vm`` = ``vmax`` L0, ``v_ml`` = ``fvmax``;
* ``t_act``, ``t_deact`` = ``timeconst``.
"""

from __future__ import annotations

import dataclasses
import math
import os
from pathlib import Path
from typing import Any, Mapping

import mujoco
import numpy as np

from musclesim.muscles import KINDS, create

from .errors import ModelFileError, SpecError
from .plugin import CONFIG_EXTRA, INTEGRATORS, plugin_name, register
from .plugin_model import config_of

__all__ = ["convert", "convert_with_report", "source_spec", "isometric", "MuJoCoMuscle", "MuscleMapping", "mujoco_muscles", "map_muscle",
           "MIN_TENDON", "MIN_FIBRE", "KEEP", "length_extremes"]

#: smallest tendon slack length given to a converted muscle, in units of its L0 (see module doc)
MIN_TENDON = 0.05
#: shortest fibre length (in L0) a converted muscle is given at the shortest actuator length found
MIN_FIBRE = 0.05
#: random poses in the joints' ranges in which the shortest actuator lengths are looked for
POSES = 64
#: shortest stretch of the working range beyond L = 1 (in L0) over which the passive curve is fitted
MIN_PASSIVE_SPAN = 0.05
#: samples of the lengthrange for the fits
N_FIT = 201
#: the kind value that leaves a muscle as MuJoCo's own
KEEP = "mujoco"
_LN2 = math.log(2.0)
_CROSS_BRIDGE = ("huxley", "huxley_thesis", "huxley_dm")
_HILL = ("hill_expanded", "hill_simple", "hill_srs")


@dataclasses.dataclass(frozen=True)
class MuJoCoMuscle:
    """One MuJoCo muscle actuator of a compiled model, its parameters as MuJoCo uses them.

    ``gain`` and ``bias`` are the 9 muscle parameters (range0, range1, force, scale, lmin, lmax,
    vmax, fpmax, fvmax) of ``gainprm`` / ``biasprm``; ``force`` and ``bias_force`` are resolved
    (``scale / acc0`` where the stored force is negative). Lengths in m, forces in N, times in s."""

    index: int
    name: str
    gain: tuple[float, ...]
    bias: tuple[float, ...]
    lengthrange: tuple[float, float]
    acc0: float
    timeconst: tuple[float, float]
    tausmooth: float
    gear: float
    #: the shortest and longest actuator lengths (m) seen in the model's poses (:func:`length_extremes`)
    shortest: float | None = None
    longest: float | None = None

    @property
    def working_range(self) -> tuple[float, float]:
        """The actuator lengths (m) the muscle works at: ``lengthrange``, widened to the lengths found in
        the model's poses (MyoSuite's stored ``lengthrange`` does not always cover them)."""
        lo, hi = self.lengthrange
        if self.shortest is not None:
            lo, hi = min(lo, self.shortest), max(hi, self.longest)
        return lo, hi

    @property
    def force(self) -> float:
        """F0 (N): ``force``, or ``scale / acc0`` where ``force < 0`` (MuJoCo's rule)."""
        return _resolved_force(self.gain, self.acc0)

    @property
    def bias_force(self) -> float:
        """The passive force's F0 (N), from ``biasprm``."""
        return _resolved_force(self.bias, self.acc0)

    @property
    def L0(self) -> float:
        """MuJoCo's optimal fibre length (m): (lengthrange1 - lengthrange0) / (range1 - range0)."""
        return (self.lengthrange[1] - self.lengthrange[0]) / (self.gain[1] - self.gain[0])

    @property
    def tendon_length(self) -> float:
        """The rigid tendon length (m) MuJoCo's normalisation implies: lengthrange0 - range0 L0."""
        return self.lengthrange[0] - self.gain[0] * self.L0

    @property
    def optimal_actuator_length(self) -> float:
        """The actuator length (m) at which MuJoCo's normalised length L is 1 (peak active force)."""
        return self.lengthrange[0] + (1.0 - self.gain[0]) * self.L0

    def active(self, length: float, velocity: float = 0.0) -> float:
        """MuJoCo's active force (N, >= 0) at full activation: -``mju_muscleGain``."""
        return -mujoco.mju_muscleGain(length, velocity, np.asarray(self.lengthrange), self.acc0,
                                      np.asarray(self.gain))

    def passive(self, length: float) -> float:
        """MuJoCo's passive force (N, >= 0): -``mju_muscleBias``."""
        return -mujoco.mju_muscleBias(length, np.asarray(self.lengthrange), self.acc0, np.asarray(self.bias))


def _resolved_force(prm, acc0: float) -> float:
    return float(prm[2]) if prm[2] >= 0 else float(prm[3]) / max(float(acc0), mujoco.mjMINVAL)


def _is_muscle(model: mujoco.MjModel, i: int) -> bool:
    return (model.actuator_dyntype[i] == mujoco.mjtDyn.mjDYN_MUSCLE
            and model.actuator_gaintype[i] == mujoco.mjtGain.mjGAIN_MUSCLE
            and model.actuator_biastype[i] == mujoco.mjtBias.mjBIAS_MUSCLE)


def length_extremes(model: mujoco.MjModel, poses: int = POSES, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """The shortest and longest length (m) of each actuator over the model's poses: ``qpos0``, its keyframes and
    ``poses`` poses with every limited hinge and slide joint drawn uniformly in its range (seeded).
    MyoSuite's stored ``lengthrange`` does not always cover its joints' ranges (docs/models.md)."""
    d = mujoco.MjData(model)
    rng = np.random.default_rng(seed)
    limited = [j for j in range(model.njnt) if model.jnt_limited[j]
               and model.jnt_type[j] in (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE)]
    out, top = np.full(model.nu, np.inf), np.full(model.nu, -np.inf)
    for k in range(-1, model.nkey + poses):
        if 0 <= k < model.nkey:
            mujoco.mj_resetDataKeyframe(model, d, k)
        else:
            mujoco.mj_resetData(model, d)
            if k >= model.nkey:
                for j in limited:
                    d.qpos[model.jnt_qposadr[j]] = rng.uniform(*model.jnt_range[j])
        mujoco.mj_kinematics(model, d)
        mujoco.mj_comPos(model, d)
        mujoco.mj_tendon(model, d)
        mujoco.mj_transmission(model, d)
        out = np.minimum(out, d.actuator_length)
        top = np.maximum(top, d.actuator_length)
    return out, top


def mujoco_muscles(model: mujoco.MjModel, *, poses: int = POSES) -> list[MuJoCoMuscle]:
    """Every MuJoCo muscle actuator of compiled ``model`` (dynamics, gain and bias all muscle), with
    its shortest and longest lengths over ``poses`` random poses (:func:`length_extremes`; 0: not looked for)."""
    out = []
    shortest, longest = length_extremes(model, poses) if poses else (None, None)
    for i in range(model.nu):
        if not _is_muscle(model, i):
            continue
        out.append(MuJoCoMuscle(
            index=i, name=mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, i) or f"#{i}",
            gain=tuple(float(x) for x in model.actuator_gainprm[i, :9]),
            bias=tuple(float(x) for x in model.actuator_biasprm[i, :9]),
            lengthrange=(float(model.actuator_lengthrange[i, 0]), float(model.actuator_lengthrange[i, 1])),
            acc0=float(model.actuator_acc0[i]),
            timeconst=(float(model.actuator_dynprm[i, 0]), float(model.actuator_dynprm[i, 1])),
            tausmooth=float(model.actuator_dynprm[i, 2]), gear=float(model.actuator_gear[i, 0]),
            shortest=None if shortest is None else float(shortest[i]),
            longest=None if longest is None else float(longest[i])))
    return out


@dataclasses.dataclass
class MuscleMapping:
    """The conversion of one muscle: its kind, the parameter values (``values``, before the
    plugin's own keys), ``length_offset`` (m), and what was mapped, assumed or left out, one line
    each (``mapped``, ``assumed``, ``unmapped``)."""

    muscle: MuJoCoMuscle
    kind: str
    values: dict[str, Any]
    length_offset: float = 0.0
    #: how far (in L0) the force-length curve was moved to keep the fibre positive (0: not moved)
    shift: float = 0.0
    mapped: list[str] = dataclasses.field(default_factory=list)
    assumed: list[str] = dataclasses.field(default_factory=list)
    unmapped: list[str] = dataclasses.field(default_factory=list)

    def lines(self) -> list[str]:
        """Human-readable report lines (for ``musclesim convert``)."""
        out = [f"{self.muscle.name}: MuJoCo muscle -> musclesim.{self.kind}"]
        out += [f"  mapped   {s}" for s in self.mapped]
        out += [f"  assumed  {s}" for s in self.assumed]
        out += [f"  unmapped {s}" for s in self.unmapped]
        return out


def _bad(mm: MuJoCoMuscle, what: str) -> SpecError:
    return SpecError(f"convert: muscle '{mm.name}': {what}")


def _samples(mm: MuJoCoMuscle) -> np.ndarray:
    return np.linspace(*mm.working_range, N_FIT)


def _fl_width(mm: MuJoCoMuscle) -> float:
    """The Gaussian width (m) closest to MuJoCo's force-length curve over the working range."""
    from scipy.optimize import minimize_scalar

    lengths = _samples(mm)
    target = np.array([mm.active(x) for x in lengths]) / mm.force
    d = lengths - mm.optimal_actuator_length  # l_ce - L0 (rigid tendon)
    L0 = mm.L0
    cost = lambda w: float(np.sum((np.exp(-(d / w) ** 2) - target) ** 2))
    return float(minimize_scalar(cost, bounds=(0.02 * L0, 20.0 * L0), method="bounded",
                                 options={"xatol": 1e-10 * L0}).x)


def _passive(mm: MuJoCoMuscle, f_max: float, tendon: float) -> tuple[dict[str, Any], list[str]]:
    """Parallel-element values (see module doc): F_PE = f_max A (e^(c eps) - 1), eps = l_ce / slack - 1,
    A = 1 / (e^k - 1), c = k / e0."""
    b = mm.bias
    fp = b[7] * mm.bias_force / f_max  # MuJoCo's passive force is fp f_max FP(L), FP(b) = 1/2, FP(lmax) = 3/2
    if fp <= 0.0:
        return {"parallel_element": False}, ["parallel_element = false (fpmax = 0: no passive force)"]
    L0b = (mm.lengthrange[1] - mm.lengthrange[0]) / (b[1] - b[0])
    slack = mm.lengthrange[0] + (1.0 - b[0]) * L0b - tendon  # fibre length at the bias's L = 1
    if slack <= 0.0:
        raise _bad(mm, f"the passive force starts at a fibre length {slack:.6g} m <= 0 (biasprm range "
                       f"{b[0]:g} {b[1]:g}); cannot map it")
    eps_b = 0.5 * (b[5] - 1.0) * L0b / slack  # PE strain at L = b = (1 + lmax)/2; lmax is at 2 eps_b
    if eps_b <= 0.0:
        raise _bad(mm, f"lmax = {b[5]:g} <= 1: MuJoCo's passive force is undefined; allowed lmax > 1")
    # the knots: (e^(2c eps_b) - 1) / (e^(c eps_b) - 1) = 3 gives e^(c eps_b) = 2, A = 1.5 fp / 3
    c, A = _LN2 / eps_b, 0.5 * fp
    how = (f"exponential through MuJoCo's passive force 0.5 fpmax F0 at L = (1 + lmax)/2 and 1.5 fpmax F0 "
           f"at L = lmax = {b[5]:g}")
    lengths = _samples(mm)
    eps = (lengths - tendon) / slack - 1.0
    beyond = eps > 0.0
    span = (mm.working_range[1] - tendon - slack) / mm.L0
    if span >= MIN_PASSIVE_SPAN:
        from scipy.optimize import least_squares

        target = np.array([mm.passive(x) for x in lengths[beyond]]) / f_max
        e = eps[beyond]
        res = least_squares(lambda q: np.exp(q[1]) * np.expm1(np.exp(q[0]) * e) - target, [math.log(c), math.log(A)],
                            xtol=1e-12, ftol=1e-12)
        c, A = float(np.exp(res.x[0])), float(np.exp(res.x[1]))
        how = (f"Thelen exponential closest to MuJoCo's passive force over the working range beyond L = 1 "
               f"({span:.3g} L0)")
    shape = math.log1p(1.0 / A)
    strain = shape / c
    return ({"parallel_element": True, "l_pe_slack": slack, "pe_shape": shape, "pe_strain": strain},
            [f"l_pe_slack = {slack:.6g} m (fibre length at MuJoCo's L = 1)",
             f"pe_shape = {shape:.6g}, pe_strain = {strain:.6g} ({how})"])


def map_muscle(mm: MuJoCoMuscle, kind: str) -> MuscleMapping:
    """The musclesim parameters of kind ``kind`` for MuJoCo muscle ``mm`` (docs/models.md)."""
    if kind not in KINDS:
        raise SpecError(f"convert: muscle '{mm.name}': kind '{kind}' is not a musclesim kind; allowed: "
                        f"{', '.join(KINDS)} or '{KEEP}' (keep MuJoCo's muscle)")
    g = mm.gain
    if not g[1] > g[0]:
        raise _bad(mm, f"range = {g[0]:g} {g[1]:g}: allowed range0 < range1")
    if not mm.lengthrange[1] > mm.lengthrange[0]:
        raise _bad(mm, f"lengthrange = {mm.lengthrange[0]:g} {mm.lengthrange[1]:g} m: must be increasing "
                       "(MuJoCo computes it at compile unless it is given; give lengthrange or compile with "
                       "<compiler><lengthrange mode=\"muscle\"/>)")
    f_max, L0 = mm.force, mm.L0
    if not (math.isfinite(f_max) and f_max > 0.0):
        raise _bad(mm, f"F0 = {f_max:g} N (force {g[2]:g}, scale {g[3]:g}, acc0 {mm.acc0:g}): allowed (0, inf)")
    if not 0.0 <= g[4] < 1.0 < g[5]:
        raise _bad(mm, f"lmin, lmax = {g[4]:g}, {g[5]:g}: allowed 0 <= lmin < 1 < lmax")
    m = MuscleMapping(mm, kind, {})
    v = m.values
    src = "scale / acc0" if g[2] < 0 else "force"
    v["f_max"] = f_max
    m.mapped.append(f"f_max = {f_max:.6g} N ({src})")
    v["l_ce_opt"] = L0
    m.mapped.append(f"l_ce_opt = {L0:.6g} m (L0 = (lengthrange1 - lengthrange0) / (range1 - range0))")
    width = _fl_width(mm)
    v["fl_width"] = width
    m.mapped.append(f"fl_width = {width:.6g} m (the Gaussian closest to MuJoCo's force-length curve over the "
                    f"working range {mm.working_range[0]:.6g} - {mm.working_range[1]:.6g} m, lmin {g[4]:g}, "
                    f"lmax {g[5]:g})")
    tendon = mm.tendon_length
    if tendon < MIN_TENDON * L0:
        m.length_offset = MIN_TENDON * L0 - tendon
        m.assumed.append(f"length_offset = {m.length_offset:.6g} m: MuJoCo's range implies a tendon of "
                         f"{tendon:.6g} m, below {MIN_TENDON:g} L0; the MTC is lengthened so that the tendon is "
                         f"{MIN_TENDON:g} L0 and the fibre length is unchanged")
        tendon = MIN_TENDON * L0
    if mm.shortest is not None and mm.shortest - mm.tendon_length < MIN_FIBRE * L0:
        fibre = (mm.shortest - mm.tendon_length) / L0
        m.shift = MIN_FIBRE - fibre
        m.length_offset += m.shift * L0
        m.assumed.append(f"length_offset += {m.shift * L0:.6g} m ({m.shift:.3g} L0): at the shortest actuator length "
                         f"found in the joints' ranges, {mm.shortest:.6g} m (lengthrange {mm.lengthrange[0]:.6g} - "
                         f"{mm.lengthrange[1]:.6g} m), MuJoCo's normalisation gives a fibre length of {fibre:.3g} L0; "
                         f"the MTC is lengthened so that it is {MIN_FIBRE:g} L0, which moves this muscle's "
                         f"force-length curve {m.shift:.3g} L0 towards shorter actuator lengths")
    v["l_se_slack"] = tendon
    if kind == "hill_simple":
        v["l_t"] = tendon
        m.mapped.append(f"l_t = l_se_slack = {tendon:.6g} m (rigid tendon: lengthrange0 - range0 L0)")
        m.unmapped.append("passive force (fpmax): hill_simple has no parallel element; use hill_expanded")
    else:
        m.mapped.append(f"l_se_slack = {tendon:.6g} m (MuJoCo's rigid tendon length lengthrange0 - range0 L0)")
        m.assumed.append("a compliant tendon (musclesim's default se_strain = 0.06 at F_max); MuJoCo's is rigid "
                         "(override tendon = 'rigid' or a small se_strain for a like-for-like muscle)")
        if kind in INTEGRATORS:
            m.assumed.append(f"integrator = {next(iter(INTEGRATORS[kind]))} (the plugin's default, with error-"
                             "controlled sub-steps; override integrator = 'backward_euler' for the thesis's step)")
        pe, lines = _passive(mm, f_max, mm.tendon_length)
        v.update(pe)
        m.mapped += lines
    v["t_act"], v["t_deact"] = mm.timeconst
    m.mapped.append(f"t_act = {mm.timeconst[0]:g} s, t_deact = {mm.timeconst[1]:g} s (timeconst)")
    m.unmapped.append("MuJoCo scales its time constants with activation (t_act (0.5 + 1.5 a), "
                      "t_deact / (0.5 + 1.5 a)); musclesim's are constant (equal at a = 1/3)")
    if mm.tausmooth > 0.0:
        m.unmapped.append(f"tausmooth = {mm.tausmooth:g} (musclesim switches time constants sharply)")
    if kind in _HILL:
        v["v_vm"] = g[6] * L0
        m.mapped.append(f"v_vm = {g[6] * L0:.6g} m/s (vmax L0, vmax = {g[6]:g} L0/s)")
        if g[8] > 1.0:
            v["v_ml"] = g[8]
            m.mapped.append(f"v_ml = {g[8]:g} (fvmax)")
        else:
            m.unmapped.append(f"fvmax = {g[8]:g} <= 1 (musclesim's v_ml must exceed 1; default kept)")
        m.unmapped.append("curve shapes: Gaussian force-length and Hill hyperbolae for force-velocity "
                          "(MuJoCo: piecewise quadratics)")
    else:
        m.unmapped.append(f"vmax = {g[6]:g} L0/s, fvmax = {g[8]:g}: a cross-bridge muscle's force-velocity "
                          "curve follows from its rates (the model card's)")
        m.unmapped.append("curve shapes: Gaussian force-length (MuJoCo: piecewise quadratic)")
    if kind == "hill_srs":
        m.assumed.append("short-range stiffness (srs_gamma, srs_range, srs_tau): the model card's defaults")
    if mm.bias[:2] != g[:2] or mm.bias[2:4] != g[2:4]:
        m.assumed.append("gainprm and biasprm differ: active parameters from gainprm, passive from biasprm")
    return m


def _kind_of(name: str, kind: str | Mapping[str, str]) -> str:
    if isinstance(kind, str):
        return kind
    return kind.get(name, kind.get("*", KEEP))


def _check_names(what: str, keys, names: set[str]) -> None:
    unknown = sorted(k for k in keys if k != "*" and k not in names)
    if unknown:
        shown = ", ".join(sorted(names)[:8]) + (", ..." if len(names) > 8 else "")
        raise SpecError(f"convert: {what} names {', '.join(repr(u) for u in unknown)}, not a MuJoCo muscle of "
                        f"the model; its muscles: {shown or 'none'}")


def _extra_value(name: str, key: str, value: Any) -> str:
    if key in ("substeps", "integrator"):
        return str(value)
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise SpecError(f"convert: overrides['{name}']['{key}'] = {value!r}: expected a number") from None
    return repr(x)


def convert_with_report(spec: mujoco.MjSpec, kind: str | Mapping[str, str] = "hill_expanded",
                        overrides: Mapping[str, Mapping[str, Any]] | None = None, *,
                        substeps: str | int = "auto") -> tuple[mujoco.MjSpec, list[MuscleMapping]]:
    """:func:`convert`, also returning each converted muscle's :class:`MuscleMapping` (in actuator order)."""
    register()
    try:
        model = spec.compile()
    except ValueError as exc:
        raise SpecError(f"convert: the model does not compile: {' '.join(str(exc).split())}") from None
    found = mujoco_muscles(model)
    names = {mm.name for mm in found}
    if not isinstance(kind, str):
        _check_names("kind", kind.keys(), names)
        for key, k in kind.items():
            if k != KEEP and k not in KINDS:
                raise SpecError(f"convert: kind['{key}'] = {k!r}: allowed: {', '.join(KINDS)} or '{KEEP}'")
    elif kind not in KINDS and kind != KEEP:
        raise SpecError(f"convert: kind = {kind!r}: allowed: {', '.join(KINDS)} or '{KEEP}'")
    overrides = dict(overrides or {})
    _check_names("overrides", overrides.keys(), names)
    extra_keys = {k for k, _, _ in CONFIG_EXTRA} | {"integrator"}
    out = spec.copy()
    acts = list(out.actuators)
    if len(acts) != model.nu:
        raise SpecError(f"convert: the spec has {len(acts)} actuators but compiles to {model.nu}")
    for mm in found:  # as compiled: MuJoCo would otherwise recompute a kept muscle's range by simulating
        acts[mm.index].lengthrange = np.array(mm.lengthrange)  # the model, plugin muscles included
    mappings: list[MuscleMapping] = []
    groups: dict[tuple, list[tuple[Any, dict[str, str]]]] = {}
    for mm in found:
        k = _kind_of(mm.name, kind)
        if k == KEEP:
            continue
        m = map_muscle(mm, k)
        values = dict(m.values)
        extra = {"length_offset": repr(m.length_offset)}
        for src in ("*", mm.name):
            for key, value in (overrides.get(src) or {}).items():
                if key in extra_keys:
                    extra[key] = _extra_value(src, key, value)
                    m.assumed.append(f"{key} = {value} (override)")
                else:
                    values[key] = value
                    m.assumed.append(f"{key} = {value!r} (override)")
        try:
            muscle = create(k, **values)
        except ValueError as exc:
            raise SpecError(f"convert: muscle '{mm.name}' ({k}): {exc}") from None
        integ = extra.get("integrator")
        if integ is not None:  # the override replaces the default's line
            m.assumed = [a for a in m.assumed if not (a.startswith("integrator = ") and a.endswith("step)"))]
        if integ is not None and integ not in INTEGRATORS.get(k, {}):
            allowed = ", ".join(repr(c) for c in INTEGRATORS.get(k, {})) or "none (the kind has one step)"
            raise SpecError(f"convert: muscle '{mm.name}' ({k}): integrator = {integ!r}: allowed values are {allowed}")
        cfg = config_of(muscle.params, length_offset=float(extra["length_offset"]),
                        initial_activation=float(extra.get("initial_activation", 0.0)),
                        substeps=extra.get("substeps", substeps), integrator=integ)
        mappings.append(m)
        act = acts[mm.index]
        if act.name and act.name != mm.name:
            raise SpecError(f"convert: actuator {mm.index} is '{act.name}' in the spec but '{mm.name}' compiled")
        groups.setdefault((k, tuple(cfg)), []).append((act, cfg))
    used = {p.name for p in out.plugins}
    for n, ((k, _keys), members) in enumerate(sorted(groups.items(), key=lambda kv: kv[0][0])):
        out.activate_plugin(plugin_name(k))
        name = f"musclesim:{k}"
        while name in used:
            name = f"musclesim:{k}:{n}"
            n += 1
        used.add(name)
        inst = out.add_plugin(name=name, plugin_name=plugin_name(k), active=True)
        inst.config = {key: " ".join(c[key] for _, c in members) for key in members[0][1]}
        for act, _ in members:
            _to_plugin(out, act, inst)
    return out, mappings


def _to_plugin(spec: mujoco.MjSpec, act, inst) -> None:
    """Make muscle actuator ``act`` a plugin actuator of ``inst``: no built-in dynamics, gain or bias
    (in the root default class, so that a written and re-read model has none either); its
    transmission, gear and control range stay."""
    ctrlrange, ctrllimited = np.array(act.ctrlrange), act.ctrllimited
    act.classname = spec.default
    act.plugin = inst
    act.plugin.name = inst.name
    act.plugin.active = True
    act.dyntype = mujoco.mjtDyn.mjDYN_NONE
    act.gaintype = mujoco.mjtGain.mjGAIN_FIXED
    act.biastype = mujoco.mjtBias.mjBIAS_NONE
    act.dynprm = np.r_[1.0, np.zeros(len(act.dynprm) - 1)]
    act.gainprm = np.r_[1.0, np.zeros(len(act.gainprm) - 1)]
    act.biasprm = np.zeros(len(act.biasprm))
    act.actlimited = mujoco.mjtLimited.mjLIMITED_FALSE
    act.actearly = False
    act.actdim = -1
    act.ctrlrange = ctrlrange
    act.ctrllimited = ctrllimited


def convert(spec: mujoco.MjSpec, kind: str | Mapping[str, str] = "hill_expanded",
            overrides: Mapping[str, Mapping[str, Any]] | None = None, *, substeps: str | int = "auto") -> mujoco.MjSpec:
    """A copy of ``spec`` in which every MuJoCo muscle actuator is a musclesim plugin muscle.

    ``kind``: a musclesim kind for every muscle, or a mapping muscle name -> kind (``"*"``: every
    muscle not named; a muscle with neither, or with kind ``"mujoco"``, stays MuJoCo's muscle).
    ``overrides``: muscle name (or ``"*"``) -> {parameter: value}, applied after the mapping (any
    field of the kind's parameter set, or ``length_offset``, ``initial_activation``, ``substeps``,
    ``integrator`` (hill_expanded: ``trbdf2``, the default, or ``backward_euler``)).
    ``substeps``: the plugin's muscle sub-steps (``"auto"``: the kind's accurate step, docs/coupling.md).
    The parameter mapping is in the module doc and the model card; :func:`convert_with_report` also
    returns what was mapped and assumed per muscle. Bad input raises :class:`~musclesim.sim.SpecError`
    (one line naming the muscle, key, value and allowed range). The input spec is not changed."""
    return convert_with_report(spec, kind, overrides, substeps=substeps)[0]


def source_spec(name_or_path: str | os.PathLike) -> mujoco.MjSpec:
    """The ``MjSpec`` of an MJCF file, or of a model of the ``myo_sim`` package by name (``myoelbow``,
    ``myoarm``, ...) when it is installed and no such file exists. Its mesh and texture folders are
    made absolute, so that the spec can be written anywhere (``MjSpec.to_xml``)."""
    path = Path(name_or_path)
    if path.is_file():
        try:
            spec = mujoco.MjSpec.from_file(str(path))
        except ValueError as exc:
            raise ModelFileError(f"{path}: not a MuJoCo model: {' '.join(str(exc).split())}") from None
        base = path.resolve().parent
    elif path.suffix.lower() == ".xml" or os.sep in str(name_or_path):
        raise ModelFileError(f"{path}: no such file")
    else:
        try:
            import myo_sim
        except ImportError:
            raise ModelFileError(f"{name_or_path}: no such file, and the myo_sim package (MyoSuite's models) is "
                                 "not installed to look it up as a model name (pip install --no-deps myo-sim==0.2.4)") from None
        try:
            spec = myo_sim.load_spec(str(name_or_path))
        except ValueError as exc:
            raise ModelFileError(f"{name_or_path}: no such file, and {' '.join(str(exc).split())}") from None
        base = Path(spec.modelfiledir or ".")
    for attr in ("meshdir", "texturedir"):
        folder = getattr(spec, attr)
        if folder and not os.path.isabs(folder):
            setattr(spec, attr, str((base / folder).resolve()))
        elif not folder:
            setattr(spec, attr, str(base))
    return spec


def isometric(muscle, lengths, *, length_offset: float = 0.0, activation: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """The isometric MTC force and CE force (N) of musclesim muscle ``muscle`` (a ``Muscle``) at the
    actuator lengths ``lengths`` (m; the MTC length is ``length + length_offset``) and ``activation``."""
    from musclesim.muscles import OUT_F_CE, OUT_FORCE

    force, fce = [], []
    for length in np.asarray(lengths, dtype=float):
        l_mtc = float(length) + length_offset
        out = muscle.evaluate(muscle.initial_state(l_mtc, activation), l_mtc)
        force.append(out[OUT_FORCE])
        fce.append(out[OUT_F_CE])
    return np.asarray(force), np.asarray(fce)
