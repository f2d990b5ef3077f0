"""Control steps per second of the any-model environment (``musclesim.envs.load_model``, task ``pose``)
on MyoSuite's models, for every muscle kind, against the physics-only bound.

The method is ``bench/bench_envs.py``'s (its :func:`measure_all`): per model x kind, the environment
as an RL user runs it (``env.step`` with a uniform random excitation in [0, 1], ``env.reset()`` when an
episode ends, reset time included) and a twin of the same seed and actions of which only the physics
is timed (``mj_step(model, data, n_sub_steps)`` plus the completing ``mj_forward``; the plugin muscles
advance inside them), checked to end in the same state bit for bit; interleaved block pairs in rounds
over every model x kind, the order rotating; thread CPU time; ``ratio`` = median over the pairs of bound
time / env time, ``overhead`` = median difference per control step. Each model runs at its own timestep
(myoElbow 2 ms) with the default control step (the multiple of it nearest 20 ms), its MuJoCo muscles
converted to the kind at default fidelity (Huxley 600 bins; the plugin's own muscle sub-steps).

    python bench/bench_env_models.py [--steps 100] [--repeats 10] [--kinds huxley,hill_expanded]
                                     [--large] [--models myoelbow,myoarm] [--no-save]

``--large`` adds myoArm and myoLegs (about a minute with ``--steps 20 --repeats 4`` and the kinds but
huxley_thesis, which runs ~1/100 of Huxley's speed). Needs myo-sim (``pip install --no-deps myo-sim==0.2.4``).
Writes ``bench/results/bench_env_models.json`` (myoElbow only) or, with other models,
``bench_env_models_large.json`` (``bench/_record.py``; table ``env_models``).
"""

from __future__ import annotations

import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _record import markdown_table, save  # noqa: E402
from bench_envs import measure_all  # noqa: E402

from musclesim import envs  # noqa: E402
from musclesim.muscles import KINDS  # noqa: E402

DEFAULT_MODELS = ("myoelbow",)
LARGE_MODELS = ("myoarm", "myolegs")


def make(model: str, task: str, kind: str):
    """The pose environment of ``model`` with its muscles converted to ``kind``, seed 0."""
    return envs.load_model(model, task, muscle=kind, task_kwargs={"random": 0})


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=100, help="control steps per timed block")
    ap.add_argument("--repeats", type=int, default=10, help="interleaved block pairs")
    ap.add_argument("--kinds", default=",".join(KINDS), help="comma-separated muscle kinds (default: all)")
    ap.add_argument("--models", default=None, help="comma-separated myo_sim names or MJCF paths (default myoelbow)")
    ap.add_argument("--large", action="store_true", help="also myoArm and myoLegs")
    ap.add_argument("--no-save", action="store_true", help="print only, do not write bench/results")
    args = ap.parse_args()
    try:
        import myo_sim  # noqa: F401
    except ImportError:
        sys.exit("bench_env_models needs MyoSuite's models: pip install --no-deps myo-sim==0.2.4")
    kinds = [k for k in args.kinds.split(",") if k]
    models = list(args.models.split(",")) if args.models else list(DEFAULT_MODELS)
    if args.large:
        models += [m for m in LARGE_MODELS if m not in models]
    rows = measure_all([(m, "pose", k) for m in models for k in kinds], args.steps, args.repeats, make=make)
    for r in rows:
        r["model"] = r.pop("domain")
    for r in rows:
        print(f"{r['model']} {r['muscle']}: {r['steps_per_s']:.0f} env steps/s, bound "
              f"{r['physics_bound_steps_per_s']:.0f}/s, ratio {r['ratio']:.2f}, overhead "
              f"{r['overhead_us_per_step']:.0f} us/step, real time x{r['real_time_factor']:.1f}")
    cols = ["model", "control / physics step", "muscle", "env steps/s", "physics bound steps/s", "ratio",
            "overhead (us/step)", "x real time"]
    table = markdown_table(cols, [
        (r["model"], f"{r['control_timestep_s'] * 1e3:g} ms / {r['physics_timestep_s'] * 1e3:g} ms", r["muscle"],
         f"{r['steps_per_s']:.0f}", f"{r['physics_bound_steps_per_s']:.0f}", f"{r['ratio']:.2f}",
         f"{r['overhead_us_per_step']:.0f}", f"{r['real_time_factor']:.1f}") for r in rows])
    print("\n" + table)
    worst = min(rows, key=lambda r: r["ratio"])
    print(f"\nlowest ratio {worst['ratio']:.2f} ({worst['model']}, {worst['muscle']}); {args.repeats} rounds over "
          f"every model x kind of one interleaved pair of {args.steps}-step blocks; load {os.getloadavg()[0]:.1f}")
    if not args.no_save:
        name = "bench_env_models" if models == list(DEFAULT_MODELS) else "bench_env_models_large"
        path = save(name, {"steps": args.steps, "repeats": args.repeats, "models": models, "rows": rows},
                    tables={"env_models": table})
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
