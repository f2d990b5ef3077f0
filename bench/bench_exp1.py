"""Wall time of ``musclesim run exp1a / exp1b / exp1c`` at default fidelity.

Each scenario is run as its own ``python -m musclesim run NAME`` process (so the time includes the
interpreter start, imports and -- if the numba cache is cold -- JIT compilation), into a temporary
folder that is deleted afterwards. A first untimed ``exp1a --quick`` warms the numba cache unless
``--cold`` is given. Prints one line per scenario and, with ``--json FILE``, writes the numbers.

    python bench/bench_exp1.py [--repeat N] [--workers N] [--cold] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SCENARIOS = ("exp1a", "exp1b", "exp1c")
ROOT = Path(__file__).resolve().parent.parent


def run_once(name: str, out: Path, extra: list[str]) -> tuple[float, float]:
    cmd = [sys.executable, "-m", "musclesim", "run", name, "--out", str(out), "--no-progress", *extra]
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, cwd=ROOT, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    inner = json.loads((out / "summary.json").read_text())["wall_seconds"]
    return wall, inner


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--cold", action="store_true", help="do not warm the numba cache first")
    ap.add_argument("--json", type=Path, default=None)
    a = ap.parse_args(argv)
    rows = {}
    with tempfile.TemporaryDirectory(prefix="bench_exp1-") as tmp:
        if not a.cold:
            run_once("exp1a", Path(tmp) / "warm", ["--quick"])
        for name in SCENARIOS:
            walls, inners = [], []
            for i in range(a.repeat):
                w, s = run_once(name, Path(tmp) / f"{name}-{i}", ["--workers", str(a.workers)])
                walls.append(w)
                inners.append(s)
            rows[name] = {"command_wall_s": statistics.median(walls), "simulate_and_analyse_s": statistics.median(inners),
                          "repeats": a.repeat}
            print(f"{name}: musclesim run {name}: {rows[name]['command_wall_s']:.2f} s wall "
                  f"(simulation + analysis {rows[name]['simulate_and_analyse_s']:.2f} s; median of {a.repeat})")
    info = {"machine": platform.machine(), "cpus": os.cpu_count(), "python": platform.python_version(),
            "workers": a.workers, "warm_cache": not a.cold, "results": rows}
    if a.json:
        a.json.write_text(json.dumps(info, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
