"""Benchmark of Experiments 2a/2b at full fidelity: wall time, simulations run, simulated seconds
per wall second per worker; and a check that the early exit (fall) never changes a verdict.

    python bench/bench_exp2.py [--workers N] [--scenarios exp2a exp2b] [--out DIR] [--early-exit-sample K]

Writes DIR/bench_exp2.json and prints a Markdown table. Timings on a shared machine are noisy:
report the load with the numbers.
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import tempfile
import time
from pathlib import Path

from musclesim.app import runner
from musclesim.executor import default_workers
from musclesim.experiments import exp2, registry
from musclesim.io import read_json


def early_exit_sample(name: str, record: Path, k: int) -> list[dict]:
    """Re-run ``k`` of the recorded 'fell' runs to t_end without the early exit (fall_distance
    beyond reach): each must still be unstable."""
    cfg = registry.load(name)
    rows = [json.loads(line) for line in record.read_text().splitlines()]
    fell = [r for r in rows if isinstance(r.get("result"), dict) and r["result"].get("reason") == "fell"]
    step = max(1, len(fell) // max(k, 1))
    out = []
    for r in fell[::step][:k]:
        model, region, e = r["key"].split("/")
        c = copy.deepcopy(cfg)
        c["stability"]["fall_distance"] = 1e9
        v = exp2.simulate_task(exp2.task_args(c, model, region, float(e)))
        out.append({"key": r["key"], "full_length_reason": v["reason"], "still_unstable": not v["stable"]})
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--workers", type=int, default=default_workers())
    p.add_argument("--scenarios", nargs="+", default=["exp2a", "exp2b"])
    p.add_argument("--out", type=Path, default=None)
    p.add_argument("--early-exit-sample", type=int, default=4)
    a = p.parse_args()
    base = a.out or Path(tempfile.mkdtemp(prefix="bench_exp2_"))
    base.mkdir(parents=True, exist_ok=True)
    rows = []
    for name in a.scenarios:
        out = base / name
        t0 = time.perf_counter()
        runner.run(runner.RunRequest(name, out=out, workers=a.workers, force=True, progress=False))
        wall = time.perf_counter() - t0
        r = read_json(out / "summary.json")["results"]
        check = early_exit_sample(name, out / "tasks" / f"{name}.jsonl", a.early_exit_sample)
        rows.append({"scenario": name, "workers": a.workers, "wall_s": wall, "simulations": r["simulations_run"],
                     "simulated_s": r["simulated_seconds"], "worker_wall_s": r["worker_wall_seconds"],
                     "sim_s_per_wall_s_per_worker": r["sim_seconds_per_wall_second_per_worker"],
                     "load_avg_1min": os.getloadavg()[0], "early_exit_check": check,
                     "min_excitation": r["min_excitation"]})
    (base / "bench_exp2.json").write_text(json.dumps(rows, indent=2) + "\n")
    print("| scenario | workers | wall (s) | simulations | simulated s | sim-s / wall-s / worker | load | early exit ok |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        ok = all(c["still_unstable"] for c in r["early_exit_check"])
        print(f"| {r['scenario']} | {r['workers']} | {r['wall_s']:.1f} | {r['simulations']} | {r['simulated_s']:.0f} | "
              f"{r['sim_s_per_wall_s_per_worker']:.2f} | {r['load_avg_1min']:.1f} | "
              f"{ok} ({len(r['early_exit_check'])} re-run) |")
    print(f"results in {base}")


if __name__ == "__main__":
    main()
