"""``musclesim run wrist --subjects N --repetitions R --noise SIGMA --seed S``: the wrist scenario
run, plus a synthetic recording set (``recordings.csv``) and its ground truth (``truth.json``) in the
same results folder; fit it with ``musclesim fit DIR/recordings.csv --out FIT``.
"""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

from ..executor import get_executor
from ..experiments import registry, wrist
from ..io import ResultsDir, write_json
from ..progress import bar
from ..wrist.recordings import write_recordings
from ..wrist.synth import draw_subjects, simulate_trial_task, trial_tasks
from . import options as opt
from . import report, runner

__all__ = ["run_with_synthetic"]


def run_with_synthetic(*, out: Path | None, subjects: int, repetitions: int, noise: float | None, seed: int = 0,
                       workers: int = 1, force: bool = False, quick: bool = False, progress: bool = True,
                       executor: str = "local", address: str | None = None) -> Path:
    """``musclesim run wrist --subjects N ...``: the scenario run plus ``recordings.csv`` and
    ``truth.json`` (the parameters every synthetic subject was simulated with). ``executor`` /
    ``address``: where the scenario's and the recordings' simulations run, as for ``musclesim run``."""
    subjects = opt.count(subjects, "--subjects")
    repetitions = opt.count(repetitions, "--repetitions")
    seed = opt.seed(seed)
    cfg = registry.load("wrist", quick=quick)
    sigma = cfg["noise"]["torque"] if noise is None else opt.amount(noise, "--noise", unit="N m")
    target = Path(out) if out is not None else runner.default_out("wrist")
    with ResultsDir(target, force=force) as tmp:
        req = runner.RunRequest("wrist", quick=quick, seed=seed, workers=workers, progress=progress,
                                executor=executor, address=address)
        runner.run_scenario_into(tmp, "wrist", req, work=tmp / ".work", cfg=cfg)
        spec = wrist.synthetic_spec(cfg, noise=sigma, seed=seed)
        truth = draw_subjects(spec, subjects)
        tasks = trial_tasks(spec, truth, repetitions)
        rows: dict[str, list] = {}
        with bar(total=len(tasks), desc="recordings", unit="run", enabled=progress) as pbar:
            with get_executor(executor, workers=workers, address=address) as ex:
                for key, rr in ex.map(simulate_trial_task, tasks):
                    rows[key] = rr
                    pbar.update(1)
        ordered = [row for key in tasks for row in rows[key]]
        write_recordings(tmp / "recordings.csv", ordered)
        write_json(tmp / "truth.json", {
            "description": "ground truth of recordings.csv: per subject the hand parameters and per condition the "
                           "Huxley parameters it was simulated with (MuJoCo wrist model)",
            "units": {"h": "m", "f1": "1/s", "g1": "1/s", "g3": "1/s", "m_hand": "kg m^2", "k_hand": "N m/rad",
                      "b_hand": "N m s/rad", "velocity": "rad/s", "initial_torque": "N m", "noise": "N m"},
            "noise_torque": sigma, "noise_angle": sigma * spec.angle_per_torque, "seed": seed,
            "repetitions": repetitions, "onset": spec.onset, "sample_rate_hz": cfg["protocol"]["sample_rate"],
            "subjects": truth})
        shutil.rmtree(tmp / ".work", ignore_errors=True)
        report.build([tmp], tmp / "report.md", display_root=target)
    print(f"musclesim: wrote {sum(len(v) for v in rows.values())} synthetic trials to {target / 'recordings.csv'} "
          f"(truth: {target / 'truth.json'})", file=sys.stderr)
    return target
