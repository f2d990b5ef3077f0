"""Stability criterion and threshold search of Experiment 2 (thesis 2.4), independent of any arm.

* :func:`classify` -- the stability verdict of one recorded run (pure function of its arrays).
* :class:`ThresholdSearch` -- the least excitation in ``[lower, upper]`` that is stable: a coarse
  grid, bisection inside the first stable grid cell to ``tolerance``, then probes around the
  threshold that check stability is monotone there. A deterministic state machine: it asks for
  excitations (:meth:`~ThresholdSearch.pending`) and is told verdicts (:meth:`~ThresholdSearch.tell`).
* :func:`drive` -- runs many searches through one :mod:`musclesim.executor` executor, in rounds,
  recording every finished simulation in a :class:`~musclesim.executor.TaskRecord` as it finishes;
  verdicts already in the record are reused, so a killed run resumes and redoes nothing finished.
  Which excitations a search visits depends only on the verdicts, never on the worker count or the
  order tasks finish in, so 1 and N workers give identical results.

The precise criterion (what is evaluated when, and why) is in docs/models.md, section
"Experiment 2: stability criterion and perturbation".
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Mapping

import numpy as np

from ..io import UserError

__all__ = ["Criterion", "classify", "SearchSpec", "ThresholdSearch", "find_threshold", "drive",
           "SimulationLimit", "exc_key"]


# ---- the criterion ------------------------------------------------------------------------------
@dataclass(frozen=True)
class Criterion:
    """Numbers of the stability criterion (SI units).

    ``t_end`` (s): end of the run ("after at most 10 s"); ``band`` (m): the ball must stay within it
    of its neutral (start) position; ``window`` (s): both conditions are evaluated over
    ``[t_end - window, t_end]``; ``outward_velocity_tol`` (rad/s): largest net angular velocity of the
    ball-carrying limb away from neutral that still counts as "not positive"; ``fall_distance`` (m):
    a ball this far from neutral has fallen -- the run stops there, unstable; ``check_every`` (s):
    how often a running simulation is checked for a fall."""

    t_end: float = 10.0
    band: float = 1e-3
    window: float = 1.0
    outward_velocity_tol: float = 3.125e-5
    fall_distance: float = 0.05
    check_every: float = 0.5

    def __post_init__(self) -> None:
        if not 0 < self.window <= self.t_end:
            raise ValueError(f"stability.window = {self.window} s must be in (0, t_end = {self.t_end}] s")
        if not self.fall_distance > self.band > 0:
            raise ValueError(f"need fall_distance ({self.fall_distance} m) > band ({self.band} m) > 0")


def fell(ball_dev: np.ndarray, crit: Criterion) -> bool:
    """Whether the ball has reached ``fall_distance`` from neutral anywhere in ``ball_dev`` (m)."""
    return bool(np.nanmax(ball_dev, initial=0.0) >= crit.fall_distance)


def classify(t: np.ndarray, ball_dev: np.ndarray, limb_dev: np.ndarray, crit: Criterion) -> dict[str, Any]:
    """Stability verdict of one run.

    Args:
        t: ``(n,)`` sample times (s), ascending, from 0.
        ball_dev: ``(n,)`` distance of the ball from its neutral position (m).
        limb_dev: ``(n,)`` angle of the ball-carrying limb minus its neutral angle (rad).
    A run that stopped early (``t[-1] < t_end``) must have fallen. Returns a JSON-able dict:
    ``stable``, ``reason`` (``stable`` | ``fell`` | ``outside_band`` | ``moving_away``),
    ``max_dev_window_m`` (condition 1), ``outward_velocity_rad_per_s`` (condition 2),
    ``max_dev_m`` (whole run), ``t_stop_s``."""
    t = np.asarray(t, dtype=float)
    d = np.asarray(ball_dev, dtype=float)
    a = np.abs(np.asarray(limb_dev, dtype=float))
    out: dict[str, Any] = {"t_stop_s": float(t[-1]), "max_dev_m": float(np.nanmax(d))}
    if fell(d, crit) or not np.all(np.isfinite(d)):
        return {**out, "stable": False, "reason": "fell", "max_dev_window_m": None,
                "outward_velocity_rad_per_s": None}
    dt = float(t[1] - t[0]) if t.size > 1 else 0.0
    if t[-1] < crit.t_end - 0.5 * dt:
        raise ValueError(f"run stopped at t = {t[-1]} s < t_end = {crit.t_end} s without falling")
    w0 = crit.t_end - crit.window
    win = t >= w0 - 0.5 * dt
    mid = w0 + 0.5 * crit.window
    first, second = win & (t < mid), win & (t >= mid)
    cond1 = float(np.max(d[win]))
    # net outward angular velocity: the change of the mean |deviation| between the two halves of
    # the window, over the time between their centres (a time-averaged d|alpha - alpha0|/dt)
    v_out = float((np.mean(a[second]) - np.mean(a[first])) / (0.5 * crit.window))
    out.update(max_dev_window_m=cond1, outward_velocity_rad_per_s=v_out)
    if cond1 > crit.band:
        return {**out, "stable": False, "reason": "outside_band"}
    if v_out > crit.outward_velocity_tol:
        return {**out, "stable": False, "reason": "moving_away"}
    return {**out, "stable": True, "reason": "stable"}


# ---- the search -----------------------------------------------------------------------------------
def exc_key(e: float) -> str:
    """Canonical text of an excitation (9 decimals): the task-record key part."""
    return f"{e:.9f}"


def _r(x: float) -> float:
    return round(float(x), 9)


@dataclass(frozen=True)
class SearchSpec:
    """``coarse``: grid evaluated first (ascending, must include ``upper``); ``tolerance``: final
    bracket width; ``probes_above`` / ``probes_below``: extra points at the threshold plus / the
    bracket's lower end minus these multiples of ``tolerance`` (the monotonicity check)."""

    coarse: tuple[float, ...] = (0.0, 0.25, 0.5, 0.75, 1.0)
    tolerance: float = 0.005
    probes_above: tuple[float, ...] = (1.0, 2.0)
    probes_below: tuple[float, ...] = (1.0,)
    lower: float = 0.0
    upper: float = 1.0

    def __post_init__(self) -> None:
        c = list(self.coarse)
        if not c or c != sorted(set(c)):
            raise ValueError(f"search.coarse = {c}: needs distinct ascending values")
        if c[0] < self.lower or c[-1] != self.upper:
            raise ValueError(f"search.coarse = {c}: must lie in [{self.lower}, {self.upper}] and end at {self.upper}")
        if not self.tolerance > 0:
            raise ValueError(f"search.tolerance = {self.tolerance}: must be > 0")


class ThresholdSearch:
    """The least stable excitation for one (model, region); see the module docstring.

    Phases: ``coarse`` (all grid points at once) -> ``bisect`` (one midpoint per round, inside
    ``(lo, hi]`` where ``hi`` is the least stable grid point and ``lo`` the grid point below it, or
    ``lower``, taken as unstable without simulating when it is not on the grid) -> ``probe`` (all
    probes at once) -> ``done``. No stable grid point: ``min_excitation`` is None."""

    def __init__(self, spec: SearchSpec):
        self.spec = spec
        self.known: dict[float, bool] = {}
        self.phase = "coarse"
        self.lo: float | None = None
        self.hi: float | None = None
        self._probes: list[float] = []

    # -- protocol ---------------------------------------------------------------------------------
    @property
    def done(self) -> bool:
        """Whether the search has finished."""
        return self.phase == "done"

    def pending(self) -> list[float]:
        """Excitations whose verdicts the search needs next (none once done)."""
        if self.phase == "coarse":
            want = [_r(x) for x in self.spec.coarse]
        elif self.phase == "bisect":
            want = [_r(0.5 * (self.lo + self.hi))]
        elif self.phase == "probe":
            want = self._probes
        else:
            want = []
        return [x for x in want if x not in self.known]

    def tell(self, e: float, stable: bool) -> None:
        """The verdict at excitation ``e`` (one of :meth:`pending`)."""
        self.known[_r(e)] = bool(stable)
        self._advance()

    # -- transitions ------------------------------------------------------------------------------
    def _advance(self) -> None:
        while not self.done and not self.pending():
            if self.phase == "coarse":
                grid = [_r(x) for x in self.spec.coarse]
                stable = [x for x in grid if self.known[x]]
                if not stable:
                    self.phase = "done"
                    return
                self.hi = stable[0]
                below = [x for x in grid if x < self.hi]
                self.lo = below[-1] if below else _r(self.spec.lower)
                if self.hi == self.lo:  # the lower bound itself is stable
                    self.phase = "done"
                    return
                self.phase = "bisect"
            elif self.phase == "bisect":
                if self._can_halve():
                    m = _r(0.5 * (self.lo + self.hi))
                    if m in self.known:
                        if self.known[m]:
                            self.hi = m
                        else:
                            self.lo = m
                    if self._can_halve():
                        continue
                self._probes = self._probe_points()
                self.phase = "probe"
            elif self.phase == "probe":
                self.phase = "done"

    def _can_halve(self) -> bool:
        """The bracket is wider than the tolerance and has a midpoint of its own (one that does not
        round to an end: the task keys resolve 1e-9, so a smaller tolerance ends the bisection there)."""
        m = _r(0.5 * (self.lo + self.hi))
        return self.hi - self.lo > self.spec.tolerance and m not in (self.lo, self.hi)

    def _probe_points(self) -> list[float]:
        s = self.spec
        pts = [_r(self.hi + k * s.tolerance) for k in s.probes_above]
        pts += [_r(self.lo - k * s.tolerance) for k in s.probes_below]
        return sorted({p for p in pts if s.lower <= p <= s.upper})

    # -- result -----------------------------------------------------------------------------------
    def result(self) -> dict[str, Any]:
        """JSON-able: ``min_excitation`` (least stable excitation found, or None), ``bracket``
        ``[lo, hi]`` (the threshold lies in ``(lo, hi]``), ``monotone`` and its ``violations``
        (pairs ``[unstable e, stable e]`` with the unstable one higher), ``evaluated``."""
        pts = sorted(self.known)
        stable = [e for e in pts if self.known[e]]
        unstable = [e for e in pts if not self.known[e]]
        viol = [[u, s] for s in stable for u in unstable if u > s]
        near = None
        if self.hi is not None and self.lo is not None and self.hi != self.lo:
            ps = [p for p in self._probes]
            near = all(self.known.get(p) == (p > self.hi - 1e-12) for p in ps if p in self.known)
        return {"min_excitation": self.hi, "bracket": None if self.hi is None else [self.lo, self.hi],
                "monotone": not viol, "monotone_near_threshold": near, "violations": viol,
                "least_stable_seen": stable[0] if stable else None,
                "evaluated": [[e, self.known[e]] for e in pts], "n_evaluated": len(pts)}


def find_threshold(oracle: Callable[[float], bool], spec: SearchSpec = SearchSpec()) -> dict[str, Any]:
    """Serial search with a stability oracle ``oracle(e) -> bool`` (tests, stand-ins)."""
    s = ThresholdSearch(spec)
    while not s.done:
        for e in s.pending():
            s.tell(e, oracle(e))
    return s.result()


# ---- running many searches ----------------------------------------------------------------------
class SimulationLimit(UserError):
    """Raised by :func:`drive` when ``max_new`` simulations have been run and recorded."""


def drive(searches: Mapping[str, ThresholdSearch], make_args: Callable[[str, float], Any],
          fn: Callable[[Any], Mapping[str, Any]], executor: Any, record: Any, *,
          max_new: int | None = None, on_result: Callable[[str, Mapping[str, Any], bool], None] | None = None
          ) -> int:
    """Advance every search to the end; returns the number of simulations run (not reused).

    ``make_args(search_key, e)`` gives the task arguments of ``fn`` (module-level, deterministic);
    ``fn(args)`` returns a JSON-able dict with a boolean ``"stable"``. Task keys are
    ``"<search_key>/<exc_key(e)>"``. Each round submits what every search needs next, all at once;
    results are recorded as they finish (``record.add``). ``max_new``: stop with
    :class:`SimulationLimit` after that many new simulations (a deliberate kill, for tests and
    time-boxed runs). ``on_result(key, result, reused)`` is called for each verdict."""
    n_new = 0
    while True:
        # feed verdicts already recorded (resume); a told verdict may unlock further known ones
        progressed = True
        while progressed:
            progressed = False
            for sk, s in searches.items():
                for e in s.pending():
                    key = f"{sk}/{exc_key(e)}"
                    if key in record:
                        res = record.done[key]
                        s.tell(e, bool(res["stable"]))
                        if on_result:
                            on_result(key, res, True)
                        progressed = True
        batch: dict[str, Any] = {}
        where: dict[str, tuple[str, float]] = {}
        for sk, s in searches.items():
            for e in s.pending():
                key = f"{sk}/{exc_key(e)}"
                batch[key] = make_args(sk, e)
                where[key] = (sk, e)
        if not batch:
            if all(s.done for s in searches.values()):
                return n_new
            raise AssertionError("searches pending but nothing to run")  # pragma: no cover
        if max_new is not None and n_new >= max_new:
            raise SimulationLimit(f"stopped after {n_new} new simulations (limit {max_new}); "
                                  f"every finished one is recorded, resume with --resume")
        for key, res in executor.map(fn, batch):
            record.add(key, res)
            n_new += 1
            sk, e = where[key]
            searches[sk].tell(e, bool(res["stable"]))
            if on_result:
                on_result(key, res, False)
            if max_new is not None and n_new >= max_new:
                raise SimulationLimit(f"stopped after {n_new} new simulations (limit {max_new}); "
                                      f"every finished one is recorded, resume with --resume")
