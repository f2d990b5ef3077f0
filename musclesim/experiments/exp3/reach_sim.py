"""One Exp 3 reach problem (:mod:`musclesim.experiments.exp3`): :class:`ReachProblem` (plain hashable values, what a
worker needs), its built simulation (:class:`_Bound`, built once per process and problem: the
module-level cache ``_CACHE``; forked local workers inherit what the parent built),
:func:`simulate_reach` of one feedback-parameter vector and the optimiser's :func:`objective`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Iterable, Mapping

import mujoco
import numpy as np

from musclesim.sim import MuscleError, MuscleSet, Simulation, load_model, read_spec, spec_path

from . import reach
from ..base import passive_start
from ..variants import VARIANTS


#: the feedback parameters of thesis eq. 2.48 (the optimised vector x) and their units
PARAM_NAMES = ("a", "b", "c", "d")
PARAM_UNITS = ("1/m", "s/m", "-", "-")


# ---- one reach problem: everything a worker needs, as plain hashable values -------------------------
@dataclass(frozen=True)
class ReachProblem:
    """One model variant on the reach. Frozen and hashable: it is the key of the per-process cache of
    built simulations and travels to worker processes (small: no arrays)."""

    variant: str
    model: str
    hand_site: str
    shoulder_joint: str
    elbow_joint: str
    elbow_branch: int
    start: tuple[float, float]
    end: tuple[float, float]
    duration: float
    t_end: float
    control_dt: float
    u_min: float
    u_max: float
    u_initial: float
    objective: str
    failure_cost: float
    delay_steps: int                                            # feedback delay in control intervals
    groups: tuple[tuple[tuple[str, ...], float, float], ...]   # (muscles, l_ce_opt, l_ce0)
    n_bins: int


def delay_steps(delay: float, control_dt: float) -> int:
    """``controller.delay`` (s) as a whole number of control intervals (``ValueError`` otherwise)."""
    k = int(round(delay / control_dt))
    if k < 0 or abs(k * control_dt - delay) > 1e-9 * max(control_dt, delay) + 1e-12:
        raise ValueError(f"controller.delay = {delay} s is not a whole number of control intervals "
                         f"(controller.control_dt = {control_dt} s)")
    return k


def problem_for(cfg: Mapping[str, Any], variant: str, end: Iterable[float] | None = None) -> ReachProblem:
    """The :class:`ReachProblem` of ``variant`` under a validated exp3 config, reaching from
    ``reach.start`` to ``end`` ([x, y] m; default: the first reach of :func:`reach_targets`)."""
    arm, rc, ctl, opt = cfg["arm"], cfg["reach"], cfg["controller"], cfg["optimiser"]
    if len(rc["start"]) != 2:
        raise ValueError(f"reach.start = {rc['start']!r}: expected [x, y] in m")
    end = tuple(float(v) for v in (reach_targets(cfg)[0]["end_m"] if end is None else end))
    if len(end) != 2:
        raise ValueError(f"reach end = {end!r}: expected [x, y] in m")
    if ctl["u_min"] > ctl["u_max"]:
        raise ValueError(f"controller.u_min = {ctl['u_min']} exceeds controller.u_max = {ctl['u_max']}")
    if not ctl["u_min"] <= ctl["u_initial"] <= ctl["u_max"]:
        raise ValueError(f"controller.u_initial = {ctl['u_initial']} is outside [u_min, u_max]")
    groups = tuple((tuple(g["muscles"]), float(g["l_ce_opt"]), float(g["l_ce0"])) for g in cfg["muscle_group"])
    return ReachProblem(variant=variant, model=arm["model"], hand_site=arm["hand_site"],
                        shoulder_joint=arm["shoulder_joint"], elbow_joint=arm["elbow_joint"],
                        elbow_branch=int(arm["elbow_branch"]) or 1,
                        start=(float(rc["start"][0]), float(rc["start"][1])),
                        end=end, duration=float(rc["duration"]),
                        t_end=float(rc["t_end"]), control_dt=float(ctl["control_dt"]), u_min=float(ctl["u_min"]),
                        u_max=float(ctl["u_max"]), u_initial=float(ctl["u_initial"]), objective=opt["objective"],
                        failure_cost=float(opt["failure_cost"]), groups=groups,
                        delay_steps=delay_steps(float(ctl.get("delay", 0.0)), float(ctl["control_dt"])),
                        n_bins=int(cfg["simulation"]["n_bins"]))


def reach_targets(cfg: Mapping[str, Any]) -> list[dict[str, Any]]:
    """The reaches of an exp3 config: one per (direction, distance) of ``reach.directions_deg`` x
    ``reach.distances`` (direction-major), from ``reach.start``; direction 0 = +x, 90 = +y (away from
    the shoulder at the start pose). Each: ``id``, ``direction_deg``, ``distance_m``, ``start_m``,
    ``end_m``."""
    rc = cfg["reach"]
    x0, y0 = (float(v) for v in rc["start"][:2])
    out = []
    for direction in rc["directions_deg"]:
        for dist in rc["distances"]:
            th = math.radians(float(direction))
            end = [x0 + float(dist) * math.cos(th), y0 + float(dist) * math.sin(th)]
            out.append({"id": f"{float(direction):g}deg_{1e3 * float(dist):.0f}mm", "direction_deg": float(direction),
                        "distance_m": float(dist), "start_m": [x0, y0], "end_m": end})
    ids = [r["id"] for r in out]
    if len(set(ids)) != len(ids):
        raise ValueError(f"reach.directions_deg / reach.distances repeat a reach ({', '.join(ids)})")
    return out


class _Bound:
    """A built simulation of one :class:`ReachProblem` in this process, with its start checkpoint and
    the reference movement sampled at the control instants."""

    def __init__(self, p: ReachProblem):


        model, path = load_model(p.model)
        spec = read_spec(spec_path(path))
        var = VARIANTS[p.variant]
        names = spec.muscle_names
        over: dict[str, dict[str, Any]] = {}
        for muscles, l_opt, l_ce0 in p.groups:
            for mname in muscles:
                if mname not in names:
                    raise ValueError(f"muscle_group names muscle {mname!r}; muscles of {path.name}: "
                                     f"{', '.join(names)}")
                over[mname] = {"l_ce_opt": l_opt}
        missing = [n for n in names if n not in over]
        if missing:
            raise ValueError(f"muscle_group does not cover muscle(s) {', '.join(missing)} of {path.name}")
        for ms in spec.muscles:
            l_ce0 = next(g[2] for g in p.groups if ms.name in g[0])
            # the tendon (compliant: slack length; Hill_simple: rigid length) that puts the passive CE
            # at l_ce0 in the start pose, for every model alike
            _, tendon = passive_start(l_ce0, l_mtc=ms.l_rest, what=f"muscle {ms.name} (l_rest - l_ce0)")
            over[ms.name]["l_se_slack" if var.kind != "hill_simple" else "l_t"] = tendon
            over[ms.name].update(var.options)
            if var.kind == "huxley":
                over[ms.name]["n_bins"] = p.n_bins
        self.muscle_overrides = over
        jid = {}
        for role, jn in (("shoulder", p.shoulder_joint), ("elbow", p.elbow_joint)):
            j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, jn)
            if j < 0:
                raise ValueError(f"arm.{role}_joint = {jn!r}: no such joint in {path.name}")
            jid[role] = j
        self.arm = reach.PlanarArm.from_model(model, hand_site=p.hand_site)
        ms_set = MuscleSet(model, spec, kind=var.kind, overrides=over)
        self.names = ms_set.names
        qadr = [int(model.jnt_qposadr[jid["shoulder"]]), int(model.jnt_qposadr[jid["elbow"]])]
        R = np.zeros((len(ms_set), 2))
        for i, b in enumerate(ms_set.muscles):
            for jn, c in b.moment_arms.items():
                if jn not in (p.shoulder_joint, p.elbow_joint):
                    raise ValueError(f"muscle {b.name} crosses joint {jn!r}, which is not part of the arm")
                R[i, 0 if jn == p.shoulder_joint else 1] = c
        self.moment_arms = R
        # l_mtc = offset + ten_length and ten_length = R q for fixed tendons: l_mtc = offset + R q
        self.l_offset = ms_set.offsets.copy()
        dt = float(model.opt.timestep)
        self.substeps = int(round(p.control_dt / dt))
        if self.substeps < 1 or abs(self.substeps * dt - p.control_dt) > 1e-9 * p.control_dt + 1e-12:
            raise ValueError(f"controller.control_dt = {p.control_dt} s is not a whole number of MuJoCo steps "
                             f"({dt} s in {path.name})")
        self.n_ctrl = int(round(p.t_end / p.control_dt))
        if abs(self.n_ctrl * p.control_dt - p.t_end) > 1e-9:
            raise ValueError(f"reach.t_end = {p.t_end} s is not a whole number of control intervals "
                             f"({p.control_dt} s)")
        if p.delay_steps >= self.n_ctrl:
            raise ValueError(f"controller.delay = {p.delay_steps * p.control_dt:g} s is not shorter than the reach "
                             f"(reach.t_end = {p.t_end} s)")
        self.t = np.arange(self.n_ctrl + 1) * p.control_dt
        try:
            self.ref = reach.reference(self.t, self.arm, np.array(p.start), np.array(p.end), p.duration,
                                       moment_arms=R, l_offset=self.l_offset, elbow=p.elbow_branch)
        except ValueError as exc:
            raise ValueError(f"reach {list(p.start)} -> {[round(v, 4) for v in p.end]} m: {exc}") from None
        data = mujoco.MjData(model)
        data.qpos[qadr[0]] = self.ref.q[0, 0]
        data.qpos[qadr[1]] = self.ref.q[0, 1]
        self.sim = Simulation(ms_set, data=data, activation=p.u_initial)
        self.start_state = self.sim.get_state()
        self.site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, p.hand_site)
        if self.site < 0:
            raise ValueError(f"arm.hand_site = {p.hand_site!r}: no such site in {path.name}")
        self.tid = ms_set.tendon_ids.copy()
        self.qadr = qadr
        self.dt = dt


_CACHE: dict[ReachProblem, _Bound] = {}


def built(p: ReachProblem) -> _Bound:
    """The compiled reach model of problem ``p``, built once per process and cached."""
    b = _CACHE.get(p)
    if b is None:
        b = _CACHE[p] = _Bound(p)
    return b


def simulate_reach(p: ReachProblem, x: Iterable[float], *, record: bool = False) -> dict[str, Any]:
    """Run the reach of ``p`` with feedback parameters ``x`` = (a, b, c, d) from the start checkpoint.

    The controller acts at ``t_i = i·control_dt``: it reads l_MTC, v_MTC of every muscle and computes
    ``u_{i+1}`` (eq. 2.48 from ``u_i``), which is held over ``[t_i, t_i+1)`` (u_0 is ``u_initial``).
    With a feedback delay of k = ``p.delay_steps`` control intervals the length and velocity errors
    are those of ``t_{i-k}`` (the afferent signal and its reference, both delayed; before t = 0 the arm
    rests at the start pose, so the errors are those of t_0), ``u_i`` is the current one; k = 0 is the
    thesis's undelayed law, computed exactly as before. Returns ``cost_radial`` (eq. 2.49), ``cost_euclidean`` (m² s), ``endpoint_error``
    (``|p − p_end|`` at t_end, m), ``failed`` (a muscle became non-finite: costs are ``failure_cost``) and,
    with ``record``, the columns of the run sampled at the control instants."""


    b = built(p)
    sim, m, d = b.sim, b.sim.model, b.sim.data
    params = np.asarray(list(x), dtype=float)
    if params.shape != (4,) or not np.all(np.isfinite(params)):
        raise ValueError(f"feedback parameters must be 4 finite numbers (a, b, c, d), got {x!r}")
    sim.set_state(b.start_state)
    n = b.n_ctrl
    nm = len(b.names)
    hand = np.empty((n + 1, 2))
    hand[0] = d.site_xpos[b.site, :2]
    u = np.full(nm, p.u_initial)
    if record:
        cols_u = np.empty((n + 1, nm))
        cols_a = np.empty((n + 1, nm))
        cols_l = np.empty((n + 1, nm))
        cols_f = np.empty((n + 1, nm))
        q = np.empty((n + 1, 2))
    l_ref, v_ref = b.ref.l_mtc, b.ref.v_mtc
    k = p.delay_steps
    if k:
        sensed_l = np.empty((n + 1, nm))
        sensed_v = np.empty((n + 1, nm))
    failed = ""
    try:
        for i in range(n):
            l = b.l_offset + d.ten_length[b.tid]
            v = d.ten_velocity[b.tid]
            if record:
                cols_l[i] = l
                cols_a[i] = sim.output("activation")
                cols_f[i] = sim.output("force")
                q[i] = d.qpos[b.qadr]
            if k:
                sensed_l[i] = l
                sensed_v[i] = v
                j = max(i - k, 0)
                u = reach.feedback(params, sensed_l[j], sensed_v[j], l_ref[j], v_ref[j], u, lo=p.u_min, hi=p.u_max)
            else:
                u = reach.feedback(params, l, v, l_ref[i], v_ref[i], u, lo=p.u_min, hi=p.u_max)
            if record:
                cols_u[i] = u
            sim.set_excitation(u)
            mujoco.mj_step(m, d, nstep=b.substeps)
            mujoco.mj_forward(m, d)   # completes the muscle advance over the last step with u (see docs/coupling.md)
            hand[i + 1] = d.site_xpos[b.site, :2]
        sim.check()
    except MuscleError as exc:
        failed = str(exc)
    if record:
        l = b.l_offset + d.ten_length[b.tid]
        cols_l[n] = l
        cols_a[n] = sim.output("activation")
        cols_f[n] = sim.output("force")
        cols_u[n] = u
        q[n] = d.qpos[b.qadr]
    out: dict[str, Any] = {"failed": bool(failed), "error": failed}
    if failed:
        out.update(cost_radial=p.failure_cost, cost_euclidean=p.failure_cost, endpoint_error=float("nan"))
    else:
        origin = b.arm.origin
        out.update(cost_radial=reach.radial_cost(b.t, hand, b.ref.hand, origin),
                   cost_euclidean=reach.euclidean_cost(b.t, hand, b.ref.hand),
                   endpoint_error=float(np.linalg.norm(hand[-1] - np.asarray(p.end))))
    if record:
        o = np.asarray(b.arm.origin)
        series = {"t_s": b.t, "hand_x_m": hand[:, 0], "hand_y_m": hand[:, 1],
                  "ref_x_m": b.ref.hand[:, 0], "ref_y_m": b.ref.hand[:, 1],
                  "hand_r_m": np.linalg.norm(hand - o, axis=1), "ref_r_m": np.linalg.norm(b.ref.hand - o, axis=1),
                  "q_shoulder_rad": q[:, 0], "q_elbow_rad": q[:, 1],
                  "ref_q_shoulder_rad": b.ref.q[:, 0], "ref_q_elbow_rad": b.ref.q[:, 1]}
        for j, name in enumerate(b.names):
            series[f"u_{name}"] = cols_u[:, j]
            series[f"act_{name}"] = cols_a[:, j]
            series[f"l_mtc_{name}_m"] = cols_l[:, j]
            series[f"l_opt_{name}_m"] = l_ref[:, j]
            series[f"force_{name}_N"] = cols_f[:, j]
        out["series"] = series
    return out


def objective(x: np.ndarray, p: ReachProblem) -> float:
    """What the optimiser minimises: ``log10`` of the cost of ``x`` (module level: it is pickled to the
    worker processes). Differential evolution only compares costs, so the logarithm leaves the search
    unchanged; it makes scipy's convergence test ``std(E) <= tol·|mean(E)|`` a test of the *relative*
    spread of the population's costs, which span decades."""
    r = simulate_reach(p, x)
    c = float(r["cost_radial"] if p.objective == "radial" else r["cost_euclidean"])
    return math.log10(max(c, 1e-300))


def still_cost(p: ReachProblem) -> dict[str, float]:
    """Costs of an arm that stays at the start: the scale against which an optimum is judged."""
    b = built(p)
    still = np.repeat(np.asarray(p.start, float)[None, :], b.t.size, axis=0)
    return {"cost_radial": reach.radial_cost(b.t, still, b.ref.hand, b.arm.origin),
            "cost_euclidean": reach.euclidean_cost(b.t, still, b.ref.hand)}
