"""The muscle kinds: one table, one :class:`KindSpec` per kind. Everything that lists, makes, packs
or dispatches a kind reads it here: :func:`musclesim.muscles.create`, :func:`~musclesim.muscles.pack`,
:class:`~musclesim.muscles.Muscle`, :data:`KINDS`, :data:`KIND_SUMMARY`, ``params_class``, the
scenario variants and ``musclesim run --muscle`` (:mod:`musclesim.experiments.variants`), ``musclesim
list --kinds`` and the docs' kinds page.

::

    from musclesim.muscles import kinds
    kinds.KINDS                        # the names, in table order
    s = kinds.spec("hill_simple")      # its KindSpec (ValueError naming the kinds if unknown)
    s.params                           # HillParams: the parameter dataclass
    s.base                             # {"tendon": "rigid", "parallel_element": False}: applied before overrides
    s.code                             # the kernel dispatch code (kernels.step_any, the native dispatcher)
    s.kernels.run, s.kernels.step      # its compiled entry points (entry.entry_points(s.code))
    [(f.name, f.default, f.unit, f.range) for f in s.fields()]   # with the base applied
    kinds.by_code(s.code), kinds.for_params(HillParams())        # the way back

The kernel dispatch (``kernels.init_any`` / ``step_any`` / ``evaluate_any``) stays one if-chain
over the codes in :mod:`.kernels`: numba compiles a call through a static branch, not through a
table of functions (a first-class function table would cost a call through a pointer per
muscle-step and a longer cold compile). ``KindSpec.kernels`` are that dispatch with the kind's
code as a constant: a run of one kind compiles that kind's kernels only. The codes are declared
once, in :mod:`.layout`; this table names each kind's code, and ``tests/test_kinds.py`` checks that every code is one branch of the chain.
Adding a kind: its parameter class (:mod:`.params`), its packer (:mod:`.packing`), its kernels and a
branch per entry point (:mod:`.kernels`), its code and state layout (:mod:`.layout`), one row here.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Callable, Mapping

import numpy as np

from ..ranges import interval
from . import layout as L
from .packing import pack_dm, pack_hill, pack_hill_srs, pack_huxley, pack_thesis
from .params import HillParams, HillSrsParams, HuxleyDMParams, HuxleyParams, HuxleyThesisParams, MuscleParams

__all__ = ["FieldSpec", "KindSpec", "TABLE", "SPECS", "KINDS", "KIND_SUMMARY", "spec", "by_code", "for_params",
           "params_class"]


@dataclass(frozen=True)
class FieldSpec:
    """One parameter of a kind, read from its dataclass field: ``default`` (the kind's, its base
    applied; ``None`` for the derived lengths, see ``source``), ``unit``, the allowed interval
    ``lo``/``hi`` (``None``: unbounded; ``lo_open``/``hi_open``), ``source`` of the default."""

    name: str
    type: str
    default: Any
    unit: str
    lo: float | None
    hi: float | None
    lo_open: bool
    hi_open: bool
    source: str

    @property
    def range(self) -> str:
        """The allowed values as the error messages write them: ``(0, inf)``, ``[0, 1]``; ``""`` for
        options (booleans and strings)."""
        if self.type in ("bool", "str"):
            return ""
        return interval(self.lo, self.hi, lo_open=self.lo_open, hi_open=self.hi_open)


@dataclass(frozen=True)
class KindSpec:
    """One muscle kind.

    ``name`` (``create``'s argument), ``params`` (the parameter dataclass), ``base`` (options applied
    before a user's overrides: ``hill_simple`` is ``hill_expanded`` with a rigid tendon and no
    parallel element), ``code`` (kernel dispatch code, :mod:`.layout`), ``pack`` (parameters ->
    the packed vector, :mod:`.packing`), ``state_size`` (parameters -> length of the state vector),
    ``summary`` (one line: ``musclesim list --kinds``, the docs), ``label`` and ``color`` (figures
    and reports), ``control`` (True: a control that scenarios run beside the thesis's models; no
    published check counts it, :func:`musclesim.experiments.variants.published`), ``max_dt`` (s: the
    largest muscle step at which the kind stays within 1e-3 F_max of the converged solution on the
    protocol of ``bench/bench_substeps.py``, for its default engine-plugin integrator; the engine
    plugin's ``substeps="auto"`` honours it), ``integrators`` (the engine plugin's ``integrator``
    choices of the kind, the default first, each with its ``max_dt``; empty: the kind has one step
    and no ``integrator`` key), ``table_size`` (parameters -> how many of the state vector's last
    values are tables derived from the parameters and the step length alone, not state: Huxley's
    power tables; the engine plugin keeps one copy of them per MjData and rate set, outside
    ``plugin_state``)."""

    name: str
    params: type[MuscleParams]
    code: int
    pack: Callable[[Any], np.ndarray]
    state_size: Callable[[Any], int]
    summary: str
    label: str
    color: str
    max_dt: float
    control: bool = False
    base: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}))
    integrators: tuple[tuple[str, float], ...] = ()
    table_size: Callable[[Any], int] = field(default_factory=lambda: _no_tables)

    @property
    def kernels(self):
        """The kind's compiled entry points (``init``, ``step``, ``evaluate``, ``run``:
        :func:`musclesim.muscles.entry.entry_points` of ``code``), compiled at their first call
        for this kind's kernels only."""
        from .entry import entry_points  # the kernels' modules import numba: not at this import

        return entry_points(self.code)

    def fields(self) -> tuple[FieldSpec, ...]:
        """Every parameter of the kind, in dataclass order, with the kind's defaults."""
        out = []
        for f in dataclasses.fields(self.params):
            md = f.metadata
            out.append(FieldSpec(f.name, str(f.type), self.base.get(f.name, f.default), md.get("unit", ""),
                                 md.get("lo"), md.get("hi"), md.get("lo_open", True), md.get("hi_open", False),
                                 md.get("source", "")))
        return tuple(out)

    def make_params(self, **overrides: Any) -> MuscleParams:
        """The kind's parameter set: ``base`` then ``overrides`` (unknown names are a ``ValueError``
        listing the valid ones; bad values one naming the field and its range)."""
        names = {f.name for f in dataclasses.fields(self.params)}
        unknown = sorted(set(overrides) - names)
        if unknown:
            raise ValueError(f"unknown parameter(s) {', '.join(unknown)} for muscle kind {self.name!r}; valid: "
                             f"{', '.join(sorted(names))}")
        return self.params(**{**self.base, **overrides})


def _bins(prm: Any) -> int:
    return int(prm.n_bins)


def _no_tables(prm: Any) -> int:
    return 0


#: the kinds, in the order every listing shows them
TABLE: tuple[KindSpec, ...] = (
    KindSpec("huxley", HuxleyParams, L.KIND_HUXLEY, pack_huxley, lambda prm: L.S_N + 3 * _bins(prm),
             "Huxley cross-bridge CE (Vardy state space, moving finite-volume grid), Thelen tendon and PE",
             "Huxley", "tab:red", 0.5e-3, table_size=lambda prm: 2 * _bins(prm)),
    KindSpec("hill_expanded", HillParams, L.KIND_HILL, pack_hill, lambda prm: L.N_S_HILL,
             "Hill-type CE (Stroeve / Winters-Stark force-velocity), compliant tendon and PE",
             "Hill_expanded", "tab:blue", 2e-3,
             # TR-BDF2 (hill.hill_step_trbdf2); backward Euler is the thesis's step, kept at the thesis's 0.25 ms
             # (1.1e-3 F_max from the converged solution there: docs/coupling.md, "Sub-steps")
             integrators=(("trbdf2", 2e-3), ("backward_euler", 0.25e-3))),
    KindSpec("hill_simple", HillParams, L.KIND_HILL, pack_hill, lambda prm: L.N_S_HILL,
             "Hill_expanded with a rigid tendon and no parallel element",
             "Hill_simple", "tab:green", 2e-3, base=MappingProxyType({"tendon": "rigid", "parallel_element": False})),
    KindSpec("huxley_thesis", HuxleyThesisParams, L.KIND_HUXLEY_THESIS, pack_thesis,
             lambda prm: L.T_X + 2 * _bins(prm),
             "control: the Huxley model with the thesis's numerics (random bins, forward Euler)",
             "Huxley, thesis numerics", "tab:orange", 0.25e-3, control=True),
    KindSpec("huxley_dm", HuxleyDMParams, L.KIND_HUXLEY_DM, pack_dm, lambda prm: L.N_S_DM,
             "control: Zahalak's distribution-moment approximation of Huxley (3 moments, Gaussian closure)",
             "Huxley, distribution moments", "tab:brown", 1e-3, control=True),
    KindSpec("hill_srs", HillSrsParams, L.KIND_HILL_SRS, pack_hill_srs, lambda prm: L.S_SRS_X + 1,
             "control: Hill_expanded plus De Groote et al. 2017's short-range stiffness element",
             "Hill_expanded + SRS (De Groote)", "tab:cyan", 0.25e-3, control=True),
)

#: name -> :class:`KindSpec`
SPECS: Mapping[str, KindSpec] = MappingProxyType({s.name: s for s in TABLE})
#: the kind names (``create``'s first argument), in table order
KINDS: tuple[str, ...] = tuple(SPECS)
#: one line per kind, for ``musclesim list`` and the docs
KIND_SUMMARY: Mapping[str, str] = MappingProxyType({s.name: s.summary for s in TABLE})
#: parameter class -> the first kind that takes it (``pack`` of a bare parameter set)
_BY_PARAMS: dict[type, KindSpec] = {}
for _s in TABLE:
    _BY_PARAMS.setdefault(_s.params, _s)


def spec(kind: str) -> KindSpec:
    """The :class:`KindSpec` of ``kind``; an unknown name is a ``ValueError`` listing the kinds."""
    try:
        return SPECS[kind]
    except (KeyError, TypeError):
        raise ValueError(f"unknown muscle kind {kind!r}; valid kinds: {', '.join(KINDS)}") from None


def by_code(code: int) -> KindSpec:
    """The first kind with kernel code ``code`` (``hill_expanded`` and ``hill_simple`` share theirs)."""
    for s in TABLE:
        if s.code == code:
            return s
    raise ValueError(f"no muscle kind has kernel code {code!r}")


def for_params(prm: MuscleParams) -> KindSpec:
    """The kind a parameter set belongs to: its class's (or nearest base class's) first kind."""
    for cls in type(prm).__mro__:
        if cls in _BY_PARAMS:
            return _BY_PARAMS[cls]
    raise TypeError(f"unknown parameter set {type(prm).__name__}")


def params_class(kind: str) -> type[MuscleParams]:
    """The parameter dataclass of muscle kind ``kind`` (one of :data:`KINDS`)."""
    return spec(kind).params
