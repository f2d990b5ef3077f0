"""The sub-step accuracy on MyoSuite's own muscles: every converted muscle replayed on its own trajectory.

    python bench/bench_substeps_models.py [--models myoelbow,myoarm,myolegs] [--kinds hill_expanded,huxley]
                                          [--seconds 2] [--no-save]

``bench/bench_substeps.py`` measures each kind's largest accurate muscle step on one muscle (the
default parameters) and one protocol. This checks that step on the muscles it is used for: each
model (``myo_sim``) is converted (``musclesim.convert``) to the kind and run for ``--seconds`` at its
own 2 ms step under random band-limited excitation (seed 0; the kind's ``auto`` sub-steps), its
actuator lengths, velocities and excitations recorded at every step. Every muscle is then replayed
on that recording, with the same plugin configuration, on a slide joint whose position is
prescribed (actuator length = joint position): once with ``auto`` sub-steps and once with 320 (6.25
us: the converged solution; 80 sub-steps were not enough where a wrapping tendon's length jumps by
millimetres within one step, myoArm's RI2), and, for Hill_expanded, with backward
Euler at its 8 sub-steps as well. The table gives, per model and kind, the largest force
difference from the converged replay over all muscles and times, in units of each muscle's F_max,
and the muscle where it is largest, and the largest after the first 50 ms (the reset starts every muscle
at zero activation, and the first excitation is a step: the largest errors are there). Results: ``bench/results/bench_substeps_models.json``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import mujoco
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _record import markdown_table, save  # noqa: E402

import musclesim  # noqa: E402,F401 -- registers the plugins
from musclesim.sim import plugin  # noqa: E402
from musclesim.sim.convert import convert  # noqa: E402
from musclesim.sim.convert_check import band_limited_excitation  # noqa: E402

REFERENCE_SUBSTEPS = 320
#: steps (2 ms) of the transient after the reset (activation 0, then the first excitation) left out of the
#: last column
SETTLE = 25


def record(name: str, kind: str, seconds: float):
    """The converted model, its spec, and the recorded actuator length, velocity and ctrl."""
    import myo_sim

    spec = convert(myo_sim.load_spec(name), kind=kind)
    m = spec.compile()
    d = mujoco.MjData(m)
    n = int(round(seconds / m.opt.timestep))
    u = band_limited_excitation(m.nu, n, m.opt.timestep, seed=0)
    L, V, U = np.empty((n + 1, m.nu)), np.empty((n + 1, m.nu)), u
    mujoco.mj_forward(m, d)
    L[0], V[0] = d.actuator_length, d.actuator_velocity
    for k in range(n):
        d.ctrl[:] = u[k]
        mujoco.mj_step(m, d)
        L[k + 1], V[k + 1] = d.actuator_length, d.actuator_velocity
    plugin.check(m, d)
    return spec, m, L, V, U


def _muscle_configs(spec: mujoco.MjSpec, m: mujoco.MjModel) -> dict[int, dict[str, str]]:
    """Each plugin muscle's own ``<config>`` (actuator id -> key -> value), in actuator order: a shared
    instance's values are one for all of its actuators or one per actuator."""
    acts = [a for a in range(m.nu) if m.actuator_plugin[a] >= 0]
    out: dict[int, dict[str, str]] = {}
    for a in acts:
        members = [b for b in acts if m.actuator_plugin[b] == m.actuator_plugin[a]]
        out[a] = {}
        for key, text in spec.plugins[int(m.actuator_plugin[a])].config.items():
            parts = str(text).split()
            out[a][key] = parts[members.index(a)] if len(parts) == len(members) else parts[0]
    return out


def _replay_xml(spec: mujoco.MjSpec, m: mujoco.MjModel, kind: str, substeps, integrator: str | None) -> tuple[str, list]:
    """A model with one prescribed slide joint per plugin muscle of ``m``, each driven by a plugin
    actuator with that muscle's configuration (the converted spec's shared instances, split)."""
    cfg_of = _muscle_configs(spec, m)
    acts = list(cfg_of)
    bodies, actuators = [], []
    for j, a in enumerate(acts):
        cfg = dict(cfg_of[a])
        cfg["substeps"] = str(substeps)
        if integrator is not None:
            cfg["integrator"] = integrator
        bodies.append(f'<body name="b{j}"><joint name="x{j}" type="slide" axis="1 0 0"/>'
                      f'<geom size=".01" mass="1" contype="0" conaffinity="0"/></body>')
        conf = "".join(f'<config key="{k}" value="{v}"/>' for k, v in cfg.items())
        actuators.append(f'<plugin name="m{j}" plugin="musclesim.{kind}" joint="x{j}">{conf}</plugin>')
    xml = (f'<mujoco><option timestep="{m.opt.timestep!r}" gravity="0 0 0"/>'
           f'<extension><plugin plugin="musclesim.{kind}"/></extension><worldbody>{"".join(bodies)}</worldbody>'
           f'<actuator>{"".join(actuators)}</actuator></mujoco>')
    return xml, acts


def replay(spec, m, kind, L, V, U, substeps, integrator=None) -> tuple[np.ndarray, np.ndarray]:
    """Forces (N) of every plugin muscle replayed on the recording, and the sub-steps of each step."""
    xml, acts = _replay_xml(spec, m, kind, substeps, integrator)
    r = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(r)
    views = [plugin.MuscleView(r, d, f"m{j}") for j in range(len(acts))]
    out = np.empty((L.shape[0], len(acts)))
    sub = np.zeros((L.shape[0], len(acts)))
    for k in range(L.shape[0]):
        d.qpos[:], d.qvel[:] = L[k, acts], V[k, acts]
        d.ctrl[:] = U[k - 1, acts] if k else 0.0
        mujoco.mj_step(r, d)  # its first evaluation completes the muscle's step to time k
        out[k] = [v.force for v in views]
        sub[k] = [v.substeps for v in views]
    plugin.check(r, d)
    return out, sub[1:]


def _f_max(spec, m, acts) -> np.ndarray:
    cfg = _muscle_configs(spec, m)
    return np.asarray([float(cfg[a]["f_max"]) for a in acts])


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--models", default="myoelbow,myoarm,myolegs")
    ap.add_argument("--kinds", default="hill_expanded,huxley")
    ap.add_argument("--seconds", type=float, default=2.0)
    ap.add_argument("--no-save", action="store_true")
    a = ap.parse_args(argv)
    t0 = time.perf_counter()
    res: dict = {"seconds": a.seconds, "reference_substeps": REFERENCE_SUBSTEPS, "cases": {}}
    rows = []
    for name in a.models.split(","):
        for kind in a.kinds.split(","):
            spec, m, L, V, U = record(name, kind, a.seconds)
            acts = [x for x in range(m.nu) if m.actuator_plugin[x] >= 0]
            fmax = _f_max(spec, m, acts)
            ref, _ = replay(spec, m, kind, L, V, U, REFERENCE_SUBSTEPS)
            variants = [("auto", None)] + ([(8, "backward_euler")] if kind in plugin.INTEGRATORS else [])
            for sub, integ in variants:
                f, nsub = replay(spec, m, kind, L, V, U, sub, integ)
                n, n_max = float(nsub.mean()), int(nsub.max())
                err = np.max(np.abs(f - ref), axis=0) / fmax
                late = np.max(np.abs(f - ref)[SETTLE + 1:], axis=0) / fmax  # after the reset's transient
                worst = int(np.argmax(err))
                label = integ or (next(iter(plugin.INTEGRATORS[kind])) if kind in plugin.INTEGRATORS else "")
                key = f"{name}:{kind}:{label}:{sub}"
                res["cases"][key] = {"max_error_fmax": float(err.max()), "median_error_fmax": float(np.median(err)),
                                     "max_error_after_50ms_fmax": float(late.max()),
                                     "worst_muscle": m.actuator(acts[worst]).name, "mean_substeps": n,
                                     "max_substeps": n_max,
                                     "muscles": len(acts)}
                print(f"{name:10s} {kind:14s} {label:15s} {n:6.3f} sub-steps (max {n_max}): largest |F - F_ref| "
                      f"{err.max():.2e} F_max ({m.actuator(acts[worst]).name}), median over muscles "
                      f"{np.median(err):.2e}; after the first 50 ms {late.max():.2e}", flush=True)
                rows.append((f"`{name}`", len(acts), f"`{kind}`" + (f" `{label}`" if label else ""), f"{n:.3f} ({n_max})",
                             f"{err.max():.1e}", f"{np.median(err):.1e}", f"`{m.actuator(acts[worst]).name}`",
                             f"{late.max():.1e}"))
    res["wall_s"] = time.perf_counter() - t0
    table = markdown_table(("model", "muscles", "kind (integrator)", "sub-steps per 2 ms step: mean (max)",
                            "largest error (F_max)",
                            "median over muscles", "worst muscle", "largest after the first 50 ms"), rows)
    table += (f"\n\nEvery converted muscle replayed on its own {a.seconds:g} s trajectory (random band-limited "
              "excitation, seed 0) at MuJoCo's 2 ms step: the largest force difference from the same muscle "
              f"with {REFERENCE_SUBSTEPS} sub-steps ({2000 / REFERENCE_SUBSTEPS:g} us), in units of its F_max.")
    if not a.no_save:
        print(f"wrote {save('bench_substeps_models', res, tables={'substeps_models': table})}")
    return res


if __name__ == "__main__":
    main()
