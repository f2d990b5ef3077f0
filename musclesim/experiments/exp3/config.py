"""Experiment 3 (optimised reaches): the tables of its scenario file (``SCHEMA``), the published keys
it must give, and the typed, frozen view of a validated config (:class:`Exp3Config`, :func:`of`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

from ..base import N_BINS
from ..config import ArrayOfTables, Key, Table, typed
from ..variants import VARIANTS


# ---- scenario schema -------------------------------------------------------------------------------
SCHEMA: dict[str, Any] = {
    "arm": Table({
        "model": Key("str", doc="shipped MJCF model (musclesim.sim.Simulation.load name)"),
        "hand_site": Key("str", doc="site whose position is the end point x4, y4"),
        "shoulder_joint": Key("str"),
        "elbow_joint": Key("str"),
        "elbow_branch": Key("int", lo=-1, hi=1, doc="+1: flexed elbow (q_elbow > 0) inverse-kinematics branch"),
    }),
    "reach": Table({
        "start": Key("floats", "m", min_len=2, doc="hand start [x, y] in the model frame (shoulder at origin)"),
        "directions_deg": Key("floats", "deg", lo=-360.0, hi=360.0, min_len=1,
                              doc="reach directions from start (0 = +x, 90 = +y, away from the shoulder)"),
        "distances": Key("floats", "m", lo=0.0, lo_open=True, hi=0.64, min_len=1,
                         doc="reach distances; the reaches are every direction x every distance"),
        "duration": Key("float", "s", lo=0.0, lo_open=True, doc="movement time of the minimum-jerk reach"),
        "t_end": Key("float", "s", lo=0.0, lo_open=True, hi=10.0, doc="end of the cost integral (t_f of eq. 2.49)"),
    }),
    "muscle_group": ArrayOfTables(Table({
        "muscles": Key("strs", min_len=1, doc="muscle names of the model's .muscles.toml"),
        "l_ce_opt": Key("float", "m", lo=0.0, lo_open=True, doc="optimal CE length (table A.3)"),
        "l_ce0": Key("float", "m", lo=0.0, lo_open=True,
                     doc="passive CE length at the start pose (table A.3); sets the tendon slack length"),
    }), min_len=1),
    "simulation": Table({
        "n_bins": N_BINS,
    }),
    "controller": Table({
        "control_dt": Key("float", "s", lo=0.0, lo_open=True, hi=0.05,
                          doc="control interval; a whole number of MuJoCo steps"),
        "delay": Key("float", "s", lo=0.0, hi=0.2,
                     doc="feedback delay of the length/velocity errors; a whole number of control intervals "
                         "(0: the thesis's undelayed law)"),
        "sensitivity_delay": Key("float", "s", lo=0.0, hi=0.2, required=False,
                                 doc="a second feedback delay at which every optimum is re-simulated (not "
                                     "re-optimised): the sensitivity of the cost verdict to a reflex delay"),
        "u_min": Key("float", "-", lo=0.0, hi=1.0, doc="lower clip of eq. 2.48"),
        "u_max": Key("float", "-", lo=0.0, hi=1.0, doc="upper clip of eq. 2.48"),
        "u_initial": Key("float", "-", lo=0.0, hi=1.0, doc="excitation and activation at t = 0"),
    }),
    "optimiser": Table({
        "objective": Key("str", choices=("radial", "euclidean"),
                         doc="radial: thesis eq. 2.49; euclidean: |p - p_opt|^2"),
        "bounds": Table({
            "a": Key("range", "1/m", doc="[lower, upper] of a"),
            "b": Key("range", "s/m", doc="[lower, upper] of b"),
            "c": Key("range", "-", doc="[lower, upper] of c"),
            "d": Key("range", "-", doc="[lower, upper] of d"),
        }),
        "restarts": Key("int", "-", lo=1, hi=1000,
                        doc="independently seeded optimisations per model and reach (paired across models)"),
        "popsize": Key("int", "-", lo=1, doc="scipy popsize: population = popsize * 4"),
        "maxiter": Key("int", "-", lo=0, doc="generations after the initial population"),
        "tol": Key("float", "-", lo=0.0),
        "mutation": Key("floats", "-", lo=0.0, hi=2.0, min_len=2, doc="dithering range [lo, hi]"),
        "recombination": Key("float", "-", lo=0.0, hi=1.0),
        "strategy": Key("str", choices=("best1bin", "rand1bin", "currenttobest1bin", "best2bin")),
        "polish": Key("bool", doc="L-BFGS-B polish of the best member (serial, extra evaluations)"),
        "failure_cost": Key("float", "m^2 s", lo=0.0, lo_open=True,
                            doc="cost given to a run whose muscles fail (non-finite state)"),
    }),
    "robustness": Table({
        "scales_percent": Key("floats", "%", lo=-100.0, hi=1000.0, min_len=2,
                              doc="parameter changes around the optimum"),
        "models": Key("strs", choices=tuple(VARIANTS), required=False,
                      doc="models whose optima are swept (default: every model)"),
    }),
    "profile": Table({
        "a": Key("floats", "1/m", lo=0.0, min_len=2,
                 doc="values of a at which the cost is evaluated, the other parameters at each reach's best "
                     "optimum (evidence for or against an interior optimum; may exceed the bounds)"),
    }),
    "analysis": Table({
        "optimum_fraction": Key("float", "-", lo=0.0, lo_open=True, hi=1.0,
                                doc="an 'optimum is found' when the optimised reach runs and its cost is below "
                                    "this fraction of the cost of an arm that does not move"),
        "bound_fraction": Key("float", "-", lo=0.0, hi=0.5,
                              doc="an optimum 'is on a bound' when a parameter lies within this fraction of its "
                                  "range of a bound"),
    }),
}


THESIS_MODELS = ("huxley", "hill_expanded")


THESIS_KEYS = ("cost_huxley", "cost_hill_expanded", "cost_ratio") + tuple(
    f"{m}_{n}" for m in THESIS_MODELS for n in ("a", "b", "c", "d"))


CLAIM_KEYS = ("huxley_lower_cost", "huxley_more_robust_a", "huxley_more_robust_b",
              "hill_expanded_more_robust_c", "hill_expanded_more_robust_d", "hill_simple_no_optimum")


# ---- the typed view -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class Arm:
    """``[arm]``: the shipped MJCF model, the hand's site, the two hinges and the elbow's IK branch."""

    model: str
    hand_site: str
    shoulder_joint: str
    elbow_joint: str
    elbow_branch: int


@dataclass(frozen=True)
class Reach:
    """``[reach]``: start (m), directions (deg), distances (m), movement time and cost horizon (s)."""

    start: tuple[float, ...]
    directions_deg: tuple[float, ...]
    distances: tuple[float, ...]
    duration: float
    t_end: float


@dataclass(frozen=True)
class MuscleGroup:
    """One ``[[muscle_group]]`` entry: its muscles and their optimal and start CE length (m)."""

    muscles: tuple[str, ...]
    l_ce_opt: float
    l_ce0: float


@dataclass(frozen=True)
class Bins:
    """``[simulation]``: the Huxley bins."""

    n_bins: int


@dataclass(frozen=True)
class Controller:
    """``[controller]``: control interval and feedback delay (s; ``sensitivity_delay``: ``None`` where not
    given) and the excitation clip and start (-)."""

    control_dt: float
    delay: float
    u_min: float
    u_max: float
    u_initial: float
    sensitivity_delay: float | None = None


@dataclass(frozen=True)
class Bounds:
    """``[optimiser.bounds]``: each parameter's range, ``(lower, upper)`` (a single number is refused
    by the protocol)."""

    a: float | tuple[float, float]
    b: float | tuple[float, float]
    c: float | tuple[float, float]
    d: float | tuple[float, float]


@dataclass(frozen=True)
class Optimiser:
    """``[optimiser]``: the objective, the bounds and the differential evolution's settings."""

    objective: str
    bounds: Bounds
    restarts: int
    popsize: int
    maxiter: int
    tol: float
    mutation: tuple[float, ...]
    recombination: float
    strategy: str
    polish: bool
    failure_cost: float


@dataclass(frozen=True)
class Robustness:
    """``[robustness]``: the parameter changes (%) and the models swept (``None``: every model)."""

    scales_percent: tuple[float, ...]
    models: tuple[str, ...] | None = None


@dataclass(frozen=True)
class Profile:
    """``[profile]``: the values of a (1/m) of the cost profile."""

    a: tuple[float, ...]


@dataclass(frozen=True)
class Analysis:
    """``[analysis]``: when an optimum is 'found' and 'on a bound' (fractions, -)."""

    optimum_fraction: float
    bound_fraction: float


@dataclass(frozen=True)
class Exp3Config:
    """A validated ``scenarios/exp3.toml`` (its ``[quick]`` or ``[full]`` table and ``--set`` values
    applied), typed and frozen. ``file``: where it was read; ``seed``: the run's."""

    file: str
    models: tuple[str, ...]
    quick: bool
    full: bool
    arm: Arm
    reach: Reach
    muscle_group: tuple[MuscleGroup, ...]
    simulation: Bins
    controller: Controller
    optimiser: Optimiser
    robustness: Robustness
    profile: Profile
    analysis: Analysis
    seed: int = 0


def of(cfg: Mapping[str, Any]) -> Exp3Config:
    """The typed view of ``cfg`` (a config of :func:`musclesim.experiments.registry.load`; the bounds'
    order is checked where the protocol reads them, :func:`~musclesim.experiments.exp3.protocol.run`)."""
    return typed(Exp3Config, cfg)
