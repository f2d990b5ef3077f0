"""Accuracy of the engine plugins' muscle sub-steps: the largest accurate muscle step per kind.

    python bench/bench_substeps.py [--no-save]

For each muscle kind (and each ``integrator`` of a kind that has a choice, ``plugin.INTEGRATORS``),
the protocol of :mod:`musclesim.sim.plugin_protocol` (a plugin muscle on a prescribed slide joint:
isometric rise, 2 mm stretch at 50 mm/s, 4 Hz sine of 1 mm, release at 50 mm/s) at MuJoCo's 2 ms
step with muscle steps of 0.25, 0.5, 1 and 2 ms (8, 4, 2, 1 sub-steps), each against the converged
solution: the same kind and integrator at a 0.25 ms MuJoCo step with 10 sub-steps (25 us; the
script also prints how far that reference moves when its step is halved). The table gives the
largest force difference in units of F_max; ``musclesim.sim.plugin.MAX_DT`` is, per kind (its
default integrator), the largest muscle step whose difference stays below 1e-3 F_max
(``substeps="auto"`` honours it). The thesis's own schemes keep the thesis's 0.25 ms:
``huxley_thesis`` (random bins, no drift correction; its force is a sawtooth in length,
docs/models.md) and Hill_expanded's ``backward_euler`` (1.1e-3 F_max at 0.25 ms). The
results go to ``bench/results/bench_substeps.json``; docs/coupling.md quotes its table.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _record import markdown_table, save  # noqa: E402

from musclesim.muscles import KINDS  # noqa: E402
from musclesim.sim import plugin  # noqa: E402
from musclesim.sim.plugin_protocol import REFERENCE_DT, REFERENCE_SUBSTEPS, force_error, forces  # noqa: E402

STEPS = (0.00025, 0.0005, 0.001, 0.002)
F_MAX = 600.0


@contextlib.contextmanager
def _every_step_allowed():
    """Let an explicit sub-step count give any of ``STEPS`` (the plugin refuses one longer than the
    kind's ``MAX_DT``), and put the tables back afterwards."""
    saved = dict(plugin.MAX_DT), {k: dict(v) for k, v in plugin.INTEGRATORS.items()}
    plugin.MAX_DT.update({k: max(STEPS) for k in plugin.MAX_DT})
    plugin.INTEGRATORS.update({k: {i: max(STEPS) for i in v} for k, v in plugin.INTEGRATORS.items()})
    try:
        yield
    finally:
        plugin.MAX_DT.update(saved[0])
        plugin.INTEGRATORS.update(saved[1])


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--no-save", action="store_true", help="print only")
    args = ap.parse_args(argv)
    variants = [(k, None) for k in KINDS if k not in plugin.INTEGRATORS]
    variants += [(k, i) for k in plugin.INTEGRATORS for i in plugin.INTEGRATORS[k]]
    variants.sort(key=lambda v: KINDS.index(v[0]))
    chosen = {f"{k}:{i}" if i else k: plugin.max_dt(k, i) for k, i in variants}
    res: dict = {"timestep": 0.002, "reference_dt": REFERENCE_DT, "reference_substeps": REFERENCE_SUBSTEPS,
                 "f_max": F_MAX, "errors": {}, "max_dt": chosen, "reference_change": {}}
    rows = []
    t0 = time.perf_counter()
    for kind, integ in variants:
        key = f"{kind}:{integ}" if integ else kind
        errs = {}
        with _every_step_allowed():  # measure every step, also those the table refuses
            for h in STEPS:
                e, n = force_error(kind, 0.002, substeps=int(round(0.002 / h)), f_max=F_MAX, integrator=integ)
                errs[f"{h * 1e3:g}"] = e / F_MAX
            # is the reference converged? the same protocol with the reference's sub-step halved
            ref, _ = forces(kind, REFERENCE_DT, substeps=REFERENCE_SUBSTEPS, f_max=F_MAX, integrator=integ)
            ref2, _ = forces(kind, REFERENCE_DT, substeps=2 * REFERENCE_SUBSTEPS, f_max=F_MAX, integrator=integ)
        # ``auto``: the kind's MAX_DT, and (TR-BDF2) the error-controlled retries
        e_auto, n_auto = force_error(kind, 0.002, substeps="auto", f_max=F_MAX, integrator=integ)
        errs["auto"] = e_auto / F_MAX
        res["reference_change"][key] = float(np.max(np.abs(ref - ref2))) / F_MAX
        res["errors"][key] = errs
        ok = [h for h in STEPS if errs[f"{h * 1e3:g}"] < 1e-3]
        measured = max(ok) if ok else None
        res.setdefault("measured_max_dt", {})[key] = measured
        print(f"{key:28s} " + "  ".join(f"{h * 1e3:g} ms: {errs[f'{h * 1e3:g}']:.2e}" for h in STEPS)
              + f"   largest < 1e-3: {'none' if measured is None else f'{measured * 1e3:g} ms'}"
              f" (MAX_DT {chosen[key] * 1e3:g} ms); reference moves {res['reference_change'][key]:.1e}"
              " when its step is halved", flush=True)
        label = f"`{kind}`" + (f" `{integ}`" + (" (default)" if integ == next(iter(plugin.INTEGRATORS[kind])) else "")
                               if integ else "")
        rows.append((label, *(f"{errs[f'{h * 1e3:g}']:.1e}" for h in STEPS),
                     f"{chosen[key] * 1e3:g} ms ({int(round(0.002 / chosen[key]))})", f"{errs['auto']:.1e}"))
    res["wall_s"] = time.perf_counter() - t0
    table = markdown_table(("kind (integrator)", *(f"muscle step {h * 1e3:g} ms" for h in STEPS),
                            "`MAX_DT` (sub-steps at 2 ms)", "`auto`"), rows)
    moved = max(v for k, v in res["reference_change"].items() if not k.startswith("huxley_thesis"))
    table += ("\n\nLargest force difference from the converged solution (the same kind and integrator at a "
              f"{REFERENCE_DT * 1e6:g} us MuJoCo step with {REFERENCE_SUBSTEPS} muscle sub-steps; halving that moves "
              f"no kind by more than {moved:.0e} F_max but `huxley_thesis`, whose random bins never converge: "
              f"{res['reference_change'].get('huxley_thesis', float('nan')):.0e}), in F_max (600 N), at "
              "MuJoCo's 2 ms step; protocol of `musclesim.sim.plugin_protocol`. `auto`: `substeps = auto`, the "
              "`MAX_DT` sub-steps and, for TR-BDF2, the error-controlled retries.")
    if not args.no_save:
        print(f"wrote {save('bench_substeps', res, tables={'substeps': table})}")
    return res


if __name__ == "__main__":
    main()
