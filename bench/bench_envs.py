"""Environment steps per second of every musclesim.envs task x muscle kind, against the physics bound.

For each task and kind, two environments of the same task and seed are built in this process: one
is run as an RL user runs it (``env.step`` with a uniform random action, ``env.reset()`` when an
episode ends, reset time included); its twin gives the **physics-only bound**: the same loop with
the same actions, timing only the physics sub-steps (``mujoco.mj_step(model, data, n_sub_steps)``
plus the ``mj_forward`` that completes the last sub-step's muscle advance, muscles advanced by the
callback), the task's state changes applied untimed where ``env.step`` applies them -- so both
follow one trajectory (checked bit for bit at the end; the Huxley cost depends on the state). The
two are timed in interleaved blocks (A/B/A/B, ``--repeats`` pairs; block k of both covers the same
stretch of the trajectory). ``ratio`` is the median over the pairs of bound time / env time (robust
to a block slowed by other load), ``overhead`` the median difference per step; the steps/s columns
are the best block of each. Times are the thread's CPU time (``time.thread_time``), so preemption
on a shared machine does not enter (cache and core sharing still do). ``ratio`` is the share of
the physics bound the environment reaches (the goal is >= 0.80). Default control and physics
steps, default fidelity (Huxley 600 bins).

    python bench/bench_envs.py [--steps 50] [--repeats 12] [--kinds huxley,hill_simple] [--no-save]

Writes ``bench/results/bench_envs.json`` (``bench/_record.py``; table ``envs``). ``--components``
instead times the pieces of one env step (before_step, reward, observation, the state checks, the
whole step without its physics), each hot in a loop: ``bench/results/bench_envs_components.json``.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import mujoco
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _record import markdown_table, save  # noqa: E402

from musclesim import envs  # noqa: E402
from musclesim.muscles import KINDS  # noqa: E402

#: CPU time of this thread: on a shared, loaded machine the wall clock of a block depends on how
#: often the process was preempted (scattered by +-50 % at load 8 on 2 cores); the CPU time it used
#: does not. Both sides are single-threaded, so their CPU time is their cost.
_clock = time.thread_time


def _env_block(env, rng, n_steps: int, state: dict) -> float:
    shape = env.action_spec().shape
    ts = state["ts"]
    t0 = _clock()
    for _ in range(n_steps):
        ts = env.reset() if ts.last() else env.step(rng.uniform(0, 1, shape))
    dt = _clock() - t0
    state["ts"] = ts
    return dt


def _physics_block(env, rng, n_steps: int, state: dict) -> float:
    """The same ``n_steps`` loop iterations as :func:`_env_block` on a twin environment (same seed,
    same actions), with only the physics timed: ``mj_step(model, data, n_sub_steps)`` and the
    ``mj_forward`` that completes the last sub-step's muscle advance (what ``physics.step`` runs).
    The task's own state changes (excitation, kicks, servo, resets) are applied untimed, exactly
    where ``env.step`` applies them, so the twin follows the environment's trajectory bit for bit."""
    physics, task = env.physics, env.task
    m, d = physics.model.ptr, physics.data.ptr
    n_sub = state["n_sub"]
    shape = env.action_spec().shape
    total = 0.0
    for _ in range(n_steps):
        if state["reset_next"]:
            env.reset()
            state.update(reset_next=False, count=0)
            continue
        task.before_step(rng.uniform(0, 1, shape), physics)
        t0 = _clock()
        mujoco.mj_step(m, d, n_sub)
        mujoco.mj_forward(m, d)
        total += _clock() - t0
        state["count"] += 1
        if state["count"] >= state["limit"] or task.get_termination(physics) is not None:
            state["reset_next"] = True
    return total


def measure(domain: str, task: str, kind: str, n_steps: int, repeats: int) -> dict:
    env = envs.load(domain, task, muscle=kind, task_kwargs={"random": 0})
    twin = envs.load(domain, task, muscle=kind, task_kwargs={"random": 0})
    rng_a, rng_b = np.random.RandomState(0), np.random.RandomState(0)
    n_sub = int(round(env.control_timestep() / env.physics.timestep()))
    env_state = {"ts": env.reset()}
    twin.reset()
    twin_state = {"n_sub": n_sub, "count": 0, "limit": twin._step_limit, "reset_next": False}
    _env_block(env, rng_a, 3, env_state)  # warm-up (JIT caches, first-call costs)
    _physics_block(twin, rng_b, 3, twin_state)
    env_t, phys_t = [], []
    for _ in range(repeats):
        env_t.append(_env_block(env, rng_a, n_steps, env_state))
        phys_t.append(_physics_block(twin, rng_b, n_steps, twin_state))
    best_env, best_phys = min(env_t), min(phys_t)
    # block k of both covers the same stretch of the trajectory: the median of the pair ratios is
    # robust to a block slowed by the machine's other load (in either)
    ratio = float(np.median(np.array(phys_t) / np.array(env_t)))
    same = bool(np.array_equal(env.physics.get_state(), twin.physics.get_state()))
    if not same:
        raise AssertionError(f"{domain}/{task} {kind}: the physics-only twin left the environment's trajectory")
    row = {"domain": domain, "task": task, "muscle": kind, "steps_per_s": n_steps / best_env,
           "physics_bound_steps_per_s": n_steps / best_phys, "ratio": ratio,
           "overhead_us_per_step": float(np.median(np.array(env_t) - np.array(phys_t))) / n_steps * 1e6,
           "blocks": repeats,
           "control_timestep_s": env.control_timestep(), "physics_timestep_s": env.physics.timestep(),
           "sub_steps": n_sub, "real_time_factor": n_steps * env.control_timestep() / best_env,
           "same_trajectory": same}
    env.close()
    twin.close()
    return row


def _per_call_us(fn, n: int) -> float:
    fn()
    best = float("inf")
    for _ in range(5):
        t0 = _clock()
        for _ in range(n):
            fn()
        best = min(best, (_clock() - t0) / n)
    return best * 1e6


def components(domain: str, task: str, kind: str, n: int = 2000) -> dict:
    """Where an env step's Python goes: each piece called ``n`` times in a row (hot caches, best of
    5), and the whole ``env.step`` with the physics sub-steps taken out (``physics.step`` keeps only
    its state check and muscle check, as ``MusclePhysics.step`` runs them)."""
    env = envs.load(domain, task, muscle=kind, task_kwargs={"random": 0, "time_limit": 1e9})
    env.reset()
    ph, tk = env.physics, env.task
    rng = np.random.RandomState(0)
    a = rng.uniform(0, 1, env.action_spec().shape)
    for _ in range(5):
        env.step(a)

    def state_checks():  # MusclePhysics.step without its mj_step and mj_forward
        before = ph._warnings.tobytes()
        if ph._warnings.tobytes() != before:
            ph._check_new_warnings(before)
        if ph._sim.failed:
            ph.check_muscles()

    row = {"task": f"{domain}/{task}", "muscle": kind,
           "before_step_us": _per_call_us(lambda: tk.before_step(a, ph), n),
           "get_reward_us": _per_call_us(lambda: tk.get_reward(ph), n),
           "get_observation_us": _per_call_us(lambda: tk.get_observation(ph), n),
           "state_checks_us": _per_call_us(state_checks, n),
           "random_action_us": _per_call_us(lambda: rng.uniform(0, 1, a.shape), n)}
    ph.step = lambda nstep=1: state_checks()  # the env step without its physics
    row["env_step_without_physics_us"] = _per_call_us(lambda: env.step(rng.uniform(0, 1, a.shape)), n)
    env.close()
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=50, help="control steps per timed block")
    ap.add_argument("--repeats", type=int, default=12, help="interleaved block pairs")
    ap.add_argument("--kinds", default=",".join(KINDS), help="comma-separated muscle kinds (default: all)")
    ap.add_argument("--tasks", default=None, help="comma-separated domain/task (default: all)")
    ap.add_argument("--no-save", action="store_true", help="print only, do not write bench/results")
    ap.add_argument("--components", action="store_true",
                    help="only the per-piece costs of the env step (bench/results/bench_envs_components.json)")
    args = ap.parse_args()
    kinds = [k for k in args.kinds.split(",") if k]
    tasks = envs.ALL_TASKS if not args.tasks else [tuple(x.split("/")) for x in args.tasks.split(",")]
    if args.components:
        comp = [components(d, t, "hill_simple") for d, t in (("arm1dof", "stabilise"), ("arm2dof", "reach"),
                                                               ("wrist", "hold"))]
        keys = ["before_step_us", "get_reward_us", "get_observation_us", "state_checks_us", "random_action_us",
                "env_step_without_physics_us"]
        table = markdown_table(["task", "muscle", "before_step", "get_reward", "get_observation",
                                "state + muscle checks", "random action", "whole env.step without physics"],
                               [(r["task"], r["muscle"], *(f"{r[k]:.1f}" for k in keys)) for r in comp])
        print(table + "\n\nmicroseconds per call, hot (called in a loop), best of 5")
        if not args.no_save:
            print("wrote", save("bench_envs_components", {"rows": comp}, tables={"components": table}))
        return
    rows = []
    for d, t in tasks:
        for k in kinds:
            r = measure(d, t, k, args.steps, args.repeats)
            rows.append(r)
            print(f"{d}/{t} {k}: {r['steps_per_s']:.0f} env steps/s, bound {r['physics_bound_steps_per_s']:.0f}/s, "
                  f"ratio {r['ratio']:.2f}, overhead {r['overhead_us_per_step']:.0f} us/step", flush=True)
    cols = ["task", "control / physics step", "muscle", "env steps/s", "physics bound steps/s", "ratio",
            "overhead (us/step)"]
    table = markdown_table(cols, [
        (f"{r['domain']}/{r['task']}", f"{r['control_timestep_s'] * 1e3:g} ms / {r['physics_timestep_s'] * 1e3:g} ms",
         r["muscle"], f"{r['steps_per_s']:.0f}", f"{r['physics_bound_steps_per_s']:.0f}", f"{r['ratio']:.2f}",
         f"{r['overhead_us_per_step']:.0f}") for r in rows])
    print("\n" + table)
    worst = min(rows, key=lambda r: r["ratio"])
    print(f"\nlowest ratio {worst['ratio']:.2f} ({worst['domain']}/{worst['task']}, {worst['muscle']}); "
          f"{args.repeats} interleaved pairs of {args.steps}-step blocks; load {os.getloadavg()[0]:.1f}")
    if not args.no_save:
        path = save("bench_envs", {"steps": args.steps, "repeats": args.repeats, "rows": rows},
                    tables={"envs": table})
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
