"""Environment steps per second of every musclesim.envs task x muscle kind.

Default control and physics steps, default fidelity (Huxley 600 bins), a uniform random policy,
best of ``--repeats`` runs of ``--steps`` control steps (episodes restart when they end; reset
time is included). Prints a markdown table; ``--json PATH`` also writes the numbers.

    python bench/bench_envs.py [--steps 200] [--repeats 3] [--json bench_envs.json]
"""

from __future__ import annotations

import argparse
import json
import platform
import time

import numpy as np

from musclesim import envs
from musclesim.muscles import KINDS


def steps_per_second(domain: str, task: str, kind: str, n_steps: int, repeats: int) -> dict:
    env = envs.load(domain, task, muscle=kind, task_kwargs={"random": 0})
    spec = env.action_spec()
    rng = np.random.RandomState(0)
    ts = env.reset()
    env.step(rng.uniform(0, 1, spec.shape))  # warm-up (JIT caches)
    best = float("inf")
    for _ in range(repeats):
        ts = env.reset()
        t0 = time.perf_counter()
        for _ in range(n_steps):
            ts = env.reset() if ts.last() else env.step(rng.uniform(0, 1, spec.shape))
        best = min(best, time.perf_counter() - t0)
    sub = int(round(env.control_timestep() / env.physics.timestep()))
    return {"domain": domain, "task": task, "muscle": kind, "steps_per_s": n_steps / best,
            "control_timestep_s": env.control_timestep(), "physics_timestep_s": env.physics.timestep(),
            "sub_steps": sub, "real_time_factor": n_steps * env.control_timestep() / best}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    rows = [steps_per_second(d, t, k, args.steps, args.repeats) for d, t in envs.ALL_TASKS for k in KINDS]
    print(f"{platform.processor() or platform.machine()}, Python {platform.python_version()}, "
          f"{args.steps} steps, best of {args.repeats}\n")
    print("| task | control / physics step | " + " | ".join(KINDS) + " |")
    print("|---|---|" + "---|" * len(KINDS))
    for d, t in envs.ALL_TASKS:
        r = [x for x in rows if x["domain"] == d and x["task"] == t]
        step = f"{r[0]['control_timestep_s'] * 1e3:g} ms / {r[0]['physics_timestep_s'] * 1e3:g} ms"
        cells = " | ".join(f"{x['steps_per_s']:.0f} ({x['real_time_factor']:.1f}x)" for x in r)
        print(f"| {d}/{t} | {step} | {cells} |")
    print("\nenv steps/s (real-time factor)")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=1)


if __name__ == "__main__":
    main()
