"""Parameter sets of the muscle models, as frozen dataclasses.

Every field carries its unit, its default and the source of the default in ``field.metadata``
(``unit``, ``source``) and is validated when the object is built: a bad value raises
``ValueError`` naming the field, the value and the allowed range. Derived lengths that depend on
``l_ce_opt`` (slack lengths, the rigid tendon length) default to ``None`` and are resolved by the
``resolved_*`` properties, so overriding ``l_ce_opt`` moves them along.

All quantities are SI: metres, seconds, newtons. Velocities are positive for lengthening.

Sources (full references in ``docs/models.md``):

* [T]  Gruendemann, MSc thesis (seed 001), tables A.1-A.3 and sections 2.1-2.3.
* [V]  Vardy et al., Huxley state-space muscle-tendon model (seed 000; thesis ref. [11]).
* [Th] Thelen 2003, J. Biomech. Eng. 125:70-77 (tendon and passive curves).
* [S]  Stroeve 1998, Acta Psychologica 100:117-131 (Hill parameters, thesis table A.2).
* [RZ] Raasch & Zajac 1999 (first-order activation; time constants from [S]).
* [Z]  Zahalak 1981, Math. Biosci. 55:89-114 (distribution-moment approximation; [T] ref. 39).
* [DG] De Groote, Allen & Ting 2017, J. Biomech. 55:71-77 (short-range stiffness of ``hill_srs``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

from ..ranges import OutOfRange, check_number
from .bounds import implausible

__all__ = ["MuscleParams", "CrossBridgeParams", "HuxleyParams", "HuxleyThesisParams", "HuxleyDMParams", "HillParams",
           "HillSrsParams", "describe", "unused_parameters"]

_INF = math.inf


def _f(default: Any, unit: str, source: str, lo: float | None = None, hi: float | None = None,
       lo_open: bool = True, hi_open: bool = False, doc: str = "") -> Any:
    return field(default=default, metadata={"unit": unit, "source": source, "lo": lo, "hi": hi,
                                            "lo_open": lo_open, "hi_open": hi_open, "doc": doc})


def _check_range(cls_name: str, f: dataclasses.Field, value: Any) -> None:
    """``value`` must have the field's declared type (``None`` only where the field allows it: the
    derived lengths), and a number must be finite and in the field's range."""
    md = f.metadata
    declared = str(f.type)
    if value is None:
        if "None" in declared:
            return
        raise ValueError(f"{cls_name}.{f.name} = None: expected a number in {md.get('unit', '')} "
                         f"(default {f.default!r})")
    if declared == "bool":
        if not isinstance(value, bool):
            raise ValueError(f"{cls_name}.{f.name} = {value!r}: expected True or False")
        return
    if declared == "str":
        if not isinstance(value, str):
            raise ValueError(f"{cls_name}.{f.name} = {value!r}: expected a string")
        return
    unit = md.get("unit", "")
    try:
        check_number(value, lo=md.get("lo"), hi=md.get("hi"), lo_open=md.get("lo_open", True),
                     hi_open=md.get("hi_open", False), unit=unit)
    except OutOfRange as exc:
        if exc.reason == "range":  # the unit beside the value: "f_max = 0.0 N: allowed range is (0, inf)"
            raise ValueError(f"{cls_name}.{f.name} = {value!r} {unit}: allowed range is {exc.allowed}") from None
        raise ValueError(f"{cls_name}.{f.name} = {value!r}: {exc}") from None
    why = implausible(float(value), unit) if md.get("hi") is None else None  # musclesim.muscles.bounds
    if why is not None:
        raise ValueError(f"{cls_name}.{f.name} = {value!r}: {why}")


_TENDON = ("compliant", "rigid")
_SE_CURVES = ("thelen", "exponential")


@dataclass(frozen=True)
class MuscleParams:
    """Parameters shared by all three muscle models (SI units)."""

    f_max: float = _f(1.0, "N", "[T] 2.3: Exp 1 normalises with f_max = 1", lo=0.0)
    l_ce_opt: float = _f(0.26716, "m", "[T] 2.3.1, Exp 1a; table A.3 region 3 (long muscle)", lo=0.0)
    # Gaussian force-length width, F_L = exp(-((l_ce - l_ce_opt) / fl_width)**2)  ([T] eq. 2.2)
    fl_width: float = _f(0.1225, "m", "[T] eq. 2.3 with [S] L_sh = 0.6 and the bi-articular muscle's "
                         "length range (0.025 + 0.04 m) * pi, the muscle whose neutral length Exp 1 uses; "
                         "gap filled, see docs/models.md", lo=0.0)
    # series elastic element (tendon)
    tendon: str = _f("compliant", "-", "[T] options: compliant (SE) or rigid (fixed length l_t)")
    se_curve: str = _f("thelen", "-", "thelen: [Th] toe + linear ([T] eq. 2.34-2.38); exponential: "
                       "[S]/[T] eq. 2.8 (pure exponential reaching f_max at se_strain)")
    l_se_slack: float | None = _f(None, "m", "[T] table A.1: 0.2 * l_ce_opt", lo=0.0)
    se_shape: float = _f(3.0, "-", "[Th] k_toe = 3 (table A.1 columns read as swapped, seed-notes)", lo=0.0)
    se_strain: float = _f(0.06, "-", "[T] 2.3.1: SE_xm raised from 0.04 to 0.06", lo=0.0, hi=1.0)
    se_f_toe: float = _f(0.33, "-", "[Th], [T] table A.1 SE_ftoe = 0.33 (normalised toe force)", lo=0.0, hi=1.0,
                         hi_open=True)
    l_t: float | None = _f(None, "m", "rigid tendon length; default l_se_slack ([T] eq. 2.14)", lo=0.0)
    # parallel elastic element
    parallel_element: bool = _f(True, "-", "[T] option (Hill_simple has none)")
    l_pe_slack: float | None = _f(None, "m", "[T] table A.1: 1.3 * l_ce_opt", lo=0.0)
    pe_shape: float = _f(5.0, "-", "[Th] k_PE = 5 (table A.1 read as swapped)", lo=0.0)
    pe_strain: float = _f(0.6, "-", "[Th] passive strain at f_max 0.6 (table A.1 read as swapped)", lo=0.0)
    force_length: bool = _f(True, "-", "[T] option: Gaussian F_L on/off")
    # activation dynamics  da/dt = (u - a) / tau,  tau = t_act if u > a else t_deact
    t_act: float = _f(0.040, "s", "[S] via [T] 2.2.2 (theta_act = 40 ms)", lo=0.0)
    t_deact: float = _f(0.070, "s", "[S] via [T] 2.2.2 (theta_deact = 70 ms)", lo=0.0)

    def __post_init__(self) -> None:
        name = type(self).__name__
        for f in dataclasses.fields(self):
            _check_range(name, f, getattr(self, f.name))
        if self.tendon not in _TENDON:
            raise ValueError(f"{name}.tendon = {self.tendon!r}: allowed values are {', '.join(_TENDON)}")
        if self.se_curve not in _SE_CURVES:
            raise ValueError(f"{name}.se_curve = {self.se_curve!r}: allowed values are {', '.join(_SE_CURVES)}")

    # ---- derived values -------------------------------------------------------------------
    @property
    def resolved_l_se_slack(self) -> float:
        """Tendon slack length (m): ``l_se_slack``, or 0.2 ``l_ce_opt`` when unset."""
        return 0.2 * self.l_ce_opt if self.l_se_slack is None else float(self.l_se_slack)

    @property
    def resolved_l_pe_slack(self) -> float:
        """Parallel-element slack length (m): ``l_pe_slack``, or 1.3 ``l_ce_opt`` when unset."""
        return 1.3 * self.l_ce_opt if self.l_pe_slack is None else float(self.l_pe_slack)

    @property
    def resolved_l_t(self) -> float:
        """Hill_simple's tendon length (m): ``l_t``, or the tendon slack length when unset."""
        return self.resolved_l_se_slack if self.l_t is None else float(self.l_t)

    def replace(self, **changes: Any) -> "MuscleParams":
        """A copy with ``changes`` applied (``dataclasses.replace``)."""
        return dataclasses.replace(self, **changes)


@dataclass(frozen=True)
class CrossBridgeParams(MuscleParams):
    """The Huxley (1957) cross-bridge rates and geometry, shared by ``huxley`` (:class:`HuxleyParams`)
    and its distribution-moment approximation ``huxley_dm`` (:class:`HuxleyDMParams`)."""

    f1: float = _f(275.8722, "1/s", "[V] estimated set, [T] table A.1", lo=0.0)
    g1: float = _f(176.6001, "1/s", "[V], [T] table A.1", lo=0.0)
    g2: float = _f(1065.6713, "1/s", "[V], [T] table A.1", lo=0.0)
    g3: float = _f(305.0962, "1/s", "[V], [T] table A.1", lo=0.0, lo_open=False)
    h: float = _f(2.8418e-8, "m", "[V], [T] table A.1 (maximum bond length)", lo=0.0)
    s: float = _f(2.6e-6, "m", "[V], [T] table A.1 (sarcomere length; lambda = 2 l_ce_opt / s)", lo=0.0)

    @property
    def lam(self) -> float:
        """lambda = 2 l_ce_opt / s: CE velocity per unit cross-bridge velocity ([T] eq. 2.25)."""
        return 2.0 * self.l_ce_opt / self.s


@dataclass(frozen=True)
class HuxleyParams(CrossBridgeParams):
    """Huxley cross-bridge CE (Vardy state space) with Thelen SE and PE."""

    n_bins: int = _f(600, "-", "this project: accuracy-driven default (docs/models.md, bench/bench_muscles.py); "
                     "must be a multiple of 6 and >= 60", lo=59)

    def __post_init__(self) -> None:
        super().__post_init__()
        if int(self.n_bins) != self.n_bins or self.n_bins % 6:
            raise ValueError(f"HuxleyParams.n_bins = {self.n_bins!r}: must be an integer multiple of 6 "
                             f"(so that bins align with x = 0 and x = h) and >= 60")


@dataclass(frozen=True)
class HuxleyDMParams(CrossBridgeParams):
    """Zahalak's distribution-moment approximation of the Huxley model (Zahalak 1981; [T] ref. 39):
    the rates and geometry of :class:`CrossBridgeParams`, no grid (:mod:`musclesim.muscles.huxley_dm`)."""


@dataclass(frozen=True)
class HuxleyThesisParams(HuxleyParams):
    """The Huxley model of :class:`HuxleyParams` with the thesis's numerics ([T] 2.1.2): random bin
    positions, forward Euler, no drift correction (:mod:`musclesim.muscles.huxley_thesis`)."""

    n_bins: int = _f(15000, "-", "[T] 2.1.2 / Exp 1: 15 000 cross-bridge positions", lo=59)
    seed: int = _f(0, "-", "this project: seed of the uniform draw of the positions on [-2h, 4h] "
                   "([T] 2.1.2 draws them at random without a seed)", lo=0, lo_open=False, hi=2**63 - 1)

    def __post_init__(self) -> None:
        super().__post_init__()
        if isinstance(self.seed, bool) or int(self.seed) != self.seed:
            raise ValueError(f"HuxleyThesisParams.seed = {self.seed!r}: must be an integer >= 0")


@dataclass(frozen=True)
class HillParams(MuscleParams):
    """Hill-type CE (Stroeve / Winters-Stark). Hill_simple is this with a rigid tendon and no PE."""

    force_velocity: bool = _f(True, "-", "[T] option (Fig. 3.1C plots Hill_expanded without FV)")
    v_vm: float | None = _f(None, "m/s", "[S], [T] table A.2: V_vm = 6 * l_ce_opt per second", lo=0.0)
    v_er: float = _f(0.5, "-", "[S], [T] table A.2", lo=0.0, lo_open=False, hi=1.0, hi_open=True)
    v_ml: float = _f(1.3, "-", "[S], [T] table A.2 (eccentric force limit, F_V -> V_ml)", lo=1.0)
    v_sh: float = _f(0.3, "-", "[S], [T] table A.2 (concentric curvature)", lo=0.0)
    v_shl: float = _f(0.23, "-", "[S], [T] table A.2 (eccentric curvature)", lo=0.0)
    a_min: float = _f(0.01, "-", "this project: floor on a * F_L inside the CE so that the force-velocity "
                      "inverse exists at zero activation (cf. OpenSim Thelen2003 min activation 0.01)",
                      lo=0.0, hi=1.0)

    @property
    def resolved_v_vm(self) -> float:
        """Maximum shortening velocity (m/s): ``v_vm``, or 6 ``l_ce_opt`` per second when unset."""
        return 6.0 * self.l_ce_opt if self.v_vm is None else float(self.v_vm)


#: values of ``HillSrsParams.srs_reference``
_SRS_REFERENCES = ("onset", "turnover")


@dataclass(frozen=True)
class HillSrsParams(HillParams):
    """Hill_expanded plus a short-range stiffness element in parallel with the CE ([DG];
    :mod:`musclesim.muscles.srs`, docs/models.md "hill_srs")."""

    srs_gamma: float = _f(280.0, "-", "[DG]: SRS stiffness gamma F_max a F_L / l_ce_opt, gamma = 280 "
                          "(fibre-level; about 10x Cui et al. 2008's whole-muscle 23.4)", lo=0.0, lo_open=False)
    srs_range: float = _f(5.7e-3, "-", "[DG]: critical stretch 5.7e-3 l_ce_opt (Getz et al. 1998's 7.7 nm per "
                          "half-sarcomere) beyond which the SRS force no longer rises", lo=0.0)
    srs_reference: str = _f("onset", "-", "[DG]: onset -- the strain is the CE stretch since the stretch onset "
                            "(the reference fixed there; no turnover); turnover -- this project's variant: the "
                            "reference follows slip and shortening and the strain relaxes with srs_tau")
    srs_tau: float = _f(0.035, "s", "this project (turnover variant only): turnover (relaxation and recovery) of "
                        "the SRS element; our choice, the middle of the 25-45 ms experimental SRS duration [T] 3.1.2 "
                        "compares Huxley with (Franzen 2019); [DG] have none (they simulate <= 100 ms)", lo=0.0)

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.srs_reference not in _SRS_REFERENCES:
            raise ValueError(f"{type(self).__name__}.srs_reference = {self.srs_reference!r}: allowed values are "
                             f"{', '.join(_SRS_REFERENCES)}")


def describe(params: MuscleParams) -> list[dict[str, Any]]:
    """Rows ``{name, value, unit, source}`` for every field: for docs, reports and summaries."""
    rows = []
    for f in dataclasses.fields(params):
        rows.append({"name": f.name, "value": getattr(params, f.name), "unit": f.metadata.get("unit", ""),
                     "source": f.metadata.get("source", "")})
    return rows


#: the tendon-curve parameters (read only by a compliant tendon)
_SE_FIELDS = ("se_curve", "se_shape", "se_strain", "se_f_toe")
_PE_FIELDS = ("l_pe_slack", "pe_shape", "pe_strain")
_FV_FIELDS = ("v_vm", "v_er", "v_ml", "v_sh", "v_shl")


def unused_parameters(params: MuscleParams) -> dict[str, str]:
    """The parameters that a muscle with ``params`` does not read, each with the option that makes
    it unused: a rigid tendon reads neither the tendon curve nor (when ``l_t`` is given) the slack
    length, a compliant one not ``l_t``; no parallel element, no force-length or no force-velocity
    relation leave theirs unread. Setting one of these changes nothing (``--set`` refuses it:
    :func:`musclesim.experiments.overrides.check_unused`)."""
    out: dict[str, str] = {}
    if params.tendon == "rigid":
        out.update({n: "the tendon is rigid (tendon = 'rigid')" for n in _SE_FIELDS})
        if params.l_t is not None:
            out["l_se_slack"] = f"the rigid tendon's length is l_t = {params.l_t:g} m"
    else:
        out["l_t"] = "the tendon is compliant (l_t is a rigid tendon's length)"
    if not params.parallel_element:
        out.update({n: "the muscle has no parallel element (parallel_element = false)" for n in _PE_FIELDS})
    if not params.force_length:
        out["fl_width"] = "the force-length relation is off (force_length = false)"
    if isinstance(params, HillParams) and not params.force_velocity:
        out.update({n: "the force-velocity relation is off (force_velocity = false)" for n in _FV_FIELDS})
    return out
