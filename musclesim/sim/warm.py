"""Load (on a cold cache: compile) musclesim's numba code in this process, once, before it forks.

numba compiles a kernel at its first call for the argument types of that call and caches it on
disk. A worker process forked after the kernels are loaded inherits them; one forked before loads
them itself, and on a cold cache (first run on a machine, after an upgrade or a kernel edit) every
worker *compiles* the same kernels at the same time as the others: on 2 cores, two workers and the
main process each paid the ~1 min compile concurrently. :func:`warm_up` makes one process do it,
and :class:`musclesim.executor.LocalExecutor` calls it before it forks its workers.

It calls every entry point the simulations use, with the argument types they use, for every muscle
kind: a muscle's initial state, outputs and step (:class:`~musclesim.muscles.model.Muscle`),
:func:`musclesim.muscles.simulate` (the prescribed-length runs), and a few steps of a
:class:`~musclesim.sim.binding.Simulation` with the native MuJoCo callback and the recorder
(:func:`~musclesim.sim.rollout.rollout`). A kernel a
task calls with other argument types is still compiled (and then cached) where it is first called.
"""

from __future__ import annotations

import numpy as np

from musclesim.muscles import KINDS, simulate

from .binding import Simulation
from .rollout import rollout

__all__ = ["warm_up", "WARM_MODEL"]

#: the (smallest) bundled model whose muscles the warm-up simulates
WARM_MODEL = "arm_1dof_ball"

_done = False


def _muscle_paths(sim: Simulation) -> None:
    """The muscle-level entry points, on the first muscle of ``sim`` at its current length."""
    b = sim.muscles.muscles[0]
    m = b.muscle
    l0 = float(sim.muscles.l_mtc(sim.data)[0])
    s = m.initial_state(l0, 0.1)
    m.evaluate(s, l0)
    m.step(s, l0, 0.0, 0.1, 1e-4)
    m.step(s, l0, 0.0, 0.1, 1e-4, u_is_activation=True)
    t = np.array([0.0, 1e-4, 2e-4])
    simulate(m, t, np.full(3, l0), excitation=np.full(3, 0.1))


def warm_up() -> bool:
    """Run every kernel entry point once for every muscle kind in this process (module docstring);
    later calls do nothing. Returns whether this call did the work."""
    global _done
    if _done:
        return False
    for kind in KINDS:
        sim = Simulation.load(WARM_MODEL, kind=kind)
        try:
            _muscle_paths(sim)
            rollout(sim, 4 * float(sim.model.opt.timestep), excitation=0.1, record=True)
        finally:
            sim.close()
    _done = True
    return True
