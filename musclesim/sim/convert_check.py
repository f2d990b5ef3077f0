"""The mapping check of :mod:`.convert` (docs/models.md, "MuJoCo's muscle -> musclesim"): a
converted Hill muscle with a (near-)rigid tendon against MuJoCo's own muscle, as functions of the
actuator length, at full activation and zero velocity.

* ``force_error``: abs(F(l*) / F0 - 1) at l*, the actuator length where MuJoCo's active force peaks
  (L = 1), F the converted muscle's isometric MTC force;
* ``peak_shift``: abs(argmax F_CE - l*) / L0, the distance of the converted CE force's peak from l*
  (on a grid of 1e-4 L0 within 0.05 L0 of l*);
* ``curve_error``: max abs(F(l) - F_MuJoCo(l)) / F0 over ``lengthrange`` (active + passive force).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from musclesim.muscles import create

from .convert import MuJoCoMuscle, isometric, map_muscle

__all__ = ["MappingCheck", "check_mapping", "TENDONS", "CURVE_BOUND", "band_limited_excitation", "ExcitedRun",
           "run_excited"]

#: the stated bound on ``curve_error`` (in F0) for MyoSuite's muscles: the largest measured is 0.51 F0
#: (myofullbody's EO1_r), where MuJoCo's force-length curve is far from any symmetric Gaussian
#: (docs/models.md, "The mapping check")
CURVE_BOUND = 0.55

#: the near-rigid tendons of the check: musclesim's rigid tendon, and a compliant one at 1e-4 strain at F_max
TENDONS: dict[str, dict[str, Any]] = {"rigid": {"tendon": "rigid"},
                                      "stiff": {"tendon": "compliant", "se_strain": 1e-4}}


@dataclasses.dataclass(frozen=True)
class MappingCheck:
    """The result of :func:`check_mapping` for one muscle (errors relative to F0 and L0)."""

    name: str
    tendon: str
    shift: float             # L0: the conversion moved this muscle's curve (MuscleMapping.shift); 0 for most
    force_error: float
    peak_shift: float
    curve_error: float
    lengths: np.ndarray      # m, over lengthrange
    force: np.ndarray        # N, the converted muscle
    force_mujoco: np.ndarray  # N, MuJoCo's


def check_mapping(mm: MuJoCoMuscle, tendon: str = "rigid", n: int = 101) -> MappingCheck:
    """Compare MuJoCo muscle ``mm`` with its ``hill_expanded`` conversion with tendon ``tendon``
    (a key of :data:`TENDONS`) on ``n`` lengths over its lengthrange (module doc)."""
    mp = map_muscle(mm, "hill_expanded")
    muscle = create("hill_expanded", **{**mp.values, **TENDONS[tendon]})
    f0, L0, l_star = mm.force, mm.L0, mm.optimal_actuator_length
    (f_star,), _ = isometric(muscle, [l_star], length_offset=mp.length_offset)
    grid = l_star + L0 * np.arange(-0.05, 0.05 + 1e-12, 1e-4)
    _, fce = isometric(muscle, grid, length_offset=mp.length_offset)
    lengths = np.linspace(mm.lengthrange[0], mm.lengthrange[1], n)
    force, _ = isometric(muscle, lengths, length_offset=mp.length_offset)
    ref = np.array([mm.active(x) + mm.passive(x) for x in lengths])
    return MappingCheck(mm.name, tendon, mp.shift, abs(f_star / f0 - 1.0), abs(grid[int(np.argmax(fce))] - l_star) / L0,
                        float(np.max(np.abs(force - ref)) / f0), lengths, force, ref)


def band_limited_excitation(n_muscles: int, n_steps: int, dt: float, *, seed: int = 0, f_low: float = 0.2,
                            f_high: float = 5.0, components: int = 8) -> np.ndarray:
    """Random band-limited excitations in [0, 1], shape (n_steps, n_muscles): per muscle, the sum of
    ``components`` sines of random phase with frequencies drawn uniformly in [f_low, f_high] Hz,
    scaled to fill [0, 1] over the run."""
    rng = np.random.default_rng(seed)
    t = np.arange(n_steps)[:, None] * dt
    u = np.zeros((n_steps, n_muscles))
    for _ in range(components):
        f = rng.uniform(f_low, f_high, n_muscles)
        u += np.sin(2.0 * np.pi * f * t + rng.uniform(0.0, 2.0 * np.pi, n_muscles))
    lo, hi = u.min(axis=0), u.max(axis=0)
    return (u - lo) / np.where(hi > lo, hi - lo, 1.0)


@dataclasses.dataclass(frozen=True)
class ExcitedRun:
    """The result of :func:`run_excited`: ``steps`` taken, ``finite`` (after every step: every qpos,
    qvel and act finite, every muscle's outputs -- force, CE length and velocity, activation,
    stiffness, ... -- finite), the smallest and largest muscle force in F_max (``force_min``,
    ``force_max``), the muscle with the largest, ``stopped``: the muscles that stopped on an error
    (the plugin then holds their force; ``plugin.check`` raises for them), with the time (s), and
    ``slack``: the muscles whose MTC was at some step no longer than the tendon's slack length (force
    0 then, :mod:`.plugin_step`), with the time (s) they spent slack."""

    steps: int
    finite: bool
    force_min: float
    force_max: float
    worst: str
    stopped: dict[str, float]
    peak: dict[str, float]   # each muscle's largest force, in its F_max
    slack: dict[str, float]  # seconds each muscle that went slack spent slack


def run_excited(model, seconds: float = 2.0, *, seed: int = 0) -> ExcitedRun:
    """Step ``model`` (a compiled model with musclesim plugin muscles) for ``seconds`` at its own
    timestep with :func:`band_limited_excitation` on every plugin muscle."""
    import mujoco

    from .plugin import muscles
    from .plugin_step import QUANTITIES

    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    views = muscles(model, data)
    acts = np.array([v.actuator for v in views.values()])
    names = list(views)
    f_max = np.array([v.params.f_max for v in views.values()])
    base = data.plugin_state.ctypes.data
    outputs = np.concatenate([(v.view.ctypes.data - base) // 8 + np.arange(v.view.size) for v in views.values()])

    def slots(name: str) -> np.ndarray:  # each muscle's plugin_state index of quantity ``name``
        return np.array([(v.view.ctypes.data - base) // 8 + QUANTITIES[name] for v in views.values()])

    err, slack_at = slots("error"), slots("slack")
    slack_steps = np.zeros(len(acts), dtype=np.int64)
    n = int(round(seconds / model.opt.timestep))
    u = band_limited_excitation(len(acts), n, model.opt.timestep, seed=seed)
    lo, hi, worst, finite, stopped = np.inf, -np.inf, "", True, {}
    peak = np.zeros(len(acts))
    for k in range(n):
        data.ctrl[acts] = u[k]
        mujoco.mj_step(model, data)
        ratio = -data.actuator_force[acts] / f_max
        if not (np.isfinite(data.qpos).all() and np.isfinite(data.qvel).all() and np.isfinite(data.act).all()
                and np.isfinite(data.plugin_state[outputs]).all()):
            finite = False
            break
        if data.plugin_state[err].any():
            for i in np.flatnonzero(data.plugin_state[err]):
                stopped.setdefault(names[i], float(data.time))
        slack_steps += data.plugin_state[slack_at] != 0.0
        lo = min(lo, float(ratio.min()))
        peak = np.maximum(peak, ratio)
        if ratio.max() > hi:
            hi, worst = float(ratio.max()), names[int(np.argmax(ratio))]
    slack = {names[i]: float(slack_steps[i] * model.opt.timestep) for i in np.flatnonzero(slack_steps)}
    return ExcitedRun(k + 1, finite, lo, hi, worst, stopped, dict(zip(names, peak.tolist())), slack)
