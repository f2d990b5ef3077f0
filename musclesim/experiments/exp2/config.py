"""Experiment 2 (stability of an upright arm): the tables of its scenario file (``SCHEMA``) and the
published keys it must give."""

from __future__ import annotations

from typing import Any

from ..base import N_BINS, N_BINS_THESIS
from ..config import ArrayOfTables, Key, Table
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
