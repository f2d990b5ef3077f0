"""Rollouts: step a :class:`~musclesim.sim.binding.Simulation` for a duration with an excitation
schedule, optional events (a velocity kick, say) and a compiled recorder.

The schedule and the recorder live in the compiled dispatcher: between events the whole run is
``mujoco.mj_step(model, data, nstep=k)`` with no Python per step. Row ``k`` of the excitation
schedule drives the muscles over step ``k`` (from t_k to t_k+1); recorded sample ``k`` is the state
at t_k = t_0 + k dt (``n_steps + 1`` samples). An event at time t_e is applied at the step boundary
nearest to t_e, after sample k_e has been recorded (so the sample shows the state just before it).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import mujoco
import numpy as np

from musclesim.muscles import N_OUT, OUTPUT_NAMES
from musclesim.muscles.guard import first_absurd

from . import excitation as excitation_rule
from .binding import Simulation
from .plugin_sim import PluginSimulation
from .errors import MuscleError

__all__ = ["Event", "Recording", "rollout"]


@dataclass(frozen=True)
class Event:
    """Something done to the simulation at ``time`` (s): add ``dqvel`` ({joint name: rad/s or m/s}),
    set ``qpos`` ({joint name: value}), or set ``ctrl`` ({actuator name: value}, non-muscle actuators);
    ``srs_onset``: mark the stretch onset of the ``hill_srs`` muscles (:meth:`Simulation.srs_onset`),
    before the rest."""

    time: float
    dqvel: Mapping[str, float] = field(default_factory=dict)
    qpos: Mapping[str, float] = field(default_factory=dict)
    ctrl: Mapping[str, float] = field(default_factory=dict)
    srs_onset: bool = False


@dataclass
class Recording:
    """Arrays of one rollout; ``n = n_steps + 1`` samples, ``M`` muscles.

    ``t`` (n,) s; ``qpos`` (n, nq); ``qvel`` (n, nv); ``sites`` {site name: (n, 3) m};
    ``l_mtc``, ``v_mtc`` (n, M) m, m/s; ``force`` (MTC force), ``f_ce``, ``f_pe``, ``f_se`` (n, M) N;
    ``l_ce`` (n, M) m; ``v_ce`` (n, M) m/s; ``activation`` (n, M); ``stiffness`` (n, M) N/m;
    ``excitation`` (n_steps, M): the schedule that was applied.
    """

    t: np.ndarray
    qpos: np.ndarray
    qvel: np.ndarray
    sites: dict[str, np.ndarray]
    l_mtc: np.ndarray
    v_mtc: np.ndarray
    force: np.ndarray
    f_ce: np.ndarray
    f_pe: np.ndarray
    f_se: np.ndarray
    l_ce: np.ndarray
    v_ce: np.ndarray
    activation: np.ndarray
    stiffness: np.ndarray
    excitation: np.ndarray
    muscle_names: tuple[str, ...]
    joint_names: tuple[str, ...]
    joint_qposadr: tuple[int, ...]
    joint_dofadr: tuple[int, ...]

    def joint(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """(angle, velocity) series of a hinge or slide joint by name."""
        i = self.joint_names.index(name)
        return self.qpos[:, self.joint_qposadr[i]], self.qvel[:, self.joint_dofadr[i]]

    def muscle(self, name: str) -> dict[str, np.ndarray]:
        """Every recorded column of muscle ``name``: ``{"l_mtc": ..., "v_mtc": ..., "force": ...}`` (arrays over the samples)."""
        i = self.muscle_names.index(name)
        keys = ("l_mtc", "v_mtc") + OUTPUT_NAMES
        return {k: getattr(self, k)[:, i] for k in keys}


#: the most steps of one rollout (its recording is allocated before the first step)
MAX_STEPS = 5_000_000


def _schedule(excitation: Any, t: np.ndarray, nm: int, default: np.ndarray) -> np.ndarray:
    n = t.size
    if excitation is None:
        return np.tile(default, (n, 1))
    if callable(excitation):
        try:
            u = np.asarray(excitation(t), dtype=float)
            if u.shape not in ((n, nm), (n,)):
                raise ValueError
        except Exception:
            u = np.array([np.broadcast_to(np.asarray(excitation(float(tk)), dtype=float), (nm,)) for tk in t])
        if u.ndim == 1:
            u = np.tile(u[:, None], (1, nm))
    else:
        u = np.asarray(excitation, dtype=float)
        if u.ndim <= 1:
            if u.ndim == 1 and u.size not in (1, nm):
                raise ValueError(f"excitation has {u.size} values; expected one per muscle ({nm}), one for all, "
                                 f"an ({n}, {nm}) schedule or a callable of time")
            u = np.tile(np.broadcast_to(u, (nm,)), (n, 1))
    if u.shape != (n, nm):
        raise ValueError(f"excitation schedule has shape {u.shape}; expected ({n}, {nm}) = (n_steps, n_muscles), "
                         f"a constant per muscle, or a callable of time")
    return excitation_rule.schedule(u)  # NaN/inf refused, values outside [0, 1] clipped (sim/excitation.py)


def rollout(sim: Simulation | PluginSimulation, duration: float, *, excitation: Any = None,
            controls: Mapping[str, Any] | None = None, events: Sequence[Event] = (),
            record: bool = True) -> Recording | None:
    """Run ``sim`` for ``duration`` seconds from its current state.

    Args:
        excitation: ``(n_steps, M)`` array, a per-muscle constant, or a callable of time returning
            ``(M,)`` (or vectorised ``(n_steps, M)``); default: hold the current excitation.
        controls: ``{actuator name: schedule}`` for non-muscle actuators (e.g. ``"perturbator"``),
            each an ``(n_steps,)`` array, a constant or a callable of time; row k is ctrl over step k.
        events: :class:`Event` list.
        record: return a :class:`Recording` (else None).

    Raises :class:`~musclesim.sim.errors.MuscleError` if a muscle fails; the recording stops there.
    A :class:`~musclesim.sim.plugin_sim.PluginSimulation` (muscles as engine plugins, any model) is
    run by a loop of ``mj_step`` + ``mj_forward`` with the same schedule, events and recording.
    """
    m, d = sim.model, sim.data
    dt = float(m.opt.timestep)
    if not isinstance(duration, (int, float, np.integer, np.floating)) or not np.isfinite(duration) or duration <= 0:
        raise ValueError(f"duration = {duration!r} s: must be a finite number > 0")
    if duration / dt > MAX_STEPS:  # the recording is allocated up front: (steps x columns) floats
        raise ValueError(f"duration = {duration!r} s is {duration / dt:.3g} steps of {dt:g} s, more than the "
                         f"{MAX_STEPS} of one rollout; roll out in pieces (state carries over)")
    n_steps = int(round(duration / dt))
    if n_steps < 1:
        raise ValueError(f"duration {duration!r} s is shorter than one time step ({dt:g} s)")
    sim.sync()
    t0 = float(d.time)
    tk = t0 + dt * np.arange(n_steps)
    nm = sim.n_muscles
    u = _schedule(excitation, tk, nm, sim.excitation)
    aux_ids, aux_cols = [], []
    for name, sched in (controls or {}).items():
        aid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
        if aid < 0:
            raise KeyError(f"controls: no actuator {name!r} in the model")
        if aid in sim.muscles.actuator_ids:
            raise ValueError(f"controls: actuator {name!r} is driven by a muscle; use excitation")
        col = sched(tk) if callable(sched) else sched
        col = np.broadcast_to(np.asarray(col, dtype=float), (n_steps,))
        aux_ids.append(aid)
        aux_cols.append(col)
    table = np.ascontiguousarray(np.column_stack([u] + aux_cols)) if aux_cols else u
    auxaid = np.array(aux_ids or [0], dtype=np.int64)
    site_names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_SITE, int(s)) for s in sim.muscles.site_ids]
    width = 1 + m.nq + m.nv + 3 * len(site_names) + nm * (2 + N_OUT)
    rec = np.full((n_steps + 1, width), np.nan) if record else np.zeros((1, width))

    # events -> step indices
    ev_at: dict[int, list[Event]] = {}
    for ev in events:
        k = int(round((ev.time - t0) / dt))
        if not 0 <= k <= n_steps:
            raise ValueError(f"event at t = {ev.time} s is outside the rollout [{t0}, {t0 + n_steps * dt}] s")
        ev_at.setdefault(k, []).append(ev)

    if isinstance(sim, PluginSimulation):
        _plugin_loop(sim, u, table[:, nm:], aux_ids, rec, record, ev_at, n_steps)
        return _unpack(rec, m, site_names, sim, u) if record else None
    slot = sim._native
    keep = (table, auxaid, rec)  # alive while the registry points at them
    slot.set_schedule(table, auxaid, len(aux_ids))
    slot.set_recording(rec, n_steps + 1 if record else 0)
    try:
        mujoco.mj_forward(m, d)  # sample 0, and the scheduled controls of step 0
        k = 0
        for k_ev in sorted(set(ev_at) | {n_steps}):
            if k_ev > k:
                mujoco.mj_step(m, d, nstep=k_ev - k)
                k = k_ev
            mujoco.mj_forward(m, d)  # completes the muscle advance (and sample) of step k
            sim.check()
            for ev in ev_at.get(k_ev, []):
                _apply(sim, ev)
    finally:
        sim._u[:] = u[-1]
        slot.clear()
        del keep
    if not record:
        return None
    out = _unpack(rec, m, site_names, sim, u)
    _check_recording(sim, out)
    return out


def _check_recording(sim: Simulation, rec: Recording) -> None:
    """The guard (:mod:`musclesim.muscles.guard`) on every recorded step, not only the last: a
    force beyond the limit or a non-finite value anywhere is a :class:`MuscleError` with its time."""
    outs = np.stack([getattr(rec, name) for name in OUTPUT_NAMES], axis=-1)
    absurd = first_absurd(outs, sim._fmax)
    bad_t = np.flatnonzero(~np.isfinite(rec.t) | ~np.isfinite(rec.qpos).all(axis=1))
    if absurd is None and not bad_t.size:
        return
    if absurd is None or (bad_t.size and bad_t[0] < absurd[0]):
        k = int(bad_t[0])
        raise MuscleError(f"{sim!r}: the state is not finite at step {k} of the rollout (t = "
                          f"{rec.t[max(k - 1, 0)]:.6g} s before it); reduce the time step or the kicks",
                          time=float(rec.t[max(k - 1, 0)]), step=k)
    k, i, _, why = absurd
    name = sim.names[i]
    raise MuscleError(f"muscle {name!r}: {why} at t = {rec.t[k]:.6g} s (step {k} of the rollout): a numerical "
                      f"blow-up; reduce the time step or check the inputs", muscle=name, time=float(rec.t[k]), step=k)


def _plugin_loop(sim: PluginSimulation, u: np.ndarray, aux: np.ndarray, aux_ids: list[int], rec: np.ndarray,
                 record: bool, ev_at: dict[int, list[Event]], n_steps: int) -> None:
    """The rollout of a plugin-muscle simulation: per step, the controls of row k, ``mj_step`` and
    ``mj_forward`` (which completes the muscles' step), then sample k + 1 (same columns as the
    compiled recorder's)."""
    m, d = sim.model, sim.data
    ids = sim.muscles.actuator_ids
    sites = sim.muscles.site_ids
    out_i, lv_i = sim.muscles.out_index, sim.muscles.lv_index
    nm = ids.size

    def sample(k: int) -> None:
        if not record:
            return
        row = rec[k]
        row[0] = d.time
        j = 1
        row[j:j + m.nq] = d.qpos
        j += m.nq
        row[j:j + m.nv] = d.qvel
        j += m.nv
        row[j:j + 3 * sites.size] = d.site_xpos[sites].ravel()
        j += 3 * sites.size
        ps = d.plugin_state
        row[j:j + nm] = ps[lv_i[:, 0]]
        row[j + nm:j + 2 * nm] = ps[lv_i[:, 1]]
        row[j + 2 * nm:] = ps[out_i].ravel()

    mujoco.mj_forward(m, d)
    sim.check()
    sample(0)
    for ev in ev_at.get(0, []):
        _apply(sim, ev)
    try:
        for k in range(n_steps):
            d.ctrl[ids] = u[k]
            if aux_ids:
                d.ctrl[aux_ids] = aux[k]
            mujoco.mj_step(m, d)
            mujoco.mj_forward(m, d)
            if sim.failed:
                sim.check()
            sample(k + 1)
            for ev in ev_at.get(k + 1, []):
                _apply(sim, ev)
    finally:
        d.ctrl[ids] = u[-1]


def _apply(sim: Simulation, ev: Event) -> None:
    m, d = sim.model, sim.data
    if ev.srs_onset:
        sim.srs_onset()
    for name, dv in ev.dqvel.items():
        j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
        if j < 0:
            raise KeyError(f"event at t = {ev.time}: no joint {name!r}")
        d.qvel[m.jnt_dofadr[j]] += dv
    for name, q in ev.qpos.items():
        j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
        if j < 0:
            raise KeyError(f"event at t = {ev.time}: no joint {name!r}")
        d.qpos[m.jnt_qposadr[j]] = q
    for name, c in ev.ctrl.items():
        a = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
        if a < 0 or a in sim.muscles.actuator_ids:
            raise KeyError(f"event at t = {ev.time}: {name!r} is not a non-muscle actuator")
        d.ctrl[a] = c


def _unpack(rec: np.ndarray, m, site_names, sim: Simulation | PluginSimulation, u: np.ndarray) -> Recording:
    nm = sim.n_muscles
    k = 0

    def take(n):
        nonlocal k
        out = rec[:, k:k + n]
        k += n
        return out

    t = take(1)[:, 0].copy()
    qpos = take(m.nq).copy()
    qvel = take(m.nv).copy()
    sites = {name: take(3).copy() for name in site_names}
    l = take(nm).copy()
    v = take(nm).copy()
    outs = take(nm * N_OUT).reshape(-1, nm, N_OUT)
    cols = {name: outs[:, :, i].copy() for i, name in enumerate(OUTPUT_NAMES)}
    joints = tuple(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(m.njnt))
    return Recording(t=t, qpos=qpos, qvel=qvel, sites=sites, l_mtc=l, v_mtc=v, excitation=u,
                     muscle_names=sim.names, joint_names=joints,
                     joint_qposadr=tuple(int(a) for a in m.jnt_qposadr),
                     joint_dofadr=tuple(int(a) for a in m.jnt_dofadr), **cols)
