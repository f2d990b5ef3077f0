"""What a first run pays: numba's cold compile of musclesim's kernels, in a fresh cache.

    python bench/bench_compile.py [--repeats 1] [--no-save]

Each repeat starts a new Python process with ``NUMBA_CACHE_DIR`` set to an empty temporary folder
(so nothing is loaded from the project's cache, and the project's cache is not touched) and times,
inside that process:

* ``import``: importing ``musclesim.sim`` (numba itself, no kernel compiled yet);
* ``load``: ``Simulation.load("arm_2dof_ball", kind="huxley")``: the Huxley init kernels and the
  native callback;
* ``rollout``: 10 ms of that arm (the step kernels inside the callback);
* ``simulate``: ``musclesim.sim.warm.warm_up(["simulate"])``, the prescribed-length runs of every
  muscle kind: all that Exp 1 (``exp1a/b/c``) loads before its workers fork;
* ``warm_up``: ``musclesim.sim.warm.warm_up()``, every entry point of every muscle kind (what the
  worker pool runs before it forks for a task function that declares no paths);

then the same process again with the cache the first one filled (``cached``): what every later run
pays. Kernel changes that inline more code show here first: inlining ``huxley_step`` and its
corrector into ``step_any`` once doubled the cold ``load + rollout`` (docs/coupling.md, third pass).
``--first-run``: also time the whole first command a new user types, ``musclesim run exp1b --quick``
(default workers) in a new process with an empty cache, wall clock from start to exit, and again
with the cache it filled. Results go to ``bench/results/bench_compile.json`` (``bench/_record.py``).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _record import markdown_table, save  # noqa: E402

_CHILD = r"""
import json, time
t0 = time.perf_counter()
from musclesim.sim import Simulation, rollout
t1 = time.perf_counter()
sim = Simulation.load("arm_2dof_ball", kind="huxley")
t2 = time.perf_counter()
rollout(sim, 0.01)
t3 = time.perf_counter()
from musclesim.sim.warm import warm_up
warm_up(["simulate"])
t4 = time.perf_counter()
warm_up()
t5 = time.perf_counter()
print(json.dumps({"import": t1 - t0, "load": t2 - t1, "rollout": t3 - t2, "simulate": t4 - t3, "warm_up": t5 - t4}))
"""

PARTS = ("import", "load", "rollout", "simulate", "warm_up")


def _child(cache: str) -> dict:
    env = dict(os.environ, NUMBA_CACHE_DIR=cache)
    out = subprocess.run([sys.executable, "-c", _CHILD], env=env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def _first_run(cache: str) -> float:
    """Wall seconds of ``musclesim run exp1b --quick`` in a new process with numba cache ``cache``."""
    env = dict(os.environ, NUMBA_CACHE_DIR=cache, MUSCLESIM_NO_PROGRESS="1")
    with tempfile.TemporaryDirectory(prefix="musclesim-first-run-") as out:
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "musclesim", "run", "exp1b", "--quick", "--out", f"{out}/r"],
                       env=env, capture_output=True, text=True, check=True)
        return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=1, help="cold processes to time (each with its own fresh cache)")
    ap.add_argument("--no-save", action="store_true", help="print only; do not write bench/results/")
    ap.add_argument("--first-run", action="store_true", help="also time a cold and a cached 'musclesim run exp1b --quick'")
    args = ap.parse_args()
    first = []
    if args.first_run:
        with tempfile.TemporaryDirectory(prefix="musclesim-numba-") as cache:
            first.append({"cold": _first_run(cache), "cached": _first_run(cache)})
        print(f"musclesim run exp1b --quick: cold {first[-1]['cold']:.1f} s, cached {first[-1]['cached']:.1f} s",
              flush=True)
    rows = []
    for _ in range(args.repeats):
        with tempfile.TemporaryDirectory(prefix="musclesim-numba-") as cache:
            cold = _child(cache)
            warm = _child(cache)
        rows.append({"cold": cold, "cached": warm})
        print("cold   " + "  ".join(f"{k} {cold[k]:6.1f} s" for k in PARTS), flush=True)
        print("cached " + "  ".join(f"{k} {warm[k]:6.1f} s" for k in PARTS), flush=True)
    best = {w: {k: min(r[w][k] for r in rows) for k in PARTS} for w in ("cold", "cached")}
    table = markdown_table(
        ["process", *[f"{k} (s)" for k in PARTS], "total (s)"],
        [[w, *[f"{best[w][k]:.1f}" for k in PARTS], f"{sum(best[w].values()):.1f}"] for w in ("cold", "cached")])
    print(table)
    if not args.no_save:
        data = {"repeats": rows, "best": best, **({"first_run_exp1b_quick_s": first} if first else {})}
        path = save("bench_compile", data, tables={"compile": table})
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
