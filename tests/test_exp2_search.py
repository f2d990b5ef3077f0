"""Experiment 2's threshold search and stability criterion on stand-ins with known answers."""

from __future__ import annotations

import numpy as np
import pytest

from musclesim.executor import TaskRecord, get_executor
from musclesim.experiments.stability import (Criterion, SearchSpec, SimulationLimit, ThresholdSearch, classify,
                                             drive, find_threshold)

SPEC = SearchSpec(coarse=(0.0, 0.25, 0.5, 0.75, 1.0), tolerance=0.005, probes_above=(1.0, 2.0),
                  probes_below=(1.0,))


@pytest.mark.parametrize("threshold", [0.0123, 0.25, 0.3141, 0.5001, 0.99])
def test_step_oracle_threshold_found_to_tolerance(threshold):
    res = find_threshold(lambda e: e >= threshold, SPEC)
    lo, hi = res["bracket"]
    assert lo < threshold <= hi            # the true threshold is inside the final bracket ...
    assert hi - lo <= SPEC.tolerance       # ... which is no wider than the tolerance
    assert res["min_excitation"] == hi and hi - threshold <= SPEC.tolerance
    assert res["monotone"] is True and res["monotone_near_threshold"] is True
    assert res["violations"] == []
    # coarse grid (5) + bisection of a 0.25 cell to <= 0.005 (6) + probes (<= 3)
    assert res["n_evaluated"] <= 5 + 6 + 3


def test_no_stable_excitation_gives_none_after_the_coarse_grid():
    res = find_threshold(lambda e: False, SPEC)
    assert res["min_excitation"] is None and res["bracket"] is None
    assert res["n_evaluated"] == 5


def test_stable_at_the_lower_bound():
    res = find_threshold(lambda e: True, SPEC)
    assert res["min_excitation"] == 0.0 and res["n_evaluated"] == 5


def test_non_monotone_oracle_is_flagged():
    # stable on [0.30, 0.60) and again from 0.80: unstable at 0.75, above the stable 0.5
    res = find_threshold(lambda e: 0.30 <= e < 0.60 or e >= 0.80, SPEC)
    assert res["monotone"] is False
    assert [0.75, 0.5] in res["violations"]
    assert 0.25 < res["min_excitation"] <= 0.305


def test_non_monotone_near_the_threshold_is_flagged_by_the_probes():
    # an unstable sliver just above the threshold that bisection steps over
    thr = 0.3
    res = find_threshold(lambda e: e >= thr and not (0.3085 <= e < 0.3135), SPEC)
    assert res["monotone_near_threshold"] is False and res["monotone"] is False


def _oracle_task(args):
    """Module-level task for the executor: a step oracle per search key."""
    return {"stable": args["e"] >= args["thr"], "simulated_s": 1.0, "wall_s": 0.0}


THRESHOLDS = {"a/r1": 0.137, "a/r2": 0.61, "b/r1": 2.0, "b/r2": 0.0}


def _drive(record, workers, max_new=None):
    searches = {k: ThresholdSearch(SPEC) for k in THRESHOLDS}
    with get_executor(workers=workers) as ex:
        n = drive(searches, lambda k, e: {"e": e, "thr": THRESHOLDS[k]}, _oracle_task, ex, record, max_new=max_new)
    return n, {k: s.result() for k, s in searches.items()}


def test_drive_resumes_after_a_limit_and_matches_an_uninterrupted_run(tmp_path):
    with TaskRecord(tmp_path / "full.jsonl") as rec:
        n_full, full = _drive(rec, 1)
    with TaskRecord(tmp_path / "part.jsonl") as rec:
        with pytest.raises(SimulationLimit, match="stopped after 7 new simulations"):
            _drive(rec, 2, max_new=7)
        assert len(rec) == 7
    with TaskRecord(tmp_path / "part.jsonl") as rec:
        n_rest, resumed = _drive(rec, 2)
    assert resumed == full
    assert n_rest == n_full - 7            # nothing recorded was redone
    assert full["a/r1"]["bracket"][0] < 0.137 <= full["a/r1"]["bracket"][1]
    assert full["b/r1"]["min_excitation"] is None and full["b/r2"]["min_excitation"] == 0.0


# ---- the criterion --------------------------------------------------------------------------------
CRIT = Criterion(t_end=10.0, band=1e-3, window=1.0, outward_velocity_tol=3.125e-4, fall_distance=0.05,
                 check_every=0.5)
T = np.arange(0, 40001) * 2.5e-4


def _verdict(angle):
    return classify(T, 0.32 * np.abs(angle), angle, CRIT)


def test_decaying_and_bounded_oscillations_are_stable():
    decay = 2e-3 * np.exp(-T) * np.sin(20 * T)
    assert _verdict(decay)["stable"] is True
    # a sustained oscillation of 0.5 mm amplitude around an offset: stable, whatever its phase at 10 s
    for phase in np.linspace(0, np.pi, 7):
        v = _verdict(1e-3 + 5e-4 * np.sin(23 * T + phase))
        assert v["stable"] is True, v


def test_outside_band_and_moving_away_are_unstable():
    v = _verdict(4e-3 + 0 * T)                                  # 1.28 mm from neutral at the end
    assert v["stable"] is False and v["reason"] == "outside_band"
    assert v["max_dev_window_m"] == pytest.approx(0.32 * 4e-3)
    creep = 1e-3 * (T / 10.0) ** 4                             # still within 1 mm but drifting out
    v = _verdict(creep)
    assert v["max_dev_window_m"] < 1e-3 and v["reason"] == "moving_away"
    assert v["outward_velocity_rad_per_s"] == pytest.approx(3.47e-4, rel=0.02)


def test_fall_is_unstable_and_an_early_stop_needs_a_fall():
    t = T[T <= 3.0]
    angle = 1e-3 * np.exp(3 * t)
    v = classify(t, 0.32 * angle, angle, CRIT)
    assert v["stable"] is False and v["reason"] == "fell" and v["t_stop_s"] == 3.0
    with pytest.raises(ValueError, match="without falling"):
        classify(t, 0 * t, 0 * t, CRIT)
