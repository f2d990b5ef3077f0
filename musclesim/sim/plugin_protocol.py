"""The accuracy protocol of the plugins' muscle sub-steps (docs/coupling.md, "Sub-steps").

A plugin muscle on a slide joint whose position is prescribed: 0.4 s of isometric contraction at
full excitation (from rest), a 2 mm stretch at 50 mm/s, from 0.5 s a 4 Hz sine of 1 mm, and from
0.9 s a release (shortening) at 50 mm/s, to 1 s. :func:`force_error` runs it at a MuJoCo step and a
sub-step setting and returns the largest force difference from the converged solution, on the
coarse run's times: the same kind and integrator at a 0.25 ms MuJoCo step with 10 muscle sub-steps
(25 us; halving that again moves no kind's force by more than 1e-4 F_max but ``huxley_thesis``'s,
whose random bins do not converge, ``bench/bench_substeps.py`` prints it). ``plugin.MAX_DT`` holds, per kind, the largest muscle step at which that difference stays
below 1e-3 F_max (``bench/bench_substeps.py`` measures it). Earlier the reference was a 0.25 ms run
without sub-steps; for Hill_expanded's backward Euler that run is itself 1.1e-3 F_max from the
converged solution.
"""

from __future__ import annotations

import mujoco
import numpy as np

from .plugin import MuscleView, register

__all__ = ["REFERENCE_DT", "REFERENCE_SUBSTEPS", "forces", "force_error"]

REFERENCE_DT = 0.00025
REFERENCE_SUBSTEPS = 10
_SLIDE = """<mujoco><option timestep="{dt!r}" gravity="0 0 0"/>
<extension><plugin plugin="musclesim.{kind}"/></extension>
<worldbody><body><joint name="x" type="slide"/><geom size=".03" mass="1"/></body></worldbody>
<actuator><plugin name="mus" plugin="musclesim.{kind}" joint="x">
<config key="length_offset" value="0.32"/><config key="f_max" value="{f_max!r}"/>
<config key="substeps" value="{substeps}"/>{integ}</plugin></actuator></mujoco>"""


def _length(t: np.ndarray) -> np.ndarray:
    x = np.where(t < 0.4, 0.0, np.minimum((t - 0.4) * 0.05, 0.002))
    x = x + np.where(t > 0.5, 0.001 * np.sin(2 * np.pi * 4 * (t - 0.5)), 0.0)
    return x - np.where(t > 0.9, (t - 0.9) * 0.05, 0.0)


def forces(kind: str, dt: float, *, substeps: str | int = "auto", f_max: float = 600.0,
           integrator: str | None = None) -> tuple[np.ndarray, int]:
    """Muscle force (N) at t = 0, dt, ..., 1 s, and the sub-steps per step the muscle took
    (``integrator``: one of ``plugin.INTEGRATORS[kind]``, None the kind's default)."""
    register()
    integ = "" if integrator is None else f'<config key="integrator" value="{integrator}"/>'
    m = mujoco.MjModel.from_xml_string(_SLIDE.format(kind=kind, dt=float(dt), f_max=float(f_max),
                                                     substeps=substeps, integ=integ))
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


def force_error(kind: str, dt: float, *, substeps: str | int = "auto", f_max: float = 600.0,
                integrator: str | None = None, reference_substeps: int = REFERENCE_SUBSTEPS) -> tuple[float, int]:
    """Largest ``|F(dt, substeps) - F_ref|`` (N) on the coarse times, and the sub-step count; the
    reference is the same kind and integrator at a 0.25 ms step with ``reference_substeps`` sub-steps."""
    coarse, n = forces(kind, dt, substeps=substeps, f_max=f_max, integrator=integrator)
    fine, _ = forces(kind, REFERENCE_DT, substeps=reference_substeps, f_max=f_max, integrator=integrator)
    stride = int(round(dt / REFERENCE_DT))
    return float(np.max(np.abs(coarse - fine[::stride]))), n
