"""wrist (Vardy et al.: perturbations and the Huxley fit): the simulations of the scenario (``run``;
the :class:`~musclesim.experiments.protocol.Protocol` contract)."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

import numpy as np

from musclesim.executor import TaskRecord, config_fingerprint, get_executor
from musclesim.progress import bar
from musclesim.wrist.fitset import fit_options_from_config, fit_set
from musclesim.wrist.model import HAND_NAMES, HUXLEY_NAMES, HandParams, load_setup, simulate_mujoco
from musclesim.wrist.recordings import RecordingSet, Trial
from musclesim.wrist.signal import detect_onset
from musclesim.wrist.synth import draw_subjects, simulate_trial_task, trial_tasks

from ..wrist_common import synthetic_spec
from ..protocol import Outcome, RunOptions
from .config import of


# ---- building blocks ------------------------------------------------------------------------------
def _run_id(v: float, T: float) -> str:
    return f"nominal_v{v:.2f}_T{T:.2f}".replace(".", "p")


def nominal_task(args: tuple) -> dict[str, Any]:
    """Executor task: one condition of the nominal subject on the MuJoCo model (lists for JSON)."""
    cfg_p, n_bins, nominal, v, T = args
    setup = load_setup(n_bins=n_bins)
    r = simulate_mujoco(setup, {k: nominal[k] for k in HUXLEY_NAMES}, HandParams(**{k: nominal[k] for k in HAND_NAMES}),
                        tau0=T, velocity=v, amplitude=cfg_p["amplitude"], onset=cfg_p["onset"],
                        duration=cfg_p["duration"])
    return {k: np.asarray(x).tolist() for k, x in r.items()}


def run(cfg: Mapping[str, Any], variants: list[str], opts: RunOptions) -> Outcome:
    """The nominal responses (resumable task record in ``opts.work``) and the demo fit, on
    ``opts.executor`` (local processes, or a Dask cluster at ``opts.address``)."""
    work, workers, max_sims, progress = opts.work, opts.workers, opts.max_sims, opts.progress
    executor, address = opts.executor, opts.address
    c = of(cfg)
    p = c.protocol
    seed = int(c.seed)
    work = Path(work)
    work.mkdir(parents=True, exist_ok=True)
    load_setup(n_bins=c.simulation.n_bins)
    # a task's arguments (sent to the executor, fingerprinted): the config's tables as plain dicts
    nominal = dict(cfg["subject"]["nominal"])
    tasks = {_run_id(v, T): (dict(cfg["protocol"]), c.simulation.n_bins, nominal, v, T)
             for T in p.initial_torques for v in p.velocities}
    runs, series = [], {}
    with TaskRecord(work / "tasks.jsonl") as record:
        record.bind_config(config_fingerprint({k: list(a) for k, a in tasks.items()}),
                           f"configuration of {Path(c.file).name}")
        todo = {k: a for k, a in tasks.items() if k not in record}
        if max_sims is not None:
            todo = dict(list(todo.items())[:max_sims])
        with bar(total=len(tasks), initial=len(tasks) - len(todo), desc="wrist", unit="run", enabled=progress) as pbar:
            with get_executor(executor, workers=min(max(1, workers), max(1, len(todo))), address=address) as ex:
                for key, res in ex.map(nominal_task, todo):
                    record.add(key, res)
                    pbar.update(1)
        done = record.done
    for key, (_, _, _, v, T) in tasks.items():
        r = done[key]
        series[key] = {"t_s": np.array(r["t"]), "angle_rad": np.array(r["angle"]), "wrist_rad": np.array(r["wrist"]),
                       "torque_Nm": np.array(r["torque"]), "force_N": np.array(r["force"]),
                       "reference_rad": np.array(r["reference"])}
        runs.append({"id": key, "file": f"series/{key}.csv", "kind": "nominal", "velocity": v, "initial_torque": T})
    context: dict[str, Any] = {"fit": None, "truth": None}
    demo = c.demo
    if demo.subjects > 0:
        spec = synthetic_spec(cfg, noise=demo.noise, seed=seed)
        truth = draw_subjects(spec, demo.subjects)
        rows: list[dict[str, Any]] = []
        with get_executor(executor, workers=max(1, workers), address=address) as ex:
            for _, rr in sorted(ex.map(simulate_trial_task, trial_tasks(spec, truth, demo.repetitions)),
                                key=lambda kv: kv[0]):
                rows += rr
        opts = fit_options_from_config(cfg, seed=seed)
        trials = [Trial(subject=r["subject"], condition=r["condition"], repetition=r["repetition"],
                        velocity=r["velocity"], initial_torque=r["initial_torque"], t=r["t"], angle=r["angle"],
                        torque=r["torque"], onset=_detect(r, opts), onset_source="detected", rows=(0, 0))
                  for r in rows]
        fit = fit_set(RecordingSet(source="demo (synthetic, in memory)", trials=trials), opts, workers=workers,
                      progress=progress, executor=executor, address=address)
        for sid, (cols, tr) in fit.pop("series").items():
            series[sid] = cols
            runs.append({"id": sid, "file": f"series/{sid}.csv", "kind": "fit", "subject": tr["trial"].split("/")[0],
                         "condition": tr["condition"], "velocity": tr["velocity"],
                         "initial_torque": tr["initial_torque"], "repetition": tr["repetition"]})
        context = {"fit": fit, "truth": truth}
    muscles = {"huxley": {"kind": "huxley", **load_setup(n_bins=c.simulation.n_bins).muscle, **nominal}}
    return Outcome(runs=runs, series=series, muscles=muscles, context=context, record=work / "tasks.jsonl")


def _detect(row: Mapping[str, Any], opts) -> float:
    return detect_onset(np.asarray(row["t"]), np.asarray(row["angle"]), baseline_s=opts.baseline)
