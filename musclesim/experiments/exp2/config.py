"""Experiment 2 (stability of an upright arm): the tables of its scenario file (``SCHEMA``), the
published keys it must give, and the typed, frozen view of a validated config (:class:`Exp2Config`,
:func:`of`)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Mapping

from ..base import N_BINS, N_BINS_THESIS
from ..config import ArrayOfTables, Key, Table, typed
from ..variants import VARIANTS


REGION_IDS = ("high_positive", "medium_positive", "low_positive", "low_negative", "high_negative")


GROUPS = ("long", "short")


HILL = ("hill_expanded", "hill_simple", "hill_expanded_nofv")


_LENGTHS = Table({"l_ce_opt": Key("float", "m", lo=0.0, lo_open=True, doc="optimal CE length"),
                  "l_ce0": Key("float", "m", lo=0.0, lo_open=True, doc="passive CE length at the start")},
                 required=False)


SCHEMA: dict[str, Any] = {
    "arm": Table({
        "model": Key("str", doc="shipped MJCF model (musclesim.sim.Simulation.load)"),
        "ball_site": Key("str", doc="site whose distance from its start position is the ball's deviation"),
        "limb_joints": Key("strs", min_len=1,
                           doc="hinges whose qpos sum to the absolute angle of the ball-carrying limb"),
    }),
    "muscles": Table({
        "long": Key("strs", required=False, doc="muscles that take the long-muscle lengths of table A.3"),
        "short": Key("strs", required=False, doc="muscles that take the short-muscle lengths of table A.3"),
        "se_slack_ratio": Key("float", "-", lo=0.0, lo_open=True, doc="l_se_slack / l_ce_opt (table A.1)"),
    }),
    "simulation": Table({
        "n_bins": N_BINS,
        "n_bins_thesis": N_BINS_THESIS,
    }),
    "excitation": Table({"t_on": Key("float", "s", lo=0.0, doc="symmetric excitation starts")}),
    "perturbation": Table({
        "time": Key("float", "s", lo=0.0),
        "joint": Key("str", doc="hinge that gets the kick"),
        "dqvel": Key("float", "rad/s", doc="added to the hinge's angular velocity"),
    }),
    "stability": Table({
        "t_end": Key("float", "s", lo=0.0, lo_open=True, hi=120.0),
        "band": Key("float", "m", lo=0.0, lo_open=True),
        "window": Key("float", "s", lo=0.0, lo_open=True),
        "outward_velocity_tol": Key("float", "rad/s", lo=0.0),
        "fall_distance": Key("float", "m", lo=0.0, lo_open=True),
        "check_every": Key("float", "s", lo=0.0, lo_open=True),
    }),
    "search": Table({
        "coarse": Key("floats", "-", lo=0.0, hi=1.0, min_len=1),
        "tolerance": Key("float", "-", lo=1e-6, hi=1.0),  # task keys resolve 1e-9 (stability.exc_key)
        "probes_above": Key("floats", "-", lo=0.0, lo_open=True, required=False),
        "probes_below": Key("floats", "-", lo=0.0, lo_open=True, required=False),
    }),
    "linear": Table({
        "horizon": Key("float", "s", lo=0.0, lo_open=True, hi=30.0, doc="length of each kicked run"),
        "sample": Key("float", "s", lo=0.0, lo_open=True, doc="interval of the response samples"),
        "kick": Key("float", "rad/s", lo=0.0, lo_open=True, doc="angular-velocity kick of the impulse response"),
        "max_order": Key("int", "-", lo=2, hi=64, required=False, doc="most modes ERA keeps"),
        "growth_tol": Key("float", "1/s", lo=0.0, required=False,
                          doc="a slowest mode with real part above -growth_tol is not stable"),
    }, required=False, doc="linear stability of the upright equilibrium (linear_stability.py)"),
    "regions": ArrayOfTables(Table({
        "id": Key("str", choices=REGION_IDS),
        "label": Key("str"),
        "long": _LENGTHS,
        "short": _LENGTHS,
    }), min_len=1),
    "analysis": Table({
        "expected_stable": Table({m: Key("strs", choices=REGION_IDS, required=False) for m in VARIANTS},
                                 doc="regions where the thesis reports stabilisation, per model"),
        "more_positive_strict": Key("bool", doc="true: 'lower' excitation in more positive regions; false: "
                                                "'equal or lower'"),
        "example_region": Key("str", choices=REGION_IDS, doc="region of the example time-series figure"),
        "sawtooth": Table({
            "bins": Key("floats", "-", lo=60, hi=60000, min_len=1, doc="huxley_thesis bin counts of the staircase"),
            "seeds": Key("floats", "-", lo=0, min_len=1, doc="seeds of their random positions"),
        }, required=False, doc="huxley_thesis's static force vs length at its operating point (sawtooth.py)"),
    }),
    "output": Table({"stride": Key("int", "-", lo=1, doc="example series: every stride-th step")}),
}


def _pct_keys() -> tuple[str, ...]:
    keys = []
    for r in REGION_IDS:
        for m in HILL:
            keys.append(f"huxley_less_than_{m}_{r}_pct")
    for m in VARIANTS:
        for r in REGION_IDS[1:]:
            keys.append(f"{m}_more_{r}_vs_high_positive_pct")
    return tuple(keys)


THESIS_KEYS = _pct_keys()


CLAIM_KEYS = ("huxley_lower_than_hill", "huxley_stabilises_all", "hill_expanded_stable_regions",
              "hill_simple_stable_regions", "more_positive_needs_less", "published_percentages")


# ---- the typed view -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class Arm:
    """``[arm]``: the shipped MJCF model, the ball's site and the hinges of the ball-carrying limb."""

    model: str
    ball_site: str
    limb_joints: tuple[str, ...]


@dataclass(frozen=True)
class Muscles:
    """``[muscles]``: the muscles of each length group of table A.3 (``None``: none) and l_se_slack / l_ce_opt (-)."""

    se_slack_ratio: float
    long: tuple[str, ...] | None = None
    short: tuple[str, ...] | None = None


@dataclass(frozen=True)
class Bins:
    """``[simulation]``: the Huxley bins (and huxley_thesis's, where given)."""

    n_bins: int
    n_bins_thesis: int | None = None


@dataclass(frozen=True)
class Excitation:
    """``[excitation]``: when the symmetric excitation starts (s)."""

    t_on: float


@dataclass(frozen=True)
class Perturbation:
    """``[perturbation]``: the kick: ``dqvel`` (rad/s) added to ``joint`` at ``time`` (s)."""

    time: float
    joint: str
    dqvel: float


@dataclass(frozen=True)
class Stability:
    """``[stability]``: the criterion (:class:`musclesim.experiments.stability.Criterion`'s fields)."""

    t_end: float
    band: float
    window: float
    outward_velocity_tol: float
    fall_distance: float
    check_every: float


@dataclass(frozen=True)
class Search:
    """``[search]``: the threshold search's coarse grid, tolerance and probes (``None``: the defaults)."""

    coarse: tuple[float, ...]
    tolerance: float
    probes_above: tuple[float, ...] | None = None
    probes_below: tuple[float, ...] | None = None


@dataclass(frozen=True)
class Linear:
    """``[linear]``: the kicked runs of the linear stability analysis (``None``: the defaults)."""

    horizon: float
    sample: float
    kick: float
    max_order: int | None = None
    growth_tol: float | None = None


@dataclass(frozen=True)
class Lengths:
    """One length group of a region: optimal and passive start CE length (m)."""

    l_ce_opt: float
    l_ce0: float


@dataclass(frozen=True)
class Region:
    """One ``[[regions]]`` entry: its id, label and the lengths of each group (``None``: not given)."""

    id: str
    label: str
    long: Lengths | None = None
    short: Lengths | None = None


#: ``[analysis.expected_stable]``: per model variant the regions where the thesis reports
#: stabilisation (``None``: the model is not listed)
ExpectedStable = dataclasses.make_dataclass(
    "ExpectedStable", [(m, tuple[str, ...] | None, dataclasses.field(default=None)) for m in VARIANTS], frozen=True,
    namespace={"__doc__": "``[analysis.expected_stable]``: per model variant the regions where the thesis reports "
                          "stabilisation (``None``: the model is not listed)."})
ExpectedStable.__module__ = __name__


@dataclass(frozen=True)
class Sawtooth:
    """``[analysis.sawtooth]``: huxley_thesis bin counts and the seeds of their random positions."""

    bins: tuple[float, ...]
    seeds: tuple[float, ...]


@dataclass(frozen=True)
class Analysis:
    """``[analysis]``: the thesis's stable regions, the reading of 'lower', the example region, the sawtooth."""

    expected_stable: ExpectedStable
    more_positive_strict: bool
    example_region: str
    sawtooth: Sawtooth | None = None


@dataclass(frozen=True)
class Stride:
    """``[output]``: the example series keep every ``stride``-th step."""

    stride: int


@dataclass(frozen=True)
class Exp2Config:
    """A validated ``scenarios/exp2a.toml`` or ``exp2b.toml`` (its ``[quick]`` table and ``--set`` values
    applied), typed and frozen. ``file``: where it was read; ``seed``: the run's; ``linear``: ``None``
    where the file has no such table."""

    file: str
    models: tuple[str, ...]
    quick: bool
    full: bool
    arm: Arm
    muscles: Muscles
    simulation: Bins
    excitation: Excitation
    perturbation: Perturbation
    stability: Stability
    search: Search
    regions: tuple[Region, ...]
    analysis: Analysis
    output: Stride
    linear: Linear | None = None
    seed: int = 0


def region(c: Exp2Config, region_id: str) -> Region:
    """The ``[[regions]]`` entry ``region_id`` (a ``StopIteration`` where there is none, as before)."""
    return next(r for r in c.regions if r.id == region_id)


def of(cfg: Mapping[str, Any]) -> Exp2Config:
    """The typed view of ``cfg`` (a config of :func:`musclesim.experiments.registry.load`; the rules
    between its keys are checked where the protocol reads them: :func:`~musclesim.experiments.exp2.protocol.preflight`
    and :func:`~musclesim.experiments.exp2.protocol.run`)."""
    return typed(Exp2Config, cfg)
