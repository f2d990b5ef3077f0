"""Estimation of Huxley parameters from wrist ramp-and-hold recordings ([V] II.B, III).

Per subject, one nonlinear least-squares problem (``scipy.optimize.least_squares``, trust-region
reflective, bounds): the hand parameters ``m_hand, k_hand, b_hand`` are shared by all the subject's
trials ([V]: "held equal across conditions"), and every trial has its own Huxley ``h, f1, g1, g3``
([V]: optimised per condition; estimates averaged over the repetitions). The residual is the
smoothed measured torque minus the reduced model's torque (:func:`~musclesim.wrist.model.simulate_reduced`,
driven by the smoothed measured handle angle) over the first ``window`` s after the onset. The
Jacobian is block sparse (a trial's residual depends on its own 4 parameters and the 3 shared
ones), so finite differences cost 8 evaluations of all trials per iteration.

Parameters are scaled: the optimiser works on ``z = ln(theta / nominal)``, bounded to
``|z| <= ln(bound_factor)``. Several starts (the nominal one and ``n_starts - 1`` log-normal
perturbations, seeded per subject) are run and the lowest cost kept.

Uncertainty: the residuals of a smoothed recording are correlated over the filter's length, so the
textbook ``cov(z) = s^2 (J^T J)^+`` (white residuals) is wrong in both directions: it is too small
for the torque noise (smoothed, its low frequencies stay) and too large for the angle noise (it
enters through the handle velocity, mostly at high frequencies). We use the heteroscedasticity-
and autocorrelation-consistent (Newey-West) sandwich ``cov(z) = (J^T J)^+ M (J^T J)^+`` with
``M = N/(N-P) sum_trials sum_{|l|<=L} (1 - |l|/(L+1)) sum_i r_i r_{i+l} J_i^T J_{i+l}`` (lags within a
trial; ``L`` = the smoothing window in samples; 0 without smoothing: White's heteroscedasticity-
consistent estimator, ``s^2 (J^T J)^+`` when the residuals have one variance); standard errors
``se(theta) = theta * se(z)`` (delta method); the correlation matrix of each trial's
``(h, f1, g1, g3, m_hand, k_hand, b_hand)`` says which parameters trade off.

VAF (%) = ``100 (1 - var(y - y_model) / var(y))`` over the window ([V] IV), against the smoothed
torque that was fitted (``vaf``) and against the raw torque (``vaf_raw``).

(Size, ~500 lines: one estimator -- residual, block-sparse Jacobian, the solver call, the sandwich
covariance -- whose pieces share the parameter scaling; the whole-set driver is :mod:`.fitset`.)
"""

from __future__ import annotations

import math
import time
import zlib
from dataclasses import asdict, dataclass, field, replace
from typing import Any, Mapping, Sequence

import numpy as np
from scipy.optimize import least_squares

from .model import (HAND_NAMES, HUXLEY_NAMES, HandParams, WristSetup, activation_for, load_setup, mjcf_hand,
                    nominal_huxley, simulate_reduced)
from .recordings import RecordingSet, Trial
from .sensor import lowpass2
from .signal import derivative, savgol_samples, smooth

__all__ = ["FitOptions", "Prepared", "prepare", "sensed", "vaf", "sandwich_covariance", "fit_subject", "fit_subject_task", "split_holdable",
           "condition_means", "group_summary", "nominal_huxley", "identifiability"]

PARAM_NAMES = HUXLEY_NAMES + HAND_NAMES
#: ``FitOptions.solver``: scipy trf with the dense SVD ("trf", default) or LSMR ("lsmr") trust-region solver
SOLVERS = ("trf", "lsmr")
_BAD_RESIDUAL = 10.0  # N m, returned where the model cannot be evaluated (keeps the optimiser away)


@dataclass(frozen=True)
class FitOptions:
    """Settings of the estimation. Times in s.

    Attributes:
        window: fit window after the onset ([V] III: 60 ms, before reflexes).
        pre: rest simulated before the onset (the model starts at rest there).
        baseline: resting data needed before the onset; the initial torque is its mean.
        baseline_guard: left out of that mean before the onset (plus half the smoothing window): the
            detected onset lies up to ~1 ms after the handle's first motion (the servo's tracking lag,
            signal.py), and the torque already moves then (2 ms: the error in tau0 drops from 7e-4 to
            < 1e-6 N m on the synthetic trials).
        savgol_window, savgol_order: Savitzky-Golay smoothing ([V] III; window/order not printed: gap,
            2 ms / cubic keeps the onset transient of the hand (~35 Hz) and removes sensor noise; the
            handle velocity is the fourth-order derivative of the smoothed angle). 0 switches smoothing off.
        n_starts, start_spread: starts (nominal + log-normal perturbations with this sd of ln theta);
            every start runs ``probe_nfev`` iterations, the best continues to ``max_nfev``.
        bound_factor: bounds nominal / f ... nominal * f for every parameter.
        max_nfev: function evaluations per start (least_squares).
        tol: least_squares ``ftol = xtol = gtol`` (a relative cost change of 1e-8 is far below what noise
            at the 1 % level can distinguish).
        solver: ``"trf"`` (default) -- ``scipy.optimize.least_squares``, trust-region reflective with
            ``tr_solver="exact"``, a dense SVD of the whole Jacobian per iteration (45 trials:
            27 000 x 183, ~0.3 s each, about half the fit's time) -- or ``"lsmr"`` -- the same with
            ``tr_solver="lsmr"`` (iterative, no SVD: about half the time on noisy data, but its inexact
            steps converge slowly in the ill-conditioned g1-g3 valley of noise-free data, where it can
            stop at max_nfev with h, f1, g1 ~0.1 % and g3 ~5 % from the optimum of a slow trial). Our block Levenberg-Marquardt was removed: on the
            same noisy recordings it needed 1.4-1.8x the CPU time of lsmr for the same recovery
            (bench/bench_wrist.py --compare, docs/models.md, "Wrist: validation").
        n_bins: Huxley grid of the model (must match the model that made synthetic data).
        model_dt: largest model step; recordings are integrated at dt_rec / ceil(dt_rec / model_dt).
        stderr_lags: lags of the Newey-West standard errors (module docstring); None = the smoothing
            window in samples (0 without smoothing: white residuals).
        sensor_bandwidth_hz, sensor_damping: a known (calibrated) torque-sensor low-pass applied to the
            model's torque before it is compared with the recording (:func:`musclesim.wrist.sensor.lowpass2`);
            0 = none (the default; [V] models no sensor).
        nominal: starting values {h, f1, g1, g3, m_hand, k_hand, b_hand} (default: thesis A.1, MJCF).
        seed: seeds the random starts (one stream per subject).
    """

    window: float = 0.06
    pre: float = 0.005
    baseline: float = 0.01
    baseline_guard: float = 0.002
    savgol_window: float = 0.002
    savgol_order: int = 3
    n_starts: int = 3
    start_spread: float = 0.3
    bound_factor: float = 10.0
    max_nfev: int = 100
    probe_nfev: int = 6
    tol: float = 1e-8
    n_bins: int = 600
    model_dt: float = 1e-4
    stderr_lags: int | None = None
    solver: str = "trf"
    sensor_bandwidth_hz: float = 0.0
    sensor_damping: float = 0.7
    nominal: Mapping[str, float] = field(default_factory=dict)
    seed: int = 0

    def __post_init__(self) -> None:
        if self.solver not in SOLVERS:
            raise ValueError(f"FitOptions.solver = {self.solver!r}: must be one of {', '.join(SOLVERS)}")

    def resolved_nominal(self) -> dict[str, float]:
        """The starting values: the defaults with ``nominal`` applied."""
        nom = {**nominal_huxley(), **mjcf_hand().as_dict()}
        nom.update({k: float(v) for k, v in self.nominal.items()})
        return nom

    def to_json(self) -> dict[str, Any]:
        """The options as a JSON-able dict (recorded in ``fit.json``)."""
        d = asdict(self)
        d["nominal"] = self.resolved_nominal()
        return d


@dataclass
class Prepared:
    """A trial ready for the model: smoothed, cut, on the model grid.

    ``qh`` (rad), ``vh`` (rad/s): handle angle (smoothed) and velocity (fourth-order central
    differences of that angle, :func:`~musclesim.wrist.signal.derivative`) on the model grid from
    ``pre`` s before the onset; ``idx``: model-grid indices of the window samples; ``y`` / ``y_raw``
    (N m): smoothed / raw torque there; ``t_rel`` (s): their times from the onset; ``tau0`` (N m):
    initial torque (mean of the resting baseline); ``smooth_samples``: the Savitzky-Golay window in
    recording samples (0: not smoothed)."""

    key: str
    subject: str
    condition: str
    repetition: int
    velocity: float | None
    initial_torque: float | None
    onset: float
    onset_source: str
    qh: np.ndarray
    vh: np.ndarray
    dt: float
    idx: np.ndarray
    y: np.ndarray
    y_raw: np.ndarray
    t_rel: np.ndarray
    tau0: float
    smooth_samples: int = 0


def prepare(trial: Trial, opts: FitOptions) -> Prepared:
    """Smooth ([V] III), take the initial torque from the resting baseline and cut the fit window."""
    t = trial.t
    dt_rec = trial.dt
    order = opts.savgol_order
    win = savgol_samples(opts.savgol_window, dt_rec, order)
    q_s = smooth(trial.angle, window=win, order=order)
    v_s = derivative(q_s, dt_rec)  # of the smoothed angle, not the filter's own derivative (signal.py)
    y_s = smooth(trial.torque, window=win, order=order)
    i_on = int(np.searchsorted(t, trial.onset))
    i_start = int(np.searchsorted(t, trial.onset - opts.pre, side="right")) - 1
    i_start = max(i_start, 0)
    # resting baseline: from the start of the trial to baseline_guard + half a smoothing window
    # before the onset; the raw torque (its mean is what smoothing would give, minus the onset's
    # spread into the last half window)
    i_base_end = max(int(np.searchsorted(t, trial.onset - opts.baseline_guard - 0.5 * win * dt_rec)), 1)
    tau0 = float(np.mean(trial.torque[:i_base_end]))
    i_end = int(np.searchsorted(t, trial.onset + opts.window + 1e-12 * max(1.0, abs(trial.onset)), side="right"))
    i_end = min(i_end, t.shape[0])
    m = max(1, int(math.ceil(dt_rec / opts.model_dt - 1e-9)))
    dtm = dt_rec / m
    n_model = (i_end - 1 - i_start) * m + 1
    tm = t[i_start] + dtm * np.arange(n_model)
    qh = np.interp(tm, t[i_start:i_end], q_s[i_start:i_end])
    vh = np.interp(tm, t[i_start:i_end], v_s[i_start:i_end])
    sel = np.arange(i_on, i_end)
    sel = sel[t[sel] <= trial.onset + opts.window + 1e-9]
    return Prepared(key=trial.key, subject=trial.subject, condition=trial.condition, repetition=trial.repetition,
                    velocity=trial.velocity, initial_torque=trial.initial_torque, onset=trial.onset,
                    onset_source=trial.onset_source, qh=qh, vh=vh, dt=dtm, idx=(sel - i_start) * m, y=y_s[sel],
                    y_raw=trial.torque[sel], t_rel=t[sel] - trial.onset, tau0=tau0,
                    smooth_samples=win)


def sensed(tau: np.ndarray, dt: float, opts: FitOptions | None) -> np.ndarray:
    """The model torque as the (modelled) sensor reports it: through ``opts``' sensor low-pass, if any."""
    if opts is None or opts.sensor_bandwidth_hz <= 0:
        return tau
    return lowpass2(tau, dt, opts.sensor_bandwidth_hz, opts.sensor_damping)


def vaf(y: np.ndarray, y_model: np.ndarray) -> float:
    """Variance accounted for (%): ``100 (1 - var(y - y_model) / var(y))``."""
    y = np.asarray(y, dtype=float)
    vy = float(np.var(y))
    if vy == 0.0:
        return float("nan")
    return 100.0 * (1.0 - float(np.var(y - np.asarray(y_model, dtype=float))) / vy)


def _theta(z: np.ndarray, nominal: Mapping[str, float], names: Sequence[str]) -> dict[str, float]:
    return {n: float(nominal[n] * math.exp(v)) for n, v in zip(names, z)}


class _Problem:
    """Residuals of one subject's trials as a function of the scaled parameter vector."""

    def __init__(self, setup: WristSetup, trials: list[Prepared], nominal: Mapping[str, float],
                 opts: FitOptions | None = None):
        self.setup = setup
        self.opts = opts
        self.trials = trials
        self.nominal = dict(nominal)
        self.sizes = [p.y.shape[0] for p in trials]
        self.offsets = np.concatenate([[0], np.cumsum(self.sizes)]).astype(int)
        self.n_params = len(HAND_NAMES) + len(HUXLEY_NAMES) * len(trials)
        self.step = 1e-6  # forward-difference step in z = ln(theta / nominal)
        self.trial_columns = [list(range(3)) + list(range(3 + 4 * j, 7 + 4 * j)) for j in range(len(trials))]
        self._last: tuple[np.ndarray, np.ndarray] | None = None

    def hand(self, x: np.ndarray) -> HandParams:
        return HandParams(**_theta(x[:3], self.nominal, HAND_NAMES))

    def huxley(self, x: np.ndarray, j: int) -> dict[str, float]:
        return _theta(x[3 + 4 * j:7 + 4 * j], self.nominal, HUXLEY_NAMES)

    def model_torque(self, x: np.ndarray, j: int, hand: HandParams | None = None) -> np.ndarray:
        p = self.trials[j]
        tau, _ = simulate_reduced(self.setup, self.huxley(x, j), hand or self.hand(x), p.qh, p.dt, p.tau0, vh=p.vh)
        return sensed(tau, p.dt, self.opts)

    def residuals(self, x: np.ndarray) -> np.ndarray:
        if self._last is not None and np.array_equal(self._last[0], x):
            return self._last[1].copy()
        hand = self.hand(x)
        out = np.empty(self.offsets[-1])
        for j, p in enumerate(self.trials):
            sl = slice(self.offsets[j], self.offsets[j + 1])
            try:
                tau = self.model_torque(x, j, hand)
                r = tau[p.idx] - p.y
                out[sl] = r if np.all(np.isfinite(r)) else _BAD_RESIDUAL
            except (FloatingPointError, ValueError):
                out[sl] = _BAD_RESIDUAL
        self._last = (x.copy(), out.copy())
        return out

    def jacobian(self, x: np.ndarray, lb: np.ndarray, ub: np.ndarray) -> np.ndarray:
        """Forward differences, dense ``(N, P)``: each Huxley parameter is perturbed in every trial at
        once (the trials do not interact), each hand parameter alone -- 7 evaluations of all trials."""
        r0 = self.residuals(x)
        N, P = r0.shape[0], self.n_params
        J = np.zeros((N, P))
        groups = [[i] for i in range(3)] + [list(range(3 + i, P, 4)) for i in range(4)]
        for cols in groups:
            step = np.where(x[cols] + self.step <= ub[cols], self.step, -self.step)
            xp = x.copy()
            xp[cols] += step
            d = self.residuals(xp) - r0
            if cols[0] < 3:
                J[:, cols[0]] = d / step[0]
            else:
                for j, c in enumerate(cols):
                    sl = slice(self.offsets[j], self.offsets[j + 1])
                    J[sl, c] = d[sl] / step[j]
        self._last = (x.copy(), r0)
        return J


def sandwich_covariance(J: np.ndarray, r: np.ndarray, offsets: np.ndarray, columns: Sequence[Sequence[int]],
                        lags: int) -> np.ndarray:
    """Newey-West covariance of least-squares estimates (see the module docstring).

    ``J`` ``(N, P)`` and ``r`` ``(N,)`` at the optimum; trial ``j`` owns rows
    ``offsets[j]:offsets[j+1]`` and its residuals depend only on ``columns[j]``; residuals of
    different trials are uncorrelated. ``lags = 0`` is White's (HC1) estimator."""
    N, P = J.shape
    Jinv = np.linalg.pinv(J.T @ J, rcond=1e-15, hermitian=True)
    M = np.zeros((P, P))
    for j, cols in enumerate(columns):
        sl = slice(int(offsets[j]), int(offsets[j + 1]))
        G = J[sl][:, cols] * r[sl, None]          # score contributions of this trial
        Mj = G.T @ G
        for lag in range(1, min(int(lags), G.shape[0] - 1) + 1):
            A = G[:-lag].T @ G[lag:]
            Mj += (1.0 - lag / (lags + 1.0)) * (A + A.T)
        M[np.ix_(cols, cols)] += Mj
    M *= N / max(N - P, 1)
    return Jinv @ M @ Jinv


def _start_seed(seed: int, subject: str) -> np.random.Generator:
    return np.random.default_rng([int(seed), zlib.crc32(subject.encode("utf-8"))])


def identifiability(corrs: Sequence[np.ndarray], names: Sequence[str] = PARAM_NAMES, threshold: float = 0.9
                    ) -> dict[str, Any]:
    """Mean correlation matrix over fits and the pairs whose mean ``|correlation|`` exceeds ``threshold``."""
    if not corrs:
        return {"names": list(names), "mean_correlation": None, "trade_offs": []}
    C = np.nanmean(np.array(corrs), axis=0)
    A = np.nanmean(np.abs(np.array(corrs)), axis=0)
    pairs = []
    for i in range(len(names)):
        for j in range(i + 1, len(names)):
            if A[i, j] > threshold:
                pairs.append({"pair": [names[i], names[j]], "mean_correlation": float(C[i, j]),
                              "mean_abs_correlation": float(A[i, j])})
    pairs.sort(key=lambda p: -p["mean_abs_correlation"])
    return {"names": list(names), "mean_correlation": C.tolist(), "mean_abs_correlation": A.tolist(),
            "threshold": threshold, "trade_offs": pairs}


def fit_subject(trials: Sequence[Trial], opts: FitOptions, *, setup: WristSetup | None = None,
                progress: Any = None) -> dict[str, Any]:
    """Fit one subject's trials; returns a JSON-able result (see the module docstring)."""
    t_start = time.perf_counter()
    if not trials:
        raise ValueError("no trials to fit")
    subject = trials[0].subject
    setup = setup or load_setup(n_bins=opts.n_bins)
    nominal = opts.resolved_nominal()
    prepared = [prepare(tr, opts) for tr in trials]
    prob = _Problem(setup, prepared, nominal, opts)
    lim = math.log(opts.bound_factor)
    lb, ub = np.full(prob.n_params, -lim), np.full(prob.n_params, lim)
    rng = _start_seed(opts.seed, subject)
    starts = [np.zeros(prob.n_params)]
    for _ in range(max(0, opts.n_starts - 1)):
        starts.append(np.clip(rng.normal(0.0, opts.start_spread, prob.n_params), 0.9 * lb, 0.9 * ub))

    def jac(x: np.ndarray) -> np.ndarray:
        return prob.jacobian(x, lb, ub)

    def solve(x0: np.ndarray, nfev: int) -> Any:
        return least_squares(prob.residuals, x0, jac=jac, bounds=(lb, ub), method="trf",
                             tr_solver="lsmr" if opts.solver == "lsmr" else "exact", x_scale="jac", max_nfev=nfev,
                             xtol=opts.tol, ftol=opts.tol, gtol=opts.tol)

    # every start for a few iterations, then the best one to convergence
    best, best_k = None, 0
    start_log: list[dict[str, Any]] = []
    for k, x0 in enumerate(starts):
        res = solve(x0, opts.probe_nfev if len(starts) > 1 else opts.max_nfev)
        start_log.append({"start": k, "cost": float(res.cost), "nfev": int(res.nfev), "status": int(res.status)})
        if best is None or res.cost < best.cost:
            best, best_k = res, k
        if progress is not None:
            progress(k + 1, len(starts) + 1)
    assert best is not None
    if len(starts) > 1 and best.status == 0:
        best = solve(best.x, opts.max_nfev)
        start_log.append({"start": f"{best_k} continued", "cost": float(best.cost), "nfev": int(best.nfev),
                          "status": int(best.status)})
    x = best.x
    r = best.fun
    N, P = r.shape[0], prob.n_params
    s2 = float(r @ r) / max(N - P, 1)
    J = np.asarray(best.jac)
    lags = opts.stderr_lags if opts.stderr_lags is not None else max(p.smooth_samples for p in prepared)
    cov = sandwich_covariance(J, r, prob.offsets, prob.trial_columns, lags)
    se_z = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    hand = prob.hand(x)
    hand_se = {n: float(hand.as_dict()[n] * se_z[i]) for i, n in enumerate(HAND_NAMES)}
    out_trials = []
    corrs = []
    series = {}
    for j, p in enumerate(prepared):
        th = prob.huxley(x, j)
        own = prob.trial_columns[j][3:]                      # this trial's h, f1, g1, g3
        cols = own + prob.trial_columns[j][:3]                # then the hand's
        C = cov[np.ix_(cols, cols)]
        d = np.sqrt(np.clip(np.diag(C), 0.0, None))
        with np.errstate(invalid="ignore", divide="ignore"):
            R = C / np.outer(d, d)
        corrs.append(R)
        tau = prob.model_torque(x, j, hand)[p.idx]
        out_trials.append({
            "trial": p.key, "condition": p.condition, "repetition": p.repetition, "velocity": p.velocity,
            "initial_torque": p.initial_torque, "onset": p.onset, "onset_source": p.onset_source, "tau0": p.tau0,
            **th,
            "stderr": {n: float(th[n] * se_z[c]) for n, c in zip(HUXLEY_NAMES, own)},
            "rel_stderr": {n: float(se_z[c]) for n, c in zip(HUXLEY_NAMES, own)},
            "correlation": R.tolist(),
            "vaf": vaf(p.y, tau), "vaf_raw": vaf(p.y_raw, tau),
            "rms_residual": float(np.sqrt(np.mean((tau - p.y) ** 2))),
        })
        series[p.key] = {"t_from_onset_s": p.t_rel, "torque_smoothed_Nm": p.y, "torque_raw_Nm": p.y_raw,
                         "torque_fit_Nm": tau}
    return {
        "subject": subject,
        "hand": hand.as_dict(), "hand_stderr": hand_se,
        "trials": out_trials,
        "conditions": condition_means(out_trials),
        "identifiability": identifiability(corrs),
        "starts": start_log, "cost": float(best.cost), "n_residuals": N, "n_params": P,
        "residual_sd": math.sqrt(s2), "stderr_method": f"Newey-West sandwich, Bartlett, {lags} lags",
        "wall_seconds": time.perf_counter() - t_start,
        "series": series,
    }


def split_holdable(recs: RecordingSet, opts: FitOptions, setup: WristSetup) -> RecordingSet:
    """``recs`` without the trials whose resting torque the model cannot hold (it needs an
    activation outside (0, 1]: above the lumped flexor's maximum torque, or not a flexion); those
    are added to ``skipped`` with the reason, like the trials the reader skips, so that one such
    trial does not stop the fit of every subject."""
    keep, skipped = [], list(recs.skipped)
    for tr in recs.trials:
        try:
            activation_for(setup, prepare(tr, opts).tau0)
        except ValueError as exc:
            skipped.append({"trial": tr.key, "rows": list(tr.rows), "reason": f"resting torque: {exc}"})
            continue
        keep.append(tr)
    return replace(recs, trials=keep, skipped=skipped)


def fit_subject_task(args: tuple[list[Trial], FitOptions]) -> dict[str, Any]:
    """Executor task (module level, deterministic: the starts are seeded by subject name and seed)."""
    trials, opts = args
    return fit_subject(trials, opts)


def condition_means(trials: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Per condition: the mean over repetitions ([V] III), with the standard error of that mean
    propagated from the per-repetition standard errors, the spread over repetitions and the mean VAF."""
    out = []
    for cond in dict.fromkeys(t["condition"] for t in trials):
        rows = [t for t in trials if t["condition"] == cond]
        n = len(rows)
        entry: dict[str, Any] = {"condition": cond, "velocity": rows[0]["velocity"],
                                 "initial_torque": rows[0]["initial_torque"], "n_repetitions": n}
        for p in HUXLEY_NAMES:
            vals = np.array([r[p] for r in rows])
            entry[p] = float(vals.mean())
            entry.setdefault("stderr", {})[p] = float(math.sqrt(sum(r["stderr"][p] ** 2 for r in rows)) / n)
            entry.setdefault("sd_over_repetitions", {})[p] = float(vals.std(ddof=1)) if n > 1 else None
        entry["vaf"] = float(np.mean([r["vaf"] for r in rows]))
        entry["vaf_raw"] = float(np.mean([r["vaf_raw"] for r in rows]))
        out.append(entry)
    return out


def _mean_sd(vals: Sequence[float]) -> dict[str, Any]:
    a = np.array([v for v in vals if v is not None and math.isfinite(v)], dtype=float)
    if a.size == 0:
        return {"mean": None, "sd": None, "n": 0}
    return {"mean": float(a.mean()), "sd": float(a.std(ddof=1)) if a.size > 1 else 0.0, "n": int(a.size)}


def group_summary(subjects: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Across subjects: mean +- sd of each parameter per initial torque level and velocity, of the hand
    parameters, and of the VAF (over every subject x condition)."""
    conds = [c for s in subjects for c in s["conditions"]]
    by_level: dict[str, Any] = {}
    levels = sorted({c["initial_torque"] for c in conds if c["initial_torque"] is not None})
    vels = sorted({c["velocity"] for c in conds if c["velocity"] is not None})
    for lvl in levels:
        row = {}
        for v in vels:
            cs = [c for c in conds if c["initial_torque"] == lvl and c["velocity"] == v]
            if cs:
                row[f"{v:g}"] = {p: _mean_sd([c[p] for c in cs]) for p in (*HUXLEY_NAMES, "vaf")}
        by_level[f"{lvl:g}"] = row
    by_condition = {}
    for name in dict.fromkeys(c["condition"] for c in conds):
        cs = [c for c in conds if c["condition"] == name]
        by_condition[name] = {p: _mean_sd([c[p] for c in cs]) for p in (*HUXLEY_NAMES, "vaf")}
    return {
        "by_initial_torque_and_velocity": by_level,
        "by_condition": by_condition,
        "initial_torques_Nm": levels, "velocities_rad_per_s": vels,
        "hand": {p: _mean_sd([s["hand"][p] for s in subjects]) for p in HAND_NAMES},
        "vaf_pct": _mean_sd([c["vaf"] for c in conds]),
        "vaf_min_condition_pct": min((c["vaf"] for c in conds), default=None),
        "vaf_paper_pct": {"mean": 96.8, "sd": 1.2, "source": "[V] IV"},
    }
