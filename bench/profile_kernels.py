"""Where a coupled step's time goes, by function, with ``perf`` naming musclesim's compiled code.

    python bench/profile_kernels.py [--model arm_2dof_ball] [--kind huxley] [--seconds 8] [--no-passive]
                                    [--top 25] [--no-save] [--name NAME]

``--model`` is a bundled model (stepped in engine-plugin form, ``load_plugin_model``) or a MyoSuite
model name (``myo_sim``, converted with ``musclesim.convert``: its own time step, random
band-limited excitation, seed 0). A child process builds the model, steps it 0.1 s (the muscles'
onset; numba's code is loaded), writes ``/tmp/perf-<pid>.map`` naming every function of musclesim's
compiled numba code (:mod:`_perfmap`: perf cannot see into numba's JIT memory otherwise), and then
steps the same stretch over and over from a saved state; ``perf record -p`` samples it for
``--seconds``. The table gives each function's share of the samples and its microseconds per
physics step (the share times the child's own wall time per step, which ``perf`` itself slows by a
few per cent); the rest is grouped by shared object: MuJoCo, libm (``exp``), ``clock_gettime``,
mujoco's Python bindings, libc, Python and other. (With MuJoCo 4.2 a third of an arm step is
``clock_gettime`` plus a function of the bindings' ``_callbacks`` module, the same in the built-in
arm: MuJoCo's timers, ``mjData.timer``; they weigh in every ratio's denominator.) Needs ``perf`` (``linux-perf``) and permission to attach (root, or
``kernel.perf_event_paranoid`` <= 1). Results: ``bench/results/<NAME>.json`` (default
``profile_kernels_<model>_<kind>``).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

GROUPS = (("libmujoco", "MuJoCo"), ("libm.so", "libm (exp, ...)"), ("[vdso]", "clock_gettime (vdso)"),
          ("_callbacks", "mujoco's Python bindings (_callbacks)"), ("libc.so", "libc (memcpy, ...)"),
          ("libpython", "Python"))


def child(a) -> None:
    """Build, warm up, write the perf map, then step until killed; prints READY, then the wall us/step."""
    import mujoco
    import numpy as np

    import _perfmap

    if a.model.startswith("myo"):
        import myo_sim

        import musclesim
        from musclesim.sim.convert_check import band_limited_excitation

        m = musclesim.convert(myo_sim.load_spec(a.model), a.kind).compile()
        n = int(round(0.5 / m.opt.timestep))
        u = band_limited_excitation(m.nu, n, m.opt.timestep, seed=0)
    else:
        from musclesim.sim.plugin_model import load_plugin_model

        m = load_plugin_model(a.model, kind=a.kind, omit_joint_passive=a.no_passive)
        n = int(round(0.5 / m.opt.timestep))
        u = np.zeros((n, m.nu))
        u[:, [i for i in range(m.nu) if m.actuator_plugin[i] >= 0 and "passive" not in m.actuator(i).name]] = 0.5
    d = mujoco.MjData(m)
    warm = int(round(0.1 / m.opt.timestep))
    for k in range(warm):
        d.ctrl[:] = u[k]
        mujoco.mj_step(m, d)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    x0 = np.empty(mujoco.mj_stateSize(m, spec))
    mujoco.mj_getState(m, d, x0, spec)
    _perfmap.write(os.getpid())
    stop = []
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    print("READY", flush=True)
    steps, t0 = 0, time.perf_counter()
    while not stop:
        mujoco.mj_setState(m, d, x0, spec)
        for k in range(warm, n):
            d.ctrl[:] = u[k]
            mujoco.mj_step(m, d)
        steps += n - warm
    print(json.dumps({"us_per_step": (time.perf_counter() - t0) / max(steps, 1) * 1e6, "nu": int(m.nu),
                      "timestep": float(m.opt.timestep)}), flush=True)


def _report(data: Path, pid: int) -> list[tuple[float, str, str]]:
    """(percent, shared object, symbol) per symbol, self time."""
    out = subprocess.run(["perf", "report", "-i", str(data), "--no-children", "--sort", "dso,sym", "-g", "none",
                          "--stdio", "--percent-limit", "0.01"], capture_output=True, text=True, check=True).stdout
    rows = []
    for line in out.splitlines():
        line = line.strip()
        if not line or line.startswith("#") or "%" not in line.split()[0]:
            continue
        pct, rest = line.split(None, 1)
        dso, _, sym = rest.partition(" [.] ") if " [.] " in rest else rest.partition(" [k] ")
        rows.append((float(pct.rstrip("%")), dso.strip(), sym.strip()))
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", default="arm_2dof_ball")
    ap.add_argument("--kind", default="huxley")
    ap.add_argument("--seconds", type=float, default=8.0)
    ap.add_argument("--no-passive", action="store_true", help="bundled models: no passive joint torque")
    ap.add_argument("--top", type=int, default=25, help="musclesim functions listed")
    ap.add_argument("--no-save", action="store_true")
    ap.add_argument("--name", default=None)
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.child:
        child(a)
        return 0
    if shutil.which("perf") is None:
        print("profile_kernels: `perf` is not installed (Debian: apt install linux-perf)", file=sys.stderr)
        return 2
    import _perfmap
    from _record import markdown_table, save

    load0 = os.getloadavg()[0]
    cmd = [sys.executable, __file__, "--child", "--model", a.model, "--kind", a.kind] + (
        ["--no-passive"] if a.no_passive else [])
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True)
    line = proc.stdout.readline()
    if not line.startswith("READY"):
        proc.kill()
        print(f"profile_kernels: the workload did not start ({line.strip()!r})", file=sys.stderr)
        return 1
    with tempfile.TemporaryDirectory() as tmp:
        data = Path(tmp) / "perf.data"
        rec = subprocess.run(["perf", "record", "-F", "5000", "-p", str(proc.pid), "-o", str(data), "--",
                              "sleep", str(a.seconds)], capture_output=True, text=True)
        proc.send_signal(signal.SIGTERM)
        info = json.loads(proc.stdout.readline())
        proc.wait()
        if rec.returncode != 0 or not data.exists():
            print(f"profile_kernels: perf record failed: {rec.stderr.strip()[-300:]}", file=sys.stderr)
            return 1
        rows = _report(data, proc.pid)
    Path(f"/tmp/perf-{proc.pid}.map").unlink(missing_ok=True)
    us = info["us_per_step"]
    total = sum(p for p, _d, _s in rows) or 1.0
    funcs: dict[str, float] = {}
    groups: dict[str, float] = {}
    for pct, dso, sym in rows:
        name = _perfmap.short_name(sym)
        if name is not None:
            funcs[name] = funcs.get(name, 0.0) + pct / total
            continue
        g = next((label for key, label in GROUPS if key in dso), "other")
        groups[g] = groups.get(g, 0.0) + pct / total
    ranked = sorted(funcs.items(), key=lambda kv: -kv[1])
    share = sum(funcs.values())
    print(f"{a.model} {a.kind}{' (no passive torque)' if a.no_passive else ''}: {info['nu']} actuators, "
          f"{us:.2f} us/step under perf (load {load0:.2f}); musclesim's code {100 * share:.1f} % = "
          f"{share * us:.2f} us/step")
    trows = []
    for name, f in ranked[:a.top]:
        print(f"  {100 * f:6.2f} %  {f * us:8.3f} us  {name}")
        if f >= 1e-3:  # the table: functions with at least 0.1 % of the samples
            trows.append((f"`{name}`", f"{100 * f:.1f}", f"{f * us:.3f}"))
    for g, f in sorted(groups.items(), key=lambda kv: -kv[1]):
        print(f"  {100 * f:6.2f} %  {f * us:8.3f} us  [{g}]")
        trows.append((g, f"{100 * f:.1f}", f"{f * us:.3f}"))
    if not a.no_save:
        name = a.name or f"profile_kernels_{a.model}_{a.kind}{'_np' if a.no_passive else ''}"
        res = {"model": a.model, "kind": a.kind, "no_passive": a.no_passive, "seconds": a.seconds,
               "us_per_step": us, "actuators": info["nu"], "timestep": info["timestep"], "load_before": load0,
               "musclesim_share": share, "functions": dict(ranked), "groups": groups}
        table = markdown_table((f"{a.model}, {a.kind}: function", "% of samples", "µs per step"), trows)
        print(f"\nwrote {save(name, res, tables={'profile': table})}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
