"""Accuracy of the engine plugins' muscle sub-steps: the largest accurate muscle step per kind.

    python bench/bench_substeps.py [--no-save]

For each muscle kind, the protocol of :mod:`musclesim.sim.plugin_protocol` (a plugin muscle on a
prescribed slide joint: isometric rise, 2 mm stretch at 50 mm/s, 4 Hz sine of 1 mm, release at
50 mm/s) at MuJoCo's 2 ms step with muscle steps of 0.25, 0.5, 1 and 2 ms (8, 4, 2, 1 sub-steps),
each against the same protocol at a 0.25 ms MuJoCo step without sub-steps. The table gives the
largest force difference in units of F_max; ``musclesim.sim.plugin.MAX_DT`` is, per kind, the
largest muscle step whose difference stays below 1e-3 F_max (``substeps="auto"`` honours it);
``huxley_thesis`` (random bins, no drift correction) differs from its 0.25 ms run by ~8e-3 F_max
even at 0.25 ms sub-steps, where only the sampling of the length within a step differs: its force
is a sawtooth in length (docs/models.md), so it keeps the thesis's 0.25 ms. The
results go to ``bench/results/bench_substeps.json``; docs/coupling.md quotes its table.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _record import markdown_table, save  # noqa: E402

from musclesim.muscles import KINDS  # noqa: E402
from musclesim.sim import plugin  # noqa: E402
from musclesim.sim.plugin_protocol import force_error  # noqa: E402

STEPS = (0.00025, 0.0005, 0.001, 0.002)
F_MAX = 600.0


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--no-save", action="store_true", help="print only")
    args = ap.parse_args(argv)
    chosen = dict(plugin.MAX_DT)
    for k in plugin.MAX_DT:  # measure every step, also those the table refuses
        plugin.MAX_DT[k] = max(STEPS)
    res: dict = {"timestep": 0.002, "reference_dt": 0.00025, "f_max": F_MAX, "errors": {}, "max_dt": chosen}
    rows = []
    t0 = time.perf_counter()
    for kind in KINDS:
        errs = {}
        for h in STEPS:
            e, n = force_error(kind, 0.002, substeps=int(round(0.002 / h)), f_max=F_MAX)
            errs[f"{h * 1e3:g}"] = e / F_MAX
        res["errors"][kind] = errs
        ok = [h for h in STEPS if errs[f"{h * 1e3:g}"] < 1e-3]
        measured = max(ok) if ok else None
        res.setdefault("measured_max_dt", {})[kind] = measured
        print(f"{kind:14s} " + "  ".join(f"{h * 1e3:g} ms: {errs[f'{h * 1e3:g}']:.2e}" for h in STEPS)
              + f"   largest < 1e-3: {'none' if measured is None else f'{measured * 1e3:g} ms'}"
              f" (MAX_DT {chosen[kind] * 1e3:g} ms)",
              flush=True)
        rows.append((f"`{kind}`", *(f"{errs[f'{h * 1e3:g}']:.1e}" for h in STEPS),
                     f"{chosen[kind] * 1e3:g} ms ({int(round(0.002 / chosen[kind]))})"))
    plugin.MAX_DT.update(chosen)
    res["wall_s"] = time.perf_counter() - t0
    table = markdown_table(("kind", *(f"muscle step {h * 1e3:g} ms" for h in STEPS),
                            "`MAX_DT` (sub-steps at 2 ms)"), rows)
    table += ("\n\nLargest force difference from a 0.25 ms run, in F_max (600 N), at MuJoCo's 2 ms step; "
              "protocol of `musclesim.sim.plugin_protocol`.")
    if not args.no_save:
        print(f"wrote {save('bench_substeps', res, tables={'substeps': table})}")
    return res


if __name__ == "__main__":
    main()
