"""The pieces the protocols share: :class:`RunSpec` (one prescribed-input run of one muscle) and
:func:`execute`, time grids and inputs, the schema tables of the Exp 1 protocols, the checks
(:func:`check`, :func:`agrees`) and :func:`save_figure`. The interface a protocol module implements
is :mod:`musclesim.experiments.protocol`.

Nothing here knows a protocol's numbers; they come from the validated TOML config.

Imports: every protocol imports ``matplotlib.pyplot`` inside its ``figures()`` (and
:func:`save_figure`), after ``matplotlib.use("Agg")``: it costs ~0.5 s per process (measured:
0.46-0.52 s on the 2-core machine at load 5, beside 0.9 s for numpy, scipy, mujoco and numba), and
the simulation workers, which import every protocol, never draw.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from musclesim.muscles import create, simulate

from .config import MAX_BINS, MAX_STEPS, Key, Table
from .overrides import check_unused, draw_values, spec_overrides, with_user_values
from .variants import VARIANTS

__all__ = ["RunSpec", "execute", "check_runs", "Check", "grid", "ramp_profile", "step_excitation", "keep_mask",
           "passive_start", "muscle_overrides", "bin_override", "N_BINS", "N_BINS_THESIS", "SIM_SCHEMA", "MUSCLE_SCHEMA", "INITIAL_SCHEMA", "EXCITATION_SCHEMA",
           "OUTPUT_SCHEMA", "RAMP_ENTRY", "Simulation", "Muscle", "Initial", "Excitation", "Output", "Ramp", "check", "agrees", "save_figure", "VERDICTS", "verdict_of",
           "verdict_counts"]


@dataclass
class RunSpec:
    """One simulation: a model variant driven by prescribed ``l_mtc(t)`` and excitation.

    Arrays have shape ``(n,)``; ``keep`` (bool, ``(n,)``) marks the samples written to the series file.
    ``v_mtc`` is the prescribed MTC velocity (m/s) over ``[t_i, t_i+1)``."""

    id: str
    variant: str
    overrides: dict[str, Any]
    t: np.ndarray
    l_mtc: np.ndarray
    v_mtc: np.ndarray
    excitation: np.ndarray
    keep: np.ndarray
    meta: dict[str, Any] = field(default_factory=dict)
    srs_onset: float | None = None  # s: stretch onset of a hill_srs element (None: the start)

    def describe(self) -> dict[str, Any]:
        """JSON-able description stored in summary.json (no arrays)."""
        return {"id": self.id, "model": self.variant, "file": f"series/{self.id}.csv",
                "n_samples": int(self.t.shape[0]), "n_saved": int(self.keep.sum()), **self.meta}


def execute(spec: RunSpec) -> dict[str, np.ndarray]:
    """Run one :class:`RunSpec`; returns the kept samples as ``{column_with_unit: array}``."""

    var = VARIANTS[spec.variant]
    muscle = create(var.kind, **{**spec.overrides, **var.options})
    r = simulate(muscle, spec.t, spec.l_mtc, excitation=spec.excitation, srs_onset=spec.srs_onset)
    cols = r.as_dict()
    cols["v_mtc_m_per_s"] = spec.v_mtc
    k = spec.keep
    return {name: np.asarray(v, dtype=float)[k] for name, v in cols.items()}


execute.warm = ("simulate",)  # the kernels it calls: musclesim.sim.warm loads only these before the workers fork


def check_runs(specs: list[RunSpec], cfg: Mapping[str, Any]) -> None:
    """Before any run starts: every run's muscle is built (a bad parameter is a ``ValueError`` naming
    it), its MTC length must stay above its tendon's length over the whole run (a ``ValueError``
    naming the run, the model and both lengths), and a ``--set spec.*`` parameter that none of the
    runs' muscles reads is refused (:func:`.overrides.check_unused`). Otherwise these failed inside
    a worker after the computing had started, naming neither the file nor the muscle."""
    built = []
    for spec in specs:
        var = VARIANTS[spec.variant]
        try:
            m = create(var.kind, **{**spec.overrides, **var.options})
        except (ValueError, TypeError) as exc:
            raise ValueError(f"run {spec.id!r} (model {spec.variant}): {exc}") from None
        lo = float(np.min(spec.l_mtc))
        if lo <= m.min_l_mtc:
            raise ValueError(f"run {spec.id!r} (model {spec.variant}): the MTC length reaches {lo:.6g} m, not more "
                             f"than the {m._tendon_what} = {m.min_l_mtc:.6g} m (the contractile element would have "
                             f"a negative length)")
        built.append((spec.variant, m.params))
    check_unused(built, spec_overrides(cfg).get("*", {}))


def muscle_params(spec: RunSpec) -> dict[str, Any]:
    """The full parameter set a run used (every field of the muscle's dataclass)."""

    var = VARIANTS[spec.variant]
    m = create(var.kind, **{**spec.overrides, **var.options})
    return {"kind": m.kind, **dataclasses.asdict(m.params)}


# ---- time grids and prescribed inputs ---------------------------------------------------------
def steps(duration: float, dt: float) -> int:
    """Number of whole steps of ``dt`` in ``duration`` (rounded to the nearest)."""
    return int(round(duration / dt))


def grid(t_end: float, dt: float) -> np.ndarray:
    """``t_i = i dt`` for ``i = 0 .. round(t_end / dt)`` (s), shape ``(n,)``; at most
    :data:`~musclesim.experiments.config.MAX_STEPS` steps (``ValueError`` naming t_end and dt)."""
    n = steps(t_end, dt)
    if n > MAX_STEPS:
        raise ValueError(f"t_end / dt = {t_end:g} s / {dt:g} s = {n} steps, more than the {MAX_STEPS} one run may "
                         f"take; shorten t_end or raise dt")
    return np.arange(n + 1) * dt


def ramp_profile(n: int, dt: float, l0: float, ramps: list[Mapping[str, Any]]) -> tuple[np.ndarray, np.ndarray]:
    """Piecewise-linear ``l_mtc`` (m) and its velocity over each step (m/s) from constant-velocity ramps.

    Each ramp has ``t_start`` (s), ``velocity`` (m/s, + = lengthening) and ``duration`` (s); start and
    duration are rounded to whole steps, so a ramp changes the length by ``velocity * round(duration/dt) * dt``."""
    v = np.zeros(n)
    for r in ramps:
        s = steps(r["t_start"], dt)
        e = s + steps(r["duration"], dt)
        if e > n - 1:
            raise ValueError(f"ramp {r.get('label', '?')!r}: t_start + duration = {r['t_start'] + r['duration']:g} s "
                             f"ends after the simulation (t_end = {(n - 1) * dt:g} s); shorten it or raise "
                             f"simulation.t_end")
        v[s:min(e, n - 1)] += r["velocity"]
    v[-1] = 0.0
    l = l0 + np.concatenate(([0.0], np.cumsum(v[:-1]) * dt))
    return l, v


def step_excitation(t: np.ndarray, dt: float, exc: Mapping[str, Any]) -> np.ndarray:
    """Excitation ``before`` until ``t_on`` (s), ``after`` from then on."""
    i_on = steps(exc["t_on"], dt)
    if i_on > t.shape[0] - 1:
        raise ValueError(f"excitation.t_on = {exc['t_on']:g} s is after the simulation ends (t_end = "
                         f"{(t.shape[0] - 1) * dt:g} s): the excitation would never change; lower it or raise "
                         f"simulation.t_end")
    u = np.full(t.shape[0], float(exc["before"]))
    u[i_on:] = float(exc["after"])
    return u


def keep_mask(n: int, dt: float, stride: int, windows: list[list[float]]) -> np.ndarray:
    """Samples to save: every ``stride``-th, the last, and every sample inside ``windows`` ([t0, t1] s)."""
    keep = np.zeros(n, dtype=bool)
    keep[::stride] = True
    keep[-1] = True
    t_end = (n - 1) * dt
    for t0, t1 in windows:
        if t1 < t0:
            raise ValueError(f"output.detail window [{t0:g}, {t1:g}] s is reversed: give [start, end]")
        if t0 > t_end + 0.5 * dt:
            raise ValueError(f"output.detail window [{t0:g}, {t1:g}] s starts after the simulation ends (t_end = "
                             f"{t_end:g} s): it would save nothing")
        keep[max(steps(t0, dt), 0):min(steps(t1, dt) + 1, n)] = True
    return keep


def passive_start(l_ce0: float, *, l_mtc: float | None = None, tendon: float | None = None,
                  what: str = "the tendon") -> tuple[float, float]:
    """The one rule every protocol starts its muscles with: the passive CE at ``l_ce0``.

    With the tendon and the PE slack, nothing pulls on the CE and ``l_ce = l_mtc - tendon`` (the slack
    length of a compliant tendon, the length of a rigid one). Give ``l_mtc`` (m) to size the tendon,
    ``tendon = l_mtc - l_ce0`` (Exp 1: prescribed MTC length; Exp 3: the model's start pose), or give
    ``tendon`` to place the MTC, ``l_mtc = l_ce0 + tendon`` (Exp 2: tendon from table A.1, start
    length from table A.3). Returns ``(l_mtc, tendon)``; a tendon that is not positive is a
    ``ValueError`` that names ``what``."""
    if (l_mtc is None) == (tendon is None):
        raise TypeError("passive_start: give exactly one of l_mtc and tendon")
    if tendon is None:
        tendon = l_mtc - l_ce0
    else:
        l_mtc = l_ce0 + tendon
    if tendon <= 0:
        raise ValueError(f"{what}: l_mtc {l_mtc} m - l_ce0 {l_ce0} m = {tendon} m leaves no tendon")
    return l_mtc, tendon


def muscle_overrides(cfg: Mapping[str, Any], variant: str, *, l_ce_opt: float, l_mtc0: float,
                     l_ce0: float) -> dict[str, Any]:
    """Overrides for ``create()``: the ``[muscle]`` table, ``l_ce_opt``, the Huxley bin count, and the
    tendon length that puts the passive CE at ``l_ce0`` when the MTC is at ``l_mtc0``
    (:func:`passive_start`): ``l_se_slack = l_t = l_mtc0 - l_ce0``; then ``--set spec.*`` and an
    ensemble variant's draw (:func:`.overrides.draw_values`)."""
    over = dict(cfg["muscle"])
    over["l_ce_opt"] = l_ce_opt
    _, tendon = passive_start(l_ce0, l_mtc=l_mtc0, what="initial.l_mtc - initial.l_ce0")
    over["l_se_slack"] = tendon
    over["l_t"] = tendon
    over.update(bin_override(cfg, VARIANTS[variant].kind))
    over = with_user_values(over, cfg)  # musclesim run --set spec.*.PARAM=VALUE
    over.update(draw_values(cfg, VARIANTS[variant].kind, {**over, **VARIANTS[variant].options}))  # --ensemble
    return over


def bin_override(cfg: Mapping[str, Any], kind: str) -> dict[str, Any]:
    """The bin count a scenario gives muscle kind ``kind``: ``[simulation] n_bins`` for huxley,
    ``[simulation] n_bins_thesis`` (when given) for the huxley_thesis control, nothing otherwise."""
    sim = cfg["simulation"]
    if kind == "huxley":
        return {"n_bins": sim["n_bins"]}
    if kind == "huxley_thesis" and sim.get("n_bins_thesis") is not None:
        return {"n_bins": sim["n_bins_thesis"]}
    return {}


# ---- schema pieces shared by the protocols ---------------------------------------------------
#: ``[simulation] n_bins`` of every scenario that runs a Huxley muscle (Exp 1, 2, 3, wrist)
N_BINS = Key("int", "-", lo=60, hi=MAX_BINS, multiple_of=6, doc="Huxley bins (multiple of 6)")
#: ``[simulation] n_bins_thesis``: random bins of the huxley_thesis control (default: the kind's 15 000)
N_BINS_THESIS = Key("int", "-", lo=60, hi=5 * MAX_BINS, multiple_of=6, required=False,
                    doc="huxley_thesis random bins (multiple of 6; default 15 000, the thesis's Exp 1 count)")
SIM_SCHEMA = Table({
    "dt": Key("float", "s", lo=0.0, lo_open=True, hi=0.01, doc="integration step"),
    "t_end": Key("float", "s", lo=0.0, lo_open=True, hi=100.0, required=False),
    "n_bins": N_BINS,
    "n_bins_thesis": N_BINS_THESIS,
})
MUSCLE_SCHEMA = Table({
    "f_max": Key("float", "N", lo=0.0, lo_open=True),
    "se_strain": Key("float", "-", lo=0.0, lo_open=True, hi=1.0, doc="tendon strain at f_max"),
})
INITIAL_SCHEMA = Table({
    "l_mtc": Key("float", "m", lo=0.0, lo_open=True, doc="MTC length at t = 0"),
    "l_ce_opt": Key("float", "m", lo=0.0, lo_open=True, doc="optimal CE length"),
    "l_ce0": Key("float", "m", lo=0.0, lo_open=True, doc="passive CE length at t = 0"),
})
EXCITATION_SCHEMA = Table({
    "before": Key("float", "-", lo=0.0, hi=1.0),
    "after": Key("float", "-", lo=0.0, hi=1.0),
    "t_on": Key("float", "s", lo=0.0),
})
OUTPUT_SCHEMA = Table({
    "stride": Key("int", "-", lo=1, doc="save every stride-th sample ..."),
    "detail": Key("floats", "s", required=False, doc="... and every sample in [t0, t1] windows"),
})
RAMP_ENTRY = Table({
    "label": Key("str"),
    "t_start": Key("float", "s", lo=0.0),
    "velocity": Key("float", "m/s"),
    "duration": Key("float", "s", lo=0.0, lo_open=True),
})


# ---- typed, frozen views of the shared schema pieces (config.typed fills them) -----------------------
@dataclass(frozen=True)
class Simulation:
    """``[simulation]`` (:data:`SIM_SCHEMA`): step (s), end (s; optional) and Huxley bins."""

    dt: float
    n_bins: int
    t_end: float | None = None
    n_bins_thesis: int | None = None


@dataclass(frozen=True)
class Muscle:
    """``[muscle]`` (:data:`MUSCLE_SCHEMA`): maximal force (N) and tendon strain at it (-)."""

    f_max: float
    se_strain: float


@dataclass(frozen=True)
class Initial:
    """``[initial]`` (:data:`INITIAL_SCHEMA`): MTC length, optimal and passive CE length at t = 0 (m)."""

    l_mtc: float
    l_ce_opt: float
    l_ce0: float


@dataclass(frozen=True)
class Excitation:
    """``[excitation]`` (:data:`EXCITATION_SCHEMA`): the step from ``before`` to ``after`` at ``t_on`` (s)."""

    before: float
    after: float
    t_on: float


@dataclass(frozen=True)
class Output:
    """``[output]`` (:data:`OUTPUT_SCHEMA`): save every ``stride``-th sample and all in the ``detail`` windows (s)."""

    stride: int
    detail: tuple[float, ...] | None = None


@dataclass(frozen=True)
class Ramp:
    """One ``[[ramps]]`` entry (:data:`RAMP_ENTRY`): from ``t_start`` (s) at ``velocity`` (m/s) for ``duration`` (s)."""

    label: str
    t_start: float
    velocity: float
    duration: float


def detail_windows(cfg: Mapping[str, Any]) -> list[list[float]]:
    """The ``[t0, t1]`` windows (s) of ``output.detail`` in which every sample is saved (a ``ValueError`` for an odd count)."""
    d = cfg["output"].get("detail", [])
    if len(d) % 2:
        raise ValueError("output.detail must hold [t0, t1] pairs")
    return [[d[i], d[i + 1]] for i in range(0, len(d), 2)]


# ---- checks -----------------------------------------------------------------------------------
Check = dict[str, Any]


def _interval(v: Any) -> tuple[float, float]:
    if isinstance(v, (list, tuple)):
        return float(v[0]), float(v[1])
    return float(v), float(v)


def agrees(entry: Mapping[str, Any], ours: Any) -> bool | None:
    """Whether ``ours`` agrees with a published value ``entry`` (see :mod:`musclesim.experiments.config`).

    A ``{model: value}`` result agrees when every model's value does. ``None``: not judged."""
    if ours is None or entry["compare"] == "none":
        return None
    if isinstance(ours, Mapping):
        verdicts = [agrees(entry, v) for v in ours.values()]
        return None if any(x is None for x in verdicts) else all(verdicts)
    ref_lo, ref_hi = _interval(entry["value"])
    lo, hi = _interval(ours)
    if entry["compare"] == "overlap":
        return lo <= ref_hi and ref_lo <= hi
    tol = float(entry.get("rel_tol", 0.0))
    ok_lo = abs(lo - ref_lo) <= tol * abs(ref_lo)
    ok_hi = abs(hi - ref_hi) <= tol * abs(ref_hi)
    return ok_lo and ok_hi


#: the values of a check's ``verdict``; ``holds`` is True / False / None for them
VERDICTS = ("holds", "does_not_hold", "inconclusive")


def check(cfg: Mapping[str, Any], key: str, holds: bool | None, criterion: str, *,
          inconclusive: str | None = None, **numbers: Any) -> Check:
    """One entry of summary['checks']: the published claim (from the TOML), whether it holds in our
    data (``verdict`` in :data:`VERDICTS`, ``holds`` True / False / None), the criterion used and the
    numbers behind it. ``inconclusive`` (a sentence with numbers, e.g. the optimisations did not
    converge) or ``holds=None`` makes the verdict ``inconclusive`` whatever ``holds`` says; the
    numbers keep what it would have been (``numbers['holds_if_conclusive']``)."""
    c = cfg["claims"][key]
    if inconclusive is not None or holds is None:
        if holds is not None:
            numbers["holds_if_conclusive"] = bool(holds)
        out = {"id": key, "claim": c["claim"], "source": c["source"], "holds": None, "verdict": "inconclusive",
               "criterion": criterion, "numbers": numbers}
        if inconclusive is not None:
            out["inconclusive_because"] = inconclusive
        return out
    return {"id": key, "claim": c["claim"], "source": c["source"], "holds": bool(holds),
            "verdict": "holds" if holds else "does_not_hold", "criterion": criterion, "numbers": numbers}


def verdict_of(c: Mapping[str, Any]) -> str:
    """A check's verdict (older summaries without ``verdict``: from ``holds``)."""
    v = c.get("verdict")
    if v in VERDICTS:
        return v
    return "inconclusive" if c.get("holds") is None else ("holds" if c["holds"] else "does_not_hold")


def verdict_counts(checks: Any) -> dict[str, int]:
    """``{verdict: count}`` over ``checks`` (every value of :data:`VERDICTS`, zeros included)."""
    n = {v: 0 for v in VERDICTS}
    for c in checks:
        n[verdict_of(c)] += 1
    return n


def save_figure(fig: Any, folder: Path | str, name: str) -> str:
    """Lay out, write ``folder/figures/NAME`` (PNG, 110 dpi) and close ``fig``; returns the path
    relative to ``folder`` (what ``figures()`` lists and report.md links)."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    out = Path(folder) / "figures" / name
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return str(out.relative_to(folder))
