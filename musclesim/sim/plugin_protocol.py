"""The accuracy protocol of the plugins' muscle sub-steps (docs/coupling.md, "Sub-steps").

A plugin muscle on a slide joint whose position is prescribed: 0.4 s of isometric contraction at
full excitation (from rest), a 2 mm stretch at 50 mm/s, from 0.5 s a 4 Hz sine of 1 mm, and from
0.9 s a release (shortening) at 50 mm/s, to 1 s. :func:`force_error` runs it at a MuJoCo step and a
sub-step setting and returns the largest force difference from the same protocol at a 0.25 ms step
without sub-steps, on the coarse run's times. ``plugin.MAX_DT`` holds, per kind, the largest muscle
step at which that difference stays below 1e-3 F_max (``bench/bench_substeps.py`` measures it).
"""

from __future__ import annotations

import mujoco
import numpy as np

from .plugin import MuscleView, register

__all__ = ["REFERENCE_DT", "forces", "force_error"]

REFERENCE_DT = 0.00025
_SLIDE = """<mujoco><option timestep="{dt!r}" gravity="0 0 0"/>
<extension><plugin plugin="musclesim.{kind}"/></extension>
<worldbody><body><joint name="x" type="slide"/><geom size=".03" mass="1"/></body></worldbody>
<actuator><plugin name="mus" plugin="musclesim.{kind}" joint="x">
<config key="length_offset" value="0.32"/><config key="f_max" value="{f_max!r}"/>
<config key="substeps" value="{substeps}"/></plugin></actuator></mujoco>"""


def _length(t: np.ndarray) -> np.ndarray:
    x = np.where(t < 0.4, 0.0, np.minimum((t - 0.4) * 0.05, 0.002))
    x = x + np.where(t > 0.5, 0.001 * np.sin(2 * np.pi * 4 * (t - 0.5)), 0.0)
    return x - np.where(t > 0.9, (t - 0.9) * 0.05, 0.0)


def forces(kind: str, dt: float, *, substeps: str | int = "auto", f_max: float = 600.0) -> tuple[np.ndarray, int]:
    """Muscle force (N) at t = 0, dt, ..., 1 s, and the sub-steps per step the muscle took."""
    register()
    m = mujoco.MjModel.from_xml_string(_SLIDE.format(kind=kind, dt=float(dt), f_max=float(f_max),
                                                     substeps=substeps))
    d = mujoco.MjData(m)
    d.ctrl[0] = 1.0
    t = np.arange(int(round(1.0 / dt)) + 1) * dt
    x = _length(t)
    v = np.gradient(x, dt)
    view = MuscleView(m, d, "mus")
    out = np.empty(t.size)
    for k in range(t.size):
        d.qpos[0], d.qvel[0] = x[k], v[k]
        mujoco.mj_step(m, d)  # its first evaluation completes the muscle's step to t[k]
        out[k] = view.force
    return out, int(view.substeps)


def force_error(kind: str, dt: float, *, substeps: str | int = "auto", f_max: float = 600.0) -> tuple[float, int]:
    """Largest ``|F(dt, substeps) - F(0.25 ms)|`` (N) on the coarse times, and the sub-step count."""
    coarse, n = forces(kind, dt, substeps=substeps, f_max=f_max)
    fine, _ = forces(kind, REFERENCE_DT, substeps=1, f_max=f_max)
    stride = int(round(dt / REFERENCE_DT))
    return float(np.max(np.abs(coarse - fine[::stride]))), n
