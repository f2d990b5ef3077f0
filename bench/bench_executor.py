"""Benchmark of the executors: per-task overhead (local processes vs a Dask cluster on this machine)
and a scenario's wall time with 1 and 2 local workers and on a local Dask cluster of 2 workers.

    python bench/bench_executor.py [--tasks N] [--scenario exp2b] [--muscle hill_simple] [--quick]
                                   [--out DIR] [--skip-scenario]

The cluster is ``dask scheduler`` + ``dask worker --nworkers 2 --nthreads 1`` on 127.0.0.1, started
and killed by this script. Writes DIR/bench_executor.json and prints a Markdown table. Timings on a
shared machine are noisy: the load average is printed with them.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from musclesim.app import runner
from musclesim.executor import get_executor
from musclesim.io import read_json


def noop(x: int) -> int:
    """The cheapest task: what is measured is the engine's cost per task."""
    return x


@contextlib.contextmanager
def dask_cluster(tmp: Path, n_workers: int = 2):
    sched_file = tmp / "scheduler.json"
    cmd = [sys.executable, "-m", "dask"]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(Path(__file__).resolve().parent),
                                                         os.environ.get("PYTHONPATH", "")])}
    log = (tmp / "cluster.log").open("w")
    procs = [subprocess.Popen(cmd + ["scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                                     "--scheduler-file", str(sched_file)], stdout=log, stderr=log,
                              start_new_session=True, env=env)]
    try:
        deadline = time.monotonic() + 60
        while not sched_file.is_file():
            if time.monotonic() > deadline:
                raise RuntimeError("the scheduler did not start in 60 s")
            time.sleep(0.1)
        procs.append(subprocess.Popen(cmd + ["worker", "--scheduler-file", str(sched_file), "--host", "127.0.0.1",
                                             "--nworkers", str(n_workers), "--nthreads", "1", "--no-dashboard"],
                                      stdout=log, stderr=log, start_new_session=True, env=env))
        yield str(sched_file)
    finally:
        for p in procs:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(p.pid, signal.SIGKILL)
        for p in procs:
            p.wait(timeout=30)
        log.close()


def per_task(kind: str, n: int, **kw) -> dict:
    tasks = {f"t{i}": i for i in range(n)}
    with get_executor(kind, **kw) as ex:
        dict(ex.map(noop, {f"w{i}": i for i in range(8)}))  # start the processes first
        t0 = time.perf_counter()
        out = dict(ex.map(noop, tasks))
        wall = time.perf_counter() - t0
    assert out == tasks
    return {"tasks": n, "wall_s": wall, "ms_per_task": 1e3 * wall / n}


def scenario(name: str, muscle: str, quick: bool, out: Path, **kw) -> dict:
    t0 = time.perf_counter()
    folder = runner.run(runner.RunRequest(name, muscle=muscle, quick=quick, out=out, force=True, progress=False, **kw))
    s = read_json(folder / "summary.json")
    return {"wall_s": time.perf_counter() - t0, "simulations": s["results"].get("simulations_run"),
            "min_excitation": s["results"].get("min_excitation")}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tasks", type=int, default=400)
    ap.add_argument("--scenario", default="exp2b")
    ap.add_argument("--muscle", default="all")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--skip-scenario", action="store_true")
    ap.add_argument("--out", type=Path, default=None)
    a = ap.parse_args()
    out = a.out or Path(tempfile.mkdtemp(prefix="bench_executor-"))
    out.mkdir(parents=True, exist_ok=True)
    res: dict = {"load_before": os.getloadavg(), "cpus": len(os.sched_getaffinity(0))}
    with tempfile.TemporaryDirectory() as tmp, dask_cluster(Path(tmp)) as address:
        res["overhead"] = {"local 2 processes": per_task("local", a.tasks, workers=2),
                           "dask 2 workers": per_task("dask", a.tasks, address=address, workers=2)}
        if not a.skip_scenario:
            runs = {"local 1": dict(executor="local", workers=1), "local 2": dict(executor="local", workers=2),
                    "dask 2 (fresh workers)": dict(executor="dask", address=address, workers=2),
                    "dask 2 (warm workers)": dict(executor="dask", address=address, workers=2)}
            res["scenario"] = {"name": a.scenario, "muscle": a.muscle, "quick": a.quick}
            for label, kw in runs.items():
                res["scenario"][label] = scenario(a.scenario, a.muscle, a.quick, out / label.split(" (")[0].replace(" ", "_"),
                                                  **kw)
                print(label, res["scenario"][label], file=sys.stderr)
    res["load_after"] = os.getloadavg()
    (out / "bench_executor.json").write_text(json.dumps(res, indent=2))
    print("| engine | per-task ms |\n|---|---|")
    for k, v in res["overhead"].items():
        print(f"| {k} | {v['ms_per_task']:.2f} |")
    if "scenario" in res:
        print(f"\n| {a.scenario} ({a.muscle}{', quick' if a.quick else ''}) | wall s | simulations |\n|---|---|---|")
        for k, v in res["scenario"].items():
            if isinstance(v, dict) and "wall_s" in v:
                print(f"| {k} | {v['wall_s']:.1f} | {v['simulations']} |")
    print(f"\nload average before {res['load_before']}, after {res['load_after']}; {res['cpus']} CPUs; {out}")


if __name__ == "__main__":
    main()
