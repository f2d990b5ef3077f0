"""What a protocol module provides, and the pieces the single-muscle protocols share.

A protocol module (``exp1a.py`` ...) is registered in :mod:`.registry` and has:

* ``SCHEMA`` -- its TOML tables (see :mod:`.config`); ``THESIS_KEYS``, ``CLAIM_KEYS`` -- the names of
  the published values and conclusions its TOML must give.
* ``plan(cfg, variants) -> list[RunSpec]`` -- the simulations to run.
* ``analyse(cfg, runs, series) -> (results, checks)`` -- numbers and conclusions from the saved
  series (``series[run.id]`` = the columns written to ``series/<id>.csv``).
* ``figures(folder, summary, series) -> list[str]`` -- PNGs (paths relative to ``folder``).

Nothing here knows a protocol's numbers; they come from the validated TOML config.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from .config import MAX_BINS, MAX_STEPS, Key, Table
from .variants import VARIANTS

__all__ = ["RunSpec", "execute", "Check", "grid", "ramp_profile", "step_excitation", "keep_mask",
           "muscle_overrides", "SIM_SCHEMA", "MUSCLE_SCHEMA", "INITIAL_SCHEMA", "EXCITATION_SCHEMA",
           "OUTPUT_SCHEMA", "RAMP_ENTRY", "index_of", "check", "save_figure"]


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

    def describe(self) -> dict[str, Any]:
        """JSON-able description stored in summary.json (no arrays)."""
        return {"id": self.id, "model": self.variant, "file": f"series/{self.id}.csv",
                "n_samples": int(self.t.shape[0]), "n_saved": int(self.keep.sum()), **self.meta}


def execute(spec: RunSpec) -> dict[str, np.ndarray]:
    """Run one :class:`RunSpec`; returns the kept samples as ``{column_with_unit: array}``."""
    from musclesim.muscles import create, simulate  # imported here: numba loads only when needed

    var = VARIANTS[spec.variant]
    muscle = create(var.kind, **{**spec.overrides, **var.options})
    r = simulate(muscle, spec.t, spec.l_mtc, excitation=spec.excitation)
    cols = r.as_dict()
    cols["v_mtc_m_per_s"] = spec.v_mtc
    k = spec.keep
    return {name: np.asarray(v, dtype=float)[k] for name, v in cols.items()}


def muscle_params(spec: RunSpec) -> dict[str, Any]:
    """The full parameter set a run used (every field of the muscle's dataclass)."""
    from musclesim.muscles import create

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
    u = np.full(t.shape[0], float(exc["before"]))
    u[i_on:] = float(exc["after"])
    return u


def keep_mask(n: int, dt: float, stride: int, windows: list[list[float]]) -> np.ndarray:
    """Samples to save: every ``stride``-th, the last, and every sample inside ``windows`` ([t0, t1] s)."""
    keep = np.zeros(n, dtype=bool)
    keep[::stride] = True
    keep[-1] = True
    for t0, t1 in windows:
        keep[max(steps(t0, dt), 0):min(steps(t1, dt) + 1, n)] = True
    return keep


def index_of(t: np.ndarray, time: float, dt: float) -> int:
    """Index of the saved sample at ``time`` (s); it must exist (to half a step)."""
    i = int(np.argmin(np.abs(t - time)))
    if abs(t[i] - time) > 0.5 * dt:
        raise ValueError(f"no saved sample at t = {time} s (nearest {t[i]} s); widen output.detail")
    return i


def muscle_overrides(cfg: Mapping[str, Any], variant: str, *, l_ce_opt: float, l_mtc0: float,
                     l_ce0: float) -> dict[str, Any]:
    """Overrides for ``create()``: the ``[muscle]`` table, ``l_ce_opt``, the Huxley bin count, and the
    tendon length that puts the passive CE at ``l_ce0`` when the MTC is at ``l_mtc0`` (slack tendon,
    slack PE): ``l_se_slack = l_t = l_mtc0 - l_ce0``."""
    over = dict(cfg["muscle"])
    over["l_ce_opt"] = l_ce_opt
    tendon = l_mtc0 - l_ce0
    if tendon <= 0:
        raise ValueError(f"initial.l_mtc - initial.l_ce0 = {tendon} m: the tendon needs a positive length")
    over["l_se_slack"] = tendon
    over["l_t"] = tendon
    if VARIANTS[variant].kind == "huxley":
        over["n_bins"] = cfg["simulation"]["n_bins"]
    return over


# ---- schema pieces shared by the Exp 1 protocols ----------------------------------------------
SIM_SCHEMA = Table({
    "dt": Key("float", "s", lo=0.0, lo_open=True, hi=0.01, doc="integration step"),
    "t_end": Key("float", "s", lo=0.0, lo_open=True, hi=100.0, required=False),
    "n_bins": Key("int", "-", lo=60, hi=MAX_BINS, multiple_of=6, doc="Huxley bins (multiple of 6)"),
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


def detail_windows(cfg: Mapping[str, Any]) -> list[list[float]]:
    d = cfg["output"].get("detail", [])
    if len(d) % 2:
        raise ValueError("output.detail must hold [t0, t1] pairs")
    return [[d[i], d[i + 1]] for i in range(0, len(d), 2)]


# ---- checks -----------------------------------------------------------------------------------
Check = dict[str, Any]


def check(cfg: Mapping[str, Any], key: str, holds: bool, criterion: str, **numbers: Any) -> Check:
    """One entry of summary['checks']: the published claim (from the TOML), whether it holds in our
    data, the criterion used and the numbers behind it."""
    c = cfg["claims"][key]
    return {"id": key, "claim": c["claim"], "source": c["source"], "holds": bool(holds),
            "criterion": criterion, "numbers": numbers}


def save_figure(fig: Any, folder: Path | str, name: str) -> str:
    """Lay out, write ``folder/figures/NAME`` (PNG, 110 dpi) and close ``fig``; returns the path
    relative to ``folder`` (what ``figures()`` lists and report.md links)."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    out = Path(folder) / "figures" / name
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return str(out.relative_to(folder))
