"""The simulations of ``myoelbow_compare``: MyoSuite's myoElbow with MuJoCo's own muscles and with
each musclesim kind (converted by :func:`musclesim.sim.convert.convert_with_report`), driven the same way.

* **pattern**: the elbow free (gravity, MyoSuite's 2 ms step), every muscle at rest at
  ``start_angle_rad``, then the excitation pattern of the TOML: a baseline for all muscles, a flexor
  pulse, an extensor pulse. Recorded: elbow angle, every muscle's force and activation.
* **stretch**: the elbow prescribed (``qpos``, ``qvel`` set before each ``mj_forward``, MuJoCo's
  integration of the joint overridden): held at ``angle_rad`` with the flexors excited, then
  extended by ``amplitude_rad`` at constant speed over ``ramp_s`` and held (``hill_srs``: its stretch
  onset marked at the ramp's start, De Groote's formulation, :func:`musclesim.sim.plugin.srs_onset`). Recorded: each flexor's
  force and MTC (actuator) length. Each kind runs with each tendon of ``stretch.tendons``
  (``converted``: the compliant tendon of the mapping; ``rigid``: rigid, as MuJoCo's muscle).

The model's own timestep is kept for the pattern; the stretch runs at ``stretch.timestep_s`` (the
ramp lasts a few ms) for every model, MuJoCo's included.
"""

from __future__ import annotations

import functools
import time
from typing import Any, Mapping

import numpy as np

from musclesim.io import UserError

from ..protocol import Outcome, RunOptions
from ..variants import VARIANTS
from .config import MODEL, MUJOCO, TENDONS, of

__all__ = ["run", "preflight", "source_spec", "build", "pattern_excitation", "run_pattern", "run_stretch",
           "stretch_angle"]

NEEDS = "myoelbow_compare needs MyoSuite's models (the myo_sim package): pip install --no-deps myo-sim==0.2.4"


def source_spec():
    """myoElbow's ``MjSpec`` (MuJoCo's muscles); a :class:`UserError` with the install line without myo-sim."""
    try:
        import myo_sim
    except ImportError:
        raise UserError(NEEDS) from None
    return myo_sim.load_spec(MODEL)


def preflight(cfg: Mapping[str, Any], variants: list[str]) -> None:
    """myo-sim is installed and every muscle the TOML names is one of myoElbow's actuators."""
    m = source_spec().compile()
    names = [m.actuator(i).name for i in range(m.nu)]
    for group in ("flexors", "extensors"):
        bad = [n for n in cfg["muscles"][group] if n not in names]
        if bad:
            raise UserError(f"{cfg['file']}: key 'muscles.{group}' = {bad[0]!r}: not a muscle of {MODEL}; its "
                            f"muscles: {', '.join(names)}")
    p = cfg["pattern"]
    for which in ("flexor", "extensor"):
        if p[f"{which}_off_s"] < p[f"{which}_on_s"]:
            raise UserError(f"{cfg['file']}: key 'pattern.{which}_off_s' = {p[f'{which}_off_s']!r}: must be >= "
                            f"pattern.{which}_on_s = {p[f'{which}_on_s']!r}")


def _overrides(cfg: Mapping[str, Any], variant: str, tendon: str) -> dict[str, Any]:
    o = dict(VARIANTS[variant].options)
    if VARIANTS[variant].kind == "huxley":
        o["n_bins"] = cfg["simulation"]["n_bins"]
    o.update(TENDONS[tendon] or {})
    return o


def build(cfg: Mapping[str, Any], model: str, *, tendon: str = "converted", timestep: float | None = None):
    """``(MjModel, mappings)`` of ``model`` (``"mujoco"`` or a variant) on myoElbow, at ``timestep`` (s;
    default MyoSuite's); ``mappings``: the converted muscles' :class:`~musclesim.sim.convert.MuscleMapping`
    (empty for MuJoCo's). Each conversion is compiled once per process (a copy is returned)."""
    import copy

    key = (model, tendon) if model != MUJOCO else (MUJOCO, None)
    o = _overrides(cfg, model, tendon) if model != MUJOCO else {}
    m, maps = _compiled(*key, tuple(sorted(o.items())))
    m = copy.copy(m)
    if timestep is not None:
        m.opt.timestep = timestep  # a run-time option: the plugins read it when an MjData is made
    return m, maps


@functools.lru_cache(maxsize=32)
def _compiled(model: str, tendon: str | None, overrides: tuple[tuple[str, Any], ...]):
    from musclesim.sim.convert import convert_with_report

    spec = source_spec()
    if model == MUJOCO:
        return spec.compile(), []
    out, maps = convert_with_report(spec, VARIANTS[model].kind, {"*": dict(overrides)})
    return out.compile(), maps


def _actuators(m, names) -> np.ndarray:
    import mujoco

    return np.array([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, n) for n in names], dtype=np.intp)


def pattern_excitation(cfg: Mapping[str, Any], t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(u_flexor, u_extensor)`` at times ``t`` (s): the baseline with each group's pulse [on, off)."""
    p = cfg["pattern"]
    uf = np.where((t >= p["flexor_on_s"]) & (t < p["flexor_off_s"]), p["flexor_level"], p["baseline"])
    ue = np.where((t >= p["extensor_on_s"]) & (t < p["extensor_off_s"]), p["extensor_level"], p["baseline"])
    return uf, ue


class _Reader:
    """Forces (N) and activations of every muscle of a model, MuJoCo's or plugin muscles."""

    def __init__(self, m):
        from musclesim.muscles import OUTPUT_NAMES
        from musclesim.sim.plugin_sim import PluginMuscles

        self.plugin = bool(np.any(m.actuator_plugin >= 0))
        if self.plugin:
            pm = PluginMuscles(m)
            self.act_idx = pm.out_index[:, OUTPUT_NAMES.index("activation")]
        else:
            self.act_idx = m.actuator_actadr.copy()

    def activation(self, d) -> np.ndarray:
        return d.plugin_state[self.act_idx] if self.plugin else d.act[self.act_idx]


def run_pattern(cfg: Mapping[str, Any], model: str) -> dict[str, np.ndarray]:
    """The pattern run of ``model``: columns ``t_s``, ``angle_rad``, ``u_flexor``, ``u_extensor``, and per
    muscle ``force_<name>_N``, ``activation_<name>``."""
    import mujoco

    m, _ = build(cfg, model)
    d = mujoco.MjData(m)
    names = [m.actuator(i).name for i in range(m.nu)]
    flex, ext = _actuators(m, cfg["muscles"]["flexors"]), _actuators(m, cfg["muscles"]["extensors"])
    d.qpos[0] = cfg["pattern"]["start_angle_rad"]
    mujoco.mj_forward(m, d)  # the plugin muscles start isometric here, at rest
    n = int(round(cfg["pattern"]["duration_s"] / m.opt.timestep))
    t = (np.arange(n + 1)) * m.opt.timestep
    uf, ue = pattern_excitation(cfg, t)
    reader = _Reader(m)
    q, f, a = np.empty(n + 1), np.empty((n + 1, m.nu)), np.empty((n + 1, m.nu))
    for k in range(n + 1):
        if k:
            mujoco.mj_step(m, d)
            mujoco.mj_forward(m, d)  # completes the plugin muscles' step (docs/coupling.md)
        q[k], f[k], a[k] = d.qpos[0], -d.actuator_force, reader.activation(d)
        d.ctrl[:] = 0.0
        d.ctrl[flex], d.ctrl[ext] = uf[k], ue[k]
    cols = {"t_s": t, "angle_rad": q, "u_flexor": uf, "u_extensor": ue}
    cols.update({f"force_{nm}_N": f[:, i] for i, nm in enumerate(names)})
    cols.update({f"activation_{nm}": a[:, i] for i, nm in enumerate(names)})
    return cols


def stretch_angle(cfg: Mapping[str, Any], t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Prescribed ``(angle, angular velocity)`` (rad, rad/s) of the stretch at times ``t``."""
    s = cfg["stretch"]
    speed = s["amplitude_rad"] / s["ramp_s"]
    x = np.clip((t - s["settle_s"]) * speed, 0.0, s["amplitude_rad"])
    moving = (t > s["settle_s"] + 1e-12) & (t < s["settle_s"] + s["ramp_s"] - 1e-12)
    return s["angle_rad"] - x, np.where(moving, -speed, 0.0)


def run_stretch(cfg: Mapping[str, Any], model: str, tendon: str = "converted") -> dict[str, np.ndarray]:
    """The stretch run of ``model``: columns ``t_s``, ``angle_rad`` and per flexor ``force_<name>_N``,
    ``length_<name>_mm`` (actuator length, the MTC length less the plugin's constant offset)."""
    import mujoco

    from musclesim.sim import plugin

    s = cfg["stretch"]
    m, _ = build(cfg, model, tendon=tendon, timestep=s["timestep_s"])
    d = mujoco.MjData(m)
    flex = _actuators(m, cfg["muscles"]["flexors"])
    n = int(round((s["settle_s"] + s["ramp_s"] + s["hold_s"]) / m.opt.timestep))
    t = np.arange(n + 1) * m.opt.timestep
    q, w = stretch_angle(cfg, t)
    d.qpos[0] = q[0]
    mujoco.mj_forward(m, d)
    f, L = np.empty((n + 1, flex.size)), np.empty((n + 1, flex.size))
    onset = int(np.flatnonzero(t <= s["settle_s"] + 1e-12)[-1])
    for k in range(n + 1):
        if k:
            if k == onset + 1 and np.any(m.actuator_plugin >= 0):
                plugin.srs_onset(m, d)  # hill_srs (De Groote): the stretch starts now; other kinds: nothing
            mujoco.mj_step(m, d)
            d.qpos[0], d.qvel[0] = q[k], w[k]  # prescribed: MuJoCo's integration of the joint overridden
            mujoco.mj_forward(m, d)
        f[k], L[k] = -d.actuator_force[flex], d.actuator_length[flex]
        d.ctrl[:] = 0.0
        d.ctrl[flex] = s["excitation"]
    cols = {"t_s": t, "angle_rad": q}
    for i, nm in enumerate(cfg["muscles"]["flexors"]):
        cols[f"force_{nm}_N"], cols[f"length_{nm}_mm"] = f[:, i], 1e3 * L[:, i]
    return cols


def run(cfg: Mapping[str, Any], variants: list[str], opts: RunOptions) -> Outcome:
    """Every pattern and stretch run: MuJoCo's muscles first, then each variant (and tendon)."""
    from musclesim.progress import bar
    from musclesim.sim.errors import MuscleError

    preflight(cfg, variants)
    t0 = time.perf_counter()
    jobs = [("pattern", MUJOCO, None)] + [("pattern", v, None) for v in variants]
    jobs += [("stretch", MUJOCO, None)] + [("stretch", v, tn) for v in variants for tn in of(cfg).stretch.tendons]
    runs, series, walls = [], {}, {}
    with bar(total=len(jobs), desc=opts.scenario, unit="run", enabled=opts.progress) as pbar:
        for part, model, tendon in jobs:
            rid = f"{part}_{model}" + (f"_{tendon}" if tendon else "")
            w0 = time.perf_counter()
            try:
                cols = run_pattern(cfg, model) if part == "pattern" else run_stretch(cfg, model, tendon)
            except MuscleError as exc:
                raise UserError(f"{cfg['file']}: run {rid}: {exc}") from None
            walls[rid] = time.perf_counter() - w0
            series[rid] = cols
            runs.append({"id": rid, "file": f"series/{rid}.csv", "part": part, "model": model,
                         "tendon": tendon or ("rigid (MuJoCo)" if model == MUJOCO else "converted")})
            pbar.update(1)
    muscles: dict[str, Any] = {}
    for v in variants:
        _, maps = build(cfg, v)
        muscles[v] = {mp.muscle.name: {k: (float(val) if isinstance(val, (int, float)) and not isinstance(val, bool)
                                           else val)
                                       for k, val in {**mp.values, "length_offset": mp.length_offset}.items()}
                      for mp in maps}
    return Outcome(runs=runs, series=series, muscles=muscles,
                   context={"variants": list(variants), "wall_seconds": time.perf_counter() - t0,
                            "run_wall_seconds": walls})
