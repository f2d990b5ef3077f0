"""What a first run pays: numba's cold compile of musclesim's kernels, in a fresh cache.

    python bench/bench_compile.py [--repeats 1] [--no-save] [--per-kind] [--first-run]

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
``--per-kind``: also, in one more new process with an empty cache, each (path, kind) of
``musclesim.sim.warm.PATHS`` x the muscle kinds on its own (``warm_up([path], [kind])``, in that
order: what each adds to what was compiled before it; a kind's entry points compile its own
kernels only, so the first kind of a path does not pay for the others) with the number of
functions numba compiled for it. ``--first-run``: also time the whole first command a new user types, ``musclesim run exp1b --quick``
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

_PER_KIND = r"""
import json, time
from numba.core import event
from musclesim.muscles import KINDS
from musclesim.sim.warm import PATHS, warm_up
class Count(event.Listener):
    n = 0
    def on_start(self, ev):
        fn = getattr((ev.data or {}).get("dispatcher"), "py_func", None)
        Count.n += (getattr(fn, "__module__", "") or "").startswith("musclesim.")
    def on_end(self, ev):
        pass
event.register("numba:compile", Count())
rows = []
for path in PATHS:
    for kind in KINDS:
        n0, t0 = Count.n, time.perf_counter()
        warm_up([path], [kind])
        rows.append([path, kind, time.perf_counter() - t0, Count.n - n0])
print(json.dumps(rows))
"""


def _child(cache: str) -> dict:
    env = dict(os.environ, NUMBA_CACHE_DIR=cache)
    out = subprocess.run([sys.executable, "-c", _CHILD], env=env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def _per_kind(cache: str) -> list:
    """[path, kind, seconds, functions compiled] of each (path, kind) in a new process with cache ``cache``."""
    env = dict(os.environ, NUMBA_CACHE_DIR=cache, MUSCLESIM_NO_PROGRESS="1")
    out = subprocess.run([sys.executable, "-c", _PER_KIND], env=env, capture_output=True, text=True, check=True)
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
    ap.add_argument("--per-kind", action="store_true", help="also time each (path, kind) of warm_up in a cold process")
    ap.add_argument("--only-extras", action="store_true", help="only --first-run / --per-kind, not the repeats")
    args = ap.parse_args()
    load = os.getloadavg()[0]
    first, per_kind, tables = [], [], {}
    if args.per_kind:
        with tempfile.TemporaryDirectory(prefix="musclesim-numba-") as cache:
            per_kind = _per_kind(cache)
        tables["per_kind"] = markdown_table(
            ["path", "kind", "cold (s)", "functions compiled"],
            [[p, k, f"{s:.1f}", str(n)] for p, k, s, n in per_kind]
            + [["all", "", f"{sum(r[2] for r in per_kind):.1f}", str(sum(r[3] for r in per_kind))]])
        print(tables["per_kind"], flush=True)
    if args.first_run:
        with tempfile.TemporaryDirectory(prefix="musclesim-numba-") as cache:
            first.append({"cold": _first_run(cache), "cached": _first_run(cache)})
        print(f"musclesim run exp1b --quick: cold {first[-1]['cold']:.1f} s, cached {first[-1]['cached']:.1f} s",
              flush=True)
    rows = []
    for _ in range(0 if args.only_extras else args.repeats):
        with tempfile.TemporaryDirectory(prefix="musclesim-numba-") as cache:
            cold = _child(cache)
            warm = _child(cache)
        rows.append({"cold": cold, "cached": warm})
        print("cold   " + "  ".join(f"{k} {cold[k]:6.1f} s" for k in PARTS), flush=True)
        print("cached " + "  ".join(f"{k} {warm[k]:6.1f} s" for k in PARTS), flush=True)
    best = {}
    if rows:
        best = {w: {k: min(r[w][k] for r in rows) for k in PARTS} for w in ("cold", "cached")}
        tables["compile"] = markdown_table(
            ["process", *[f"{k} (s)" for k in PARTS], "total (s)"],
            [[w, *[f"{best[w][k]:.1f}" for k in PARTS], f"{sum(best[w].values()):.1f}"] for w in ("cold", "cached")])
        print(tables["compile"])
    print(f"load average at the start: {load:.2f}, at the end: {os.getloadavg()[0]:.2f}")
    if not args.no_save:
        data = {"repeats": rows, "best": best, **({"first_run_exp1b_quick_s": first} if first else {}),
                **({"per_kind": per_kind} if per_kind else {})}
        path = save("bench_compile", data, tables=tables)
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
