"""Linear stability of Experiment 2's upright equilibrium, independent of the 10 s horizon.

The 10 s criterion of :mod:`.stability` cannot see a divergence that is slower than its horizon
(an e-folding time of 23 s moves a 5 mm/s kick by well under the 1 mm band). This module decides
stability from the eigenvalues of the linearised full system instead -- MuJoCo's ``qpos``/``qvel``
and every muscle state -- about the upright equilibrium at excitation ``u``.

**Method: the impulse response of the full state, identified by ERA.** The muscle states are
large and structured (a Huxley muscle carries its bin fractions together with running integrals of
them, index ranges and caches, :mod:`musclesim.muscles.layout`), so perturbing them component by
component would break the invariants the kernel keeps, and a full finite-difference Jacobian or an
Arnoldi iteration would need a consistent perturbation of each. We perturb only the mechanics and
let the muscles follow: from the equilibrium (:func:`equilibrium`: the start pose at rest, every
muscle at its isometric equilibrium at activation ``u``, excitation ``u`` held) one hinge's angular
velocity gets a kick of ``+-eps``, both runs are simulated for ``horizon`` seconds with the full
nonlinear model, and their half-difference divided by ``eps`` is the impulse response of the
linearised full system (central differences: the second-order terms cancel) sampled every
``sample`` seconds at the limb hinges' ``qpos`` and ``qvel``. The Eigensystem Realisation Algorithm
(:func:`era`: Ho-Kalman, the SVD of the Hankel matrix of that response) gives the eigenvalues of the
one-sample map ``mu``, and ``lambda = ln(mu) / sample`` those of the linearised ODE. Every mode the
arm's motion excites and shows is found, muscle modes included (a mode no joint motion reaches
cannot make the arm fall). A mode that grows is found from a horizon much shorter than its
e-folding time, because ERA fits exponentials rather than waiting for them to leave a band.

Cost: two runs of ``horizon`` seconds per hinge kicked (default: the protocol's kick joint) per
excitation. :func:`linear_threshold` finds the least stable excitation by regula falsi on the
growth rate of the slowest mode, which changes sign smoothly there (a few evaluations).

The verdict is **stable** when every identified ``lambda`` has a real part below ``-growth_tol``
(1/s; default 1e-3: an e-folding time longer than 1000 s counts as marginal, not stable).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Mapping, Sequence

import numpy as np

__all__ = ["LinearSpec", "era", "impulse_response", "identify", "modes", "PlainMujoco", "LinearSearch", "equilibrium",
           "evaluate", "linear_threshold",
           "describe"]


@dataclass(frozen=True)
class LinearSpec:
    """``horizon`` (s): length of each kicked run; ``sample`` (s): interval of the response samples;
    ``kick`` (rad/s): the angular-velocity kick ``eps``; ``max_order``: most modes ERA keeps;
    ``rel_sv``: singular values below ``rel_sv`` times the largest are noise; ``growth_tol`` (1/s):
    a real part above ``-growth_tol`` is not stable."""

    horizon: float = 3.0
    sample: float = 0.02
    kick: float = 1e-5
    max_order: int = 12
    rel_sv: float = 1e-7
    growth_tol: float = 1e-3

    def __post_init__(self) -> None:
        if not 0 < self.sample < self.horizon / 8:
            raise ValueError(f"linear.sample = {self.sample} s must be in (0, horizon / 8 = {self.horizon / 8:g}] s")
        if not self.kick > 0:
            raise ValueError(f"linear.kick = {self.kick} rad/s must be > 0")
        if not 2 <= self.max_order <= 64:
            raise ValueError(f"linear.max_order = {self.max_order} must be in [2, 64]")


# ---- ERA -----------------------------------------------------------------------------------------
#: a further gap in the Hankel singular values must be at least this ratio to raise the order
GAP_MIN = 10.0


def era(h: np.ndarray, dt: float, *, max_order: int = 12, rel_sv: float = 1e-7, min_share: float = 1e-6,
        min_order: int = 2) -> dict[str, Any]:
    """Eigenvalues of the system whose impulse response is ``h`` (``(K, n_out, n_in)``, sampled every
    ``dt`` s: ``h[k] = C A^k B``). Returns ``lambda`` (continuous eigenvalues, 1/s, complex, sorted
    by decreasing real part), ``mu`` (those of the one-sample map ``A``), ``order`` (at the largest
    gap of the singular values, at most ``max_order``) and the
    normalised singular values ``sv`` of the Hankel matrix. A mode whose largest contribution to
    the (channel-normalised) response over the samples is below ``min_share`` of the response's
    largest value is noise and dropped (``dropped`` counts them)."""
    h = np.asarray(h, dtype=float)
    if h.ndim == 2:
        h = h[:, :, None]
    K, ny, nu = h.shape
    # each output channel on its own scale (angles and angular velocities differ by the frequency)
    scale = np.sqrt(np.mean(h ** 2, axis=(0, 2)))
    scale[scale == 0] = 1.0
    h = h / scale[None, :, None]
    rows = (K - 1) // 2
    cols = K - 1 - rows
    H0 = np.zeros((rows * ny, cols * nu))
    H1 = np.zeros_like(H0)
    for i in range(rows):
        for j in range(cols):
            H0[i * ny:(i + 1) * ny, j * nu:(j + 1) * nu] = h[i + j]
            H1[i * ny:(i + 1) * ny, j * nu:(j + 1) * nu] = h[i + j + 1]
    U, s, Vt = np.linalg.svd(H0, full_matrices=False)
    if s[0] == 0:
        raise ValueError("era: the impulse response is zero")
    sv = s / s[0]
    # the order: the largest drop between consecutive singular values (on a log scale) among the
    # first max_order + 1 above rel_sv -- the signal/noise gap. A Huxley response carries a
    # discretisation noise of ~0.1-1 % (the bins' granularity); a fixed threshold below it would fit
    # that noise with spurious, growing modes
    # that noise with spurious, growing modes. At least min_order (the mechanical states: qpos and
    # qvel of every hinge observed) where the response has that many singular values above 1e-13;
    # more only where a further gap of at least GAP_MIN follows.
    lo = max(1, int(min(min_order, max_order, np.sum(sv > 1e-13))))
    r = lo
    n_sig = int(min(max_order, np.sum(sv > rel_sv)))  # orders whose last singular value is above rel_sv
    if n_sig > lo:
        cand = np.maximum(sv[:n_sig + 1], 1e-300)
        ratios = cand[:-1] / cand[1:] if cand.size > n_sig else np.append(cand[:-1] / cand[1:], np.inf)
        i = lo - 1 + int(np.argmax(ratios[lo - 1:n_sig]))
        if i + 1 > lo and ratios[i] >= GAP_MIN:
            r = i + 1
    Si = np.diag(1.0 / np.sqrt(s[:r]))
    A = Si @ U[:, :r].T @ H1 @ Vt[:r].T @ Si
    Sq = np.diag(np.sqrt(s[:r]))
    B = (Sq @ Vt[:r])[:, :nu]
    C = (U[:, :r] @ Sq)[:ny]
    mu, V = np.linalg.eig(A)
    W = np.linalg.solve(V, np.eye(r))
    # each mode's largest contribution to the response over the samples fitted: a mode fitted to
    # rounding noise (however fast it grows) contributes at the noise level, and is dropped
    peak = np.maximum(1.0, np.abs(mu) ** (K - 1))
    contrib = np.array([np.linalg.norm(np.outer(C @ V[:, i], W[i] @ B)) * peak[i] for i in range(r)])
    keep = contrib >= min_share * np.max(np.abs(h))
    if not keep.any():
        keep = contrib == contrib.max()
    mu = mu[keep]
    lam = np.log(mu.astype(complex)) / dt
    order = np.argsort(-lam.real)
    return {"lambda": lam[order], "mu": mu[order], "order": int(keep.sum()), "dropped": int((~keep).sum()),
            "sv": sv[:max(r + 4, 8)].tolist()}


def modes(lam: Sequence[complex], growth_tol: float) -> dict[str, Any]:
    """The slowest (least damped) mode of ``lam`` and the verdict (JSON-able): ``stable``,
    ``growth_rate_per_s`` (its real part), ``efold_s`` (1 / real part where it grows, else None),
    ``decay_time_s`` (-1 / real part where it decays), ``period_s`` (2 pi / abs(imag), None if real),
    ``eigenvalues`` (the four least damped: ``[re, im]``)."""
    lam = sorted(lam, key=lambda z: -z.real)
    top = lam[0]
    g = float(top.real)
    per = 2.0 * math.pi / abs(top.imag) if abs(top.imag) > 1e-9 else None
    return {"stable": g < -growth_tol, "growth_rate_per_s": g,
            "efold_s": 1.0 / g if g > 0 else None, "decay_time_s": -1.0 / g if g < 0 else None,
            "period_s": per, "eigenvalues": [[float(z.real), float(z.imag)] for z in lam[:4]]}


# ---- the impulse response of a simulation ---------------------------------------------------------
#: a run whose response (rad, rad/s per rad/s of kick) exceeds this many times the kick stops there:
#: beyond it the kicked runs leave the linear range (their cubic terms show up as modes at three times
#: the growth rate) and the ratio of the largest to the smallest samples exceeds what ERA resolves
GROWTH_CUT = 100.0
#: ... but not before this many samples
MIN_SAMPLES = 24
def impulse_response(sim: Any, dofs: Sequence[int], kick_dofs: Sequence[int], spec: LinearSpec) -> np.ndarray:
    """``(K, 2 len(dofs), len(kick_dofs))``: qpos and qvel of ``dofs`` (MuJoCo dof addresses of hinges)
    after a kick of ``spec.kick`` on each of ``kick_dofs``, per unit kick, central differences.

    ``sim`` has ``model``, ``data``, ``get_state()``, ``set_state(state)`` and ``step(n)``
    (a :class:`musclesim.sim.Simulation`, or :class:`PlainMujoco`); its current state is the
    equilibrium and is restored at the end."""
    m, d = sim.model, sim.data
    dt = float(m.opt.timestep)
    every = max(1, int(round(spec.sample / dt)))
    n = int(round(spec.horizon / (every * dt)))
    base = sim.get_state()
    qadr = [int(m.jnt_qposadr[int(np.nonzero(m.jnt_dofadr == k)[0][0])]) for k in dofs]
    q0 = np.array([d.qpos[a] for a in qadr])
    out = np.zeros((n + 1, 2 * len(dofs), len(kick_dofs)))
    stop = n + 1  # samples kept: fewer where the response grows GROWTH_CUT-fold first
    try:
        for c, kd in enumerate(kick_dofs):
            runs = []
            for sign in (1.0, -1.0):
                sim.set_state(base)
                d.qvel[kd] += sign * spec.kick
                y = np.zeros((stop, 2 * len(dofs)))
                for k in range(stop):
                    if k:
                        sim.step(every)
                    y[k, :len(dofs)] = [d.qpos[a] for a in qadr]
                    y[k, :len(dofs)] -= q0
                    y[k, len(dofs):] = [d.qvel[j] for j in dofs]
                    if sign > 0 and k >= MIN_SAMPLES and np.max(np.abs(y[k])) > GROWTH_CUT * spec.kick:
                        stop = k + 1
                        y = y[:stop]
                        break
                runs.append(y)
            out[:stop, :, c] = (runs[0][:stop] - runs[1][:stop]) / (2.0 * spec.kick)
    finally:
        sim.set_state(base)
    return out[:stop]


def identify(sim: Any, dofs: Sequence[int], kick_dofs: Sequence[int], spec: LinearSpec) -> dict[str, Any]:
    """:func:`impulse_response` then :func:`era` and :func:`modes` (JSON-able)."""
    dt = float(sim.model.opt.timestep)
    every = max(1, int(round(spec.sample / dt)))
    h = impulse_response(sim, dofs, kick_dofs, spec)
    if not np.all(np.isfinite(h)):
        return {"stable": False, "growth_rate_per_s": None, "efold_s": None, "decay_time_s": None,
                "period_s": None, "eigenvalues": [], "order": 0, "note": "non-finite response"}
    e = era(h, every * dt, max_order=spec.max_order, rel_sv=spec.rel_sv, min_order=2 * len(dofs))
    return {**modes(e["lambda"], spec.growth_tol), "order": e["order"], "sv": e["sv"]}


class PlainMujoco:
    """A MuJoCo model and data with the ``get_state``/``set_state``/``step`` of a Simulation (no
    muscles): what :func:`impulse_response` needs, for models whose forces are MuJoCo's own."""

    def __init__(self, model: Any, data: Any):
        import mujoco

        self.model, self.data = model, data
        self._spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        mujoco.mj_forward(model, data)

    def get_state(self) -> np.ndarray:
        """MuJoCo's full physics state."""
        import mujoco

        s = np.empty(mujoco.mj_stateSize(self.model, self._spec))
        mujoco.mj_getState(self.model, self.data, s, self._spec)
        return s

    def set_state(self, s: np.ndarray) -> None:
        """Restore :meth:`get_state`, then ``mj_forward``."""
        import mujoco

        mujoco.mj_setState(self.model, self.data, s, self._spec)
        mujoco.mj_forward(self.model, self.data)

    def step(self, n: int) -> None:
        """``mj_step`` ``n`` times."""
        import mujoco

        mujoco.mj_step(self.model, self.data, nstep=int(n))


# ---- Experiment 2 ---------------------------------------------------------------------------------
def equilibrium(args: Mapping[str, Any]) -> Any:
    """The Simulation of :func:`musclesim.experiments.exp2.task_args` ``args`` at its upright equilibrium: start pose at
    rest, every muscle at its isometric equilibrium at activation ``args['excitation']``, which is
    also the excitation held."""
    from musclesim.sim import Simulation

    e = float(args["excitation"])
    sim = Simulation.load(args["model"], kind=args["kind"], overrides=args["overrides"], activation=e)
    sim.set_excitation(e)
    sim.sync()
    return sim


def evaluate(args: Mapping[str, Any]) -> dict[str, Any]:
    """Linear verdict of one (model, region, excitation) (module-level task for the executor):
    ``args`` are :func:`musclesim.experiments.exp2.task_args` plus ``linear`` (the :class:`LinearSpec` fields) and
    ``kick_joints`` (hinges kicked). JSON-able :func:`modes` plus ``order``, ``excitation``,
    ``simulated_s``, ``wall_s``."""
    import time

    import mujoco

    t0 = time.perf_counter()
    spec = LinearSpec(**args["linear"])
    sim = equilibrium(args)
    try:
        m = sim.model
        jid = lambda n: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)  # noqa: E731
        dofs = sorted({int(m.jnt_dofadr[jid(j)]) for j in args["limb_joints"]})
        kicks = [int(m.jnt_dofadr[jid(j)]) for j in args["kick_joints"]]
        res = identify(sim, dofs, kicks, spec)
    finally:
        sim.close()
    res.update(excitation=float(args["excitation"]), simulated_s=2.0 * len(args["kick_joints"]) * spec.horizon,
               wall_s=time.perf_counter() - t0)
    return res


class LinearSearch:
    """Least excitation in ``[lo, 1]`` at which the linearised system is stable, to ``tolerance``:
    a state machine like :class:`.stability.ThresholdSearch` (``pending`` / ``tell(e, result)``).

    Starts at ``start`` (the simulation's threshold); if that is linearly stable the search stops
    there (the published threshold is then the simulation's). Else it evaluates ``guess`` (the
    static bound plus half a tolerance, when above ``start``) or 1, and narrows the bracket by
    regula falsi (Illinois) on the slowest mode's growth rate until it is ``tolerance`` wide."""

    def __init__(self, start: float, tolerance: float, guess: float | None = None, upper: float = 1.0):
        self.tol, self.upper = float(tolerance), float(upper)
        self.known: dict[float, dict[str, Any]] = {}
        self._want = [round(float(start), 9)]
        self.start = self._want[0]
        self.guess = None if guess is None or guess <= start or guess > upper else round(float(guess), 9)
        self.lo: float | None = None
        self.hi: float | None = None
        self._side = 0
        self._w = {1: 1.0, -1: 1.0}
        self.done = False

    def pending(self) -> list[float]:
        """Excitations whose linear verdicts the search needs next."""
        return [] if self.done else [e for e in self._want if e not in self.known]

    def tell(self, e: float, res: Mapping[str, Any]) -> None:
        """The :func:`evaluate` result at ``e``."""
        self.known[round(float(e), 9)] = dict(res)
        while not self.done and not self.pending():
            self._advance()

    def _g(self, e: float) -> float:
        g = self.known[e]["growth_rate_per_s"]
        return math.inf if g is None else float(g)

    def _advance(self) -> None:
        e = self._want[0]
        side = 1 if self.known[e]["stable"] else -1
        if side == 1:
            self.hi = e
        else:
            self.lo = e
        # Illinois: each time the same end moves again, the other end's weight halves
        if side == self._side:
            self._w[-side] *= 0.5
        else:
            self._w = {1: 1.0, -1: 1.0}
        self._side = side
        if e == self.start and self.hi == e:  # the simulation's threshold is linearly stable
            self.done = True
            return
        if self.hi is None:
            if e >= self.upper:  # unstable up to 1: none
                self.done = True
                return
            self._want = [self.guess if e == self.start and self.guess is not None else self.upper]
            return
        if self.hi - self.lo <= self.tol:
            self.done = True
            return
        # regula falsi on the growth rate, Illinois-weighted
        glo, ghi = self._g(self.lo), self._g(self.hi)
        if not (math.isfinite(glo) and math.isfinite(ghi)) or glo == ghi:
            x = 0.5 * (self.lo + self.hi)
        else:
            glo, ghi = glo * self._w[-1], ghi * self._w[1]
            x = (self.lo * ghi - self.hi * glo) / (ghi - glo)
        # inside the bracket, at least a quarter tolerance from its ends
        pad = 0.25 * self.tol
        self._want = [round(min(max(x, self.lo + pad), self.hi - pad), 9)]

    def result(self) -> dict[str, Any]:
        """``linear_threshold`` (least linearly stable excitation found; None: none <= 1),
        ``bracket`` and ``evaluated`` (each excitation's verdict, growth rate and period)."""
        return {"linear_threshold": self.hi, "bracket": None if self.hi is None else [self.lo, self.hi],
                "evaluated": [[e, {k: r.get(k) for k in ("stable", "growth_rate_per_s", "efold_s", "decay_time_s",
                                                         "period_s", "eigenvalues", "order")}]
                              for e, r in sorted(self.known.items())]}


def linear_threshold(oracle: Callable[[float], Mapping[str, Any]], start: float, tolerance: float,
                     guess: float | None = None) -> dict[str, Any]:
    """Serial :class:`LinearSearch` with ``oracle(e) -> evaluate-like dict`` (tests, stand-ins)."""
    s = LinearSearch(start, tolerance, guess)
    while not s.done:
        for e in s.pending():
            s.tell(e, oracle(e))
    return s.result()


def describe(row: Mapping[str, Any]) -> str:
    """One phrase for a linear verdict: "stable, decay time 3.1 s, period 2.2 s" or "unstable,
    e-folding 23 s" (``row``: a :func:`modes` dict)."""
    if row.get("growth_rate_per_s") is None:
        return "not identified"
    per = f", period {row['period_s']:.3g} s" if row.get("period_s") else ", non-oscillatory"
    if row["stable"]:
        return f"stable, decay time {row['decay_time_s']:.3g} s{per}"
    if row.get("efold_s") is not None:
        return f"unstable, e-folding {row['efold_s']:.3g} s{per}"
    return f"marginal, decay time {row['decay_time_s']:.3g} s{per} (above -growth_tol)"
