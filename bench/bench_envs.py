"""Environment steps per second of every musclesim.envs task x muscle kind, against the physics bound.

For each task and kind, two environments of the same task and seed are built in this process: one
is run as an RL user runs it (``env.step`` with a uniform random action, ``env.reset()`` when an
episode ends, reset time included); its twin gives the **physics-only bound**: the same loop with
the same actions, timing only the physics sub-steps (``mujoco.mj_step(model, data, n_sub_steps)``
plus the ``mj_forward`` that completes the last sub-step's muscle advance, muscles advanced by the
callback), the task's state changes applied untimed where ``env.step`` applies them -- so both
follow one trajectory (checked bit for bit at the end; the Huxley cost depends on the state). The
two are timed in interleaved blocks (A/B/A/B, ``--repeats`` pairs; block k of both covers the same
stretch of the trajectory), in rounds over every task x kind (one pair of each per round, the order
rotating), so that a slow phase of the host falls on one round of each rather than on every block
of one. ``ratio`` is the median over the pairs of bound time / env time (robust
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


class Pair:
    """One task x kind: the environment and its physics-only twin (same seed, same actions), timed
    one block pair at a time (:meth:`round`) so that the rounds can be interleaved over every task x
    kind (:func:`measure_all`)."""

    def __init__(self, domain: str, task: str, kind: str, n_steps: int, make=None):
        """``make()``: a fresh environment (called twice: the environment and its twin); default
        ``envs.load(domain, task, muscle=kind, task_kwargs={"random": 0})``."""
        self.domain, self.task, self.kind, self.n_steps = domain, task, kind, n_steps
        if make is None:
            def make():
                return envs.load(domain, task, muscle=kind, task_kwargs={"random": 0})
        self.env = make()
        self.twin = make()
        self.rng_a, self.rng_b = np.random.RandomState(0), np.random.RandomState(0)
        n_sub = int(round(self.env.control_timestep() / self.env.physics.timestep()))
        self.env_state = {"ts": self.env.reset()}
        self.twin.reset()
        self.twin_state = {"n_sub": n_sub, "count": 0, "limit": self.twin._step_limit, "reset_next": False}
        _env_block(self.env, self.rng_a, 3, self.env_state)  # warm-up (JIT caches, first-call costs)
        _physics_block(self.twin, self.rng_b, 3, self.twin_state)
        self.env_t: list[float] = []
        self.phys_t: list[float] = []

    def round(self) -> None:
        """One block of the environment, then the same stretch of the trajectory on the twin."""
        self.env_t.append(_env_block(self.env, self.rng_a, self.n_steps, self.env_state))
        self.phys_t.append(_physics_block(self.twin, self.rng_b, self.n_steps, self.twin_state))

    def result(self) -> dict:
        env, twin, n_steps = self.env, self.twin, self.n_steps
        best_env, best_phys = min(self.env_t), min(self.phys_t)
        # block k of both covers the same stretch of the trajectory: the median of the pair ratios is
        # robust to a block slowed by the machine's other load (in either)
        ratio = float(np.median(np.array(self.phys_t) / np.array(self.env_t)))
        same = bool(np.array_equal(env.physics.get_state(), twin.physics.get_state()))
        if not same:
            raise AssertionError(f"{self.domain}/{self.task} {self.kind}: the physics-only twin left the "
                                 "environment's trajectory")
        row = {"domain": self.domain, "task": self.task, "muscle": self.kind, "steps_per_s": n_steps / best_env,
               "physics_bound_steps_per_s": n_steps / best_phys, "ratio": ratio,
               "overhead_us_per_step": float(np.median(np.array(self.env_t) - np.array(self.phys_t))) / n_steps * 1e6,
               "blocks": len(self.env_t),
               "control_timestep_s": env.control_timestep(), "physics_timestep_s": env.physics.timestep(),
               "sub_steps": self.twin_state["n_sub"], "real_time_factor": n_steps * env.control_timestep() / best_env,
               "same_trajectory": same}
        env.close()
        twin.close()
        return row


def measure_all(combos, n_steps: int, repeats: int, make=None) -> list[dict]:
    """Every (domain, task, kind) of ``combos`` (``make(domain, task, kind)``: the environment, default
    ``envs.load``), in ``repeats`` rounds of one block pair each, the
    order of the combinations rotating from round to round (as ``bench_coupling.py`` does with the
    kinds). A slow phase of the shared host (seconds long; it slows this Python-heavy environment
    code more than the compiled physics) then falls on one round of every combination instead of on
    all the blocks of one, and the median over the rounds leaves it out."""
    pairs = [Pair(d, t, k, n_steps, None if make is None else (lambda d=d, t=t, k=k: make(d, t, k)))
             for d, t, k in combos]
    for r in range(repeats):
        shift = r % len(pairs)
        for pair in pairs[shift:] + pairs[:shift]:
            pair.round()
    return [pair.result() for pair in pairs]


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
    rows = measure_all([(d, t, k) for d, t in tasks for k in kinds], args.steps, args.repeats)
    for r in rows:
        print(f"{r['domain']}/{r['task']} {r['muscle']}: {r['steps_per_s']:.0f} env steps/s, bound "
              f"{r['physics_bound_steps_per_s']:.0f}/s, ratio {r['ratio']:.2f}, overhead "
              f"{r['overhead_us_per_step']:.0f} us/step")
    cols = ["task", "control / physics step", "muscle", "env steps/s", "physics bound steps/s", "ratio",
            "overhead (us/step)"]
    table = markdown_table(cols, [
        (f"{r['domain']}/{r['task']}", f"{r['control_timestep_s'] * 1e3:g} ms / {r['physics_timestep_s'] * 1e3:g} ms",
         r["muscle"], f"{r['steps_per_s']:.0f}", f"{r['physics_bound_steps_per_s']:.0f}", f"{r['ratio']:.2f}",
         f"{r['overhead_us_per_step']:.0f}") for r in rows])
    print("\n" + table)
    worst = min(rows, key=lambda r: r["ratio"])
    print(f"\nlowest ratio {worst['ratio']:.2f} ({worst['domain']}/{worst['task']}, {worst['muscle']}); "
          f"{args.repeats} rounds over every task x kind of one interleaved pair of {args.steps}-step blocks; "
          f"load {os.getloadavg()[0]:.1f}")
    if not args.no_save:
        path = save("bench_envs", {"steps": args.steps, "repeats": args.repeats, "rows": rows},
                    tables={"envs": table})
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
