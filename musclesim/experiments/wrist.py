"""The Vardy et al. wrist scenario: ramp-and-hold extensions on the MuJoCo perturbator model, and
a demonstration of the Huxley parameter fit on synthetic recordings with known truth.

``musclesim run wrist`` (:func:`run`, the contract of :mod:`.protocol`):

1. the nominal subject (``[subject.nominal]``) in every condition: velocity x initial torque, the
   activation holding the initial torque (:func:`musclesim.wrist.model.activation_for`); series
   ``t_s, angle_rad, wrist_rad, torque_Nm, force_N, reference_rad`` per condition;
2. ``[demo]``: synthetic subjects drawn around the nominal, noisy recordings, fitted with
   :mod:`musclesim.wrist.fitting`; VAF against [V]'s 96.8 +- 1.2 %, parameter recovery, coverage.

``musclesim run wrist --subjects N --repetitions R --noise SIGMA --seed S`` additionally writes a
synthetic recording set (``recordings.csv``) and its ground truth (``truth.json``) into the results
folder (:mod:`musclesim.app.synthetic`); fit it with ``musclesim fit DIR/recordings.csv --out FIT``.
"""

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
from musclesim.wrist.synth import SyntheticSpec, draw_subjects, simulate_trial_task, trial_tasks

from .base import N_BINS, check
from .config import Key, Table
from .protocol import Outcome, RunOptions

__all__ = ["SCHEMA", "THESIS_KEYS", "CLAIM_KEYS", "run", "analyse", "fit_results", "figures", "notes",
           "synthetic_spec"]

_PARAMS = ("h", "f1", "g1", "g3", "m_hand", "k_hand", "b_hand")
_HUX = ("h", "f1", "g1", "g3")


SCHEMA: dict[str, Any] = {
    "protocol": Table({
        "amplitude": Key("float", "rad", lo=0.0, lo_open=True, hi=1.0, doc="ramp-and-hold amplitude"),
        "velocities": Key("floats", "rad/s", lo=0.0, lo_open=True, min_len=1),
        "initial_torques": Key("floats", "N m", lo=0.0, lo_open=True, min_len=1),
        "onset": Key("float", "s", lo=0.0, lo_open=True, doc="rest before the ramp"),
        "duration": Key("float", "s", lo=0.0, lo_open=True, doc="simulated time"),
        "sample_rate": Key("float", "Hz", lo=0.0, lo_open=True, doc="of the written recordings"),
    }),
    "simulation": Table({"n_bins": N_BINS}),
    "subject": Table({
        "nominal": Table({p: Key("float", "SI", lo=0.0, lo_open=True) for p in _PARAMS}),
        "spread": Table({p: Key("float", "-", lo=0.0) for p in _PARAMS}),
        "trend": Table({p: Key("float", "1/(N m)", required=False) for p in _HUX}),
    }),
    "noise": Table({
        "torque": Key("float", "N m", lo=0.0, doc="default --noise"),
        "angle_per_torque": Key("float", "rad/(N m)", lo=0.0),
    }),
    "fit": Table({
        "window": Key("float", "s", lo=0.0, lo_open=True, hi=1.0),
        "savgol_window": Key("float", "s", lo=0.0),
        "savgol_order": Key("int", "-", lo=1, hi=6),
        "n_starts": Key("int", "-", lo=1),
        "probe_nfev": Key("int", "-", lo=1),
        "max_nfev": Key("int", "-", lo=1),
        "start_spread": Key("float", "-", lo=0.0),
        "bound_factor": Key("float", "-", lo=1.0, lo_open=True),
    }),
    "demo": Table({
        "subjects": Key("int", "-", lo=0),
        "repetitions": Key("int", "-", lo=1),
        "noise": Key("float", "N m", lo=0.0),
    }),
}
THESIS_KEYS = ("vaf_pct",)
CLAIM_KEYS = ("vaf_above_95", "initial_torque_held")


# ---- building blocks ------------------------------------------------------------------------------
def synthetic_spec(cfg: Mapping[str, Any], *, noise: float, seed: int):
    """The :class:`~musclesim.wrist.synth.SyntheticSpec` of the scenario."""
    p = cfg["protocol"]
    every = max(1, int(round(1.0 / (p["sample_rate"] * 1e-4))))
    return SyntheticSpec(velocities=tuple(p["velocities"]), initial_torques=tuple(p["initial_torques"]),
                         amplitude=p["amplitude"], onset=p["onset"], duration=p["duration"], sample_every=every,
                         nominal=dict(cfg["subject"]["nominal"]), spread=dict(cfg["subject"]["spread"]),
                         trend=dict(cfg["subject"].get("trend", {})), trend_reference=float(np.mean(p["initial_torques"])),
                         noise=float(noise), angle_per_torque=cfg["noise"]["angle_per_torque"],
                         n_bins=cfg["simulation"]["n_bins"], seed=int(seed))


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
    p = cfg["protocol"]
    seed = int(cfg.get("seed", 0))
    work = Path(work)
    work.mkdir(parents=True, exist_ok=True)
    load_setup(n_bins=cfg["simulation"]["n_bins"])
    nominal = dict(cfg["subject"]["nominal"])
    tasks = {_run_id(v, T): (dict(p), cfg["simulation"]["n_bins"], nominal, v, T)
             for T in p["initial_torques"] for v in p["velocities"]}
    runs, series = [], {}
    with TaskRecord(work / "tasks.jsonl") as record:
        record.bind_config(config_fingerprint({k: list(a) for k, a in tasks.items()}),
                           f"configuration of {Path(cfg['file']).name}")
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
    demo = cfg["demo"]
    if demo["subjects"] > 0:
        spec = synthetic_spec(cfg, noise=demo["noise"], seed=seed)
        truth = draw_subjects(spec, demo["subjects"])
        rows: list[dict[str, Any]] = []
        with get_executor(executor, workers=max(1, workers), address=address) as ex:
            for _, rr in sorted(ex.map(simulate_trial_task, trial_tasks(spec, truth, demo["repetitions"])),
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
    muscles = {"huxley": {"kind": "huxley", **load_setup(n_bins=cfg["simulation"]["n_bins"]).muscle, **nominal}}
    return Outcome(runs=runs, series=series, muscles=muscles, context=context, record=work / "tasks.jsonl")


def _detect(row: Mapping[str, Any], opts) -> float:
    return detect_onset(np.asarray(row["t"]), np.asarray(row["angle"]), baseline_s=opts.baseline)


def recovery(fit: Mapping[str, Any], truth: list[Mapping[str, Any]]) -> dict[str, Any]:
    """Relative errors of the condition means and of the hand parameters against the truth, and the
    coverage of the per-trial +-2 stderr intervals."""
    tr = {t["subject"]: t for t in truth}
    errs: dict[str, list[float]] = {p: [] for p in _HUX}
    hand: dict[str, list[float]] = {p: [] for p in ("m_hand", "k_hand", "b_hand")}
    cover: dict[str, list[bool]] = {p: [] for p in _HUX}
    for s, r in fit["subjects"].items():
        t = tr[s]
        for p in hand:
            hand[p].append(r["hand"][p] / t["hand"][p] - 1.0)
        for c in r["conditions"]:
            for p in _HUX:
                errs[p].append(c[p] / t["conditions"][c["condition"]][p] - 1.0)
        for x in r["trials"]:
            for p in _HUX:
                cover[p].append(abs(x[p] - t["conditions"][x["condition"]][p]) <= 2.0 * x["stderr"][p])
    return {
        "max_abs_rel_error": {p: float(np.max(np.abs(v))) for p, v in {**errs, **hand}.items()},
        "median_abs_rel_error": {p: float(np.median(np.abs(v))) for p, v in {**errs, **hand}.items()},
        "coverage_2se": {p: float(np.mean(v)) for p, v in cover.items()},
        "coverage_2se_all": float(np.mean([b for v in cover.values() for b in v])),
    }


def fit_results(cfg: Mapping[str, Any], fit: Mapping[str, Any], truth: list | None = None, *,
                circular: str | None = None) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """Results and checks of a fit (``musclesim fit`` and the demo). ``circular``: why the recordings
    cannot test the claim (the demo's are made by the fitted model itself): the VAF check is then
    ``inconclusive`` with that reason."""
    g = fit["group"]
    conds = [c for r in fit["subjects"].values() for c in r["conditions"]]
    vafs = [c["vaf"] for c in conds]
    res: dict[str, Any] = {
        "vaf_pct": [g["vaf_pct"]["mean"] - (g["vaf_pct"]["sd"] or 0.0), g["vaf_pct"]["mean"] + (g["vaf_pct"]["sd"] or 0.0)],
        "vaf_mean_pct": g["vaf_pct"]["mean"], "vaf_sd_pct": g["vaf_pct"]["sd"], "vaf_min_condition_pct": min(vafs),
        "n_subjects": len(fit["subjects"]), "n_trials": sum(len(r["trials"]) for r in fit["subjects"].values()),
        "n_skipped": len(fit.get("skipped_trials", [])),
        "hand": g["hand"],
        "trade_offs": fit["identifiability"]["trade_offs"],
        "group_by_torque_velocity": g["by_initial_torque_and_velocity"],
        "fit_wall_seconds": fit["wall_seconds"],
        "fit_wall_seconds_per_subject": {s: r["wall_seconds"] for s, r in fit["subjects"].items()},
        "median_rel_stderr": {p: float(np.median([t["rel_stderr"][p] for r in fit["subjects"].values()
                                                  for t in r["trials"]])) for p in _HUX},
    }
    if truth is not None:
        res["recovery"] = recovery(fit, truth)
    checks = [check(cfg, "vaf_above_95", min(vafs) >= 95.0, "VAF >= 95 % in every subject x condition (mean over "
                    "repetitions)", inconclusive=circular, circular=circular is not None, vaf_min_pct=min(vafs),
                    vaf_mean_pct=g["vaf_pct"]["mean"])]
    return res, checks


def analyse(cfg: Mapping[str, Any], outcome: Outcome) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    runs, series, context = outcome.runs, outcome.series, outcome.context
    p = cfg["protocol"]
    res: dict[str, Any] = {"conditions": []}
    drift = []
    for r in runs:
        if r["kind"] != "nominal":
            continue
        s = series[r["id"]]
        t, tau = s["t_s"], s["torque_Nm"]
        pre = t < p["onset"] - 1e-9
        win = (t >= p["onset"]) & (t <= p["onset"] + cfg["fit"]["window"] + 1e-9)
        d = float(np.max(np.abs(tau[pre] - r["initial_torque"])))
        drift.append(d)
        res["conditions"].append({"velocity": r["velocity"], "initial_torque": r["initial_torque"],
                                  "pre_onset_torque_error_Nm": d, "peak_torque_Nm": float(tau[win].max()),
                                  "torque_at_window_end_Nm": float(tau[win][-1]),
                                  "peak_muscle_force_N": float(s["force_N"][win].max())})
    checks = [check(cfg, "initial_torque_held", max(drift) <= 1e-6,
                    "before the onset the simulated torque stays within 1e-6 N m of the initial torque in every "
                    "condition, with the activation a = tau0 / (r F_max)", max_error_Nm=max(drift))]
    if context.get("fit") is not None:
        fr, fc = fit_results(cfg, context["fit"], context["truth"], circular=(
            "circular: the demo's recordings are made by the fitted model itself (600-bin huxley, the fitted moment "
            "arm, white noise), so a high VAF tests the optimiser, not the model; the test on data from another "
            "model (huxley_thesis with 3000 random bins, a 5 % moment-arm error, sensor bandwidth, pink noise) is "
            "musclesim run wrist_validation (28 min; docs/models.md, its run at [V]'s noise: VAF 97.77 +- 0.61 %, "
            "min 96.87 %)"))
        res.update(fr)
        checks += fc
        res["demo"] = {"subjects": cfg["demo"]["subjects"], "repetitions": cfg["demo"]["repetitions"],
                       "noise_Nm": cfg["demo"]["noise"]}
    return res, checks


# ---- figures ----------------------------------------------------------------------------------------
def _fit_figures(folder: Path, runs: list[Mapping[str, Any]], series, results: Mapping[str, Any], prefix: str,
                 plt) -> list[str]:
    out = []
    fits = [r for r in runs if r.get("kind") == "fit"]
    if not fits:
        return out
    conds = list(dict.fromkeys(r["condition"] for r in fits))
    Ts = sorted({r["initial_torque"] for r in fits if r["initial_torque"] is not None})
    vs = sorted({r["velocity"] for r in fits if r["velocity"] is not None})
    grid = bool(Ts and vs)
    nr, nc = (len(Ts), len(vs)) if grid else (1, len(conds))
    fig, axes = plt.subplots(nr, nc, figsize=(2.6 * nc + 1, 2.2 * nr + 1), squeeze=False, sharex=True)
    for i in range(nr):
        for j in range(nc):
            ax = axes[i][j]
            sel = [r for r in fits if (r["initial_torque"] == Ts[i] and r["velocity"] == vs[j])] if grid else \
                [r for r in fits if r["condition"] == conds[j]]
            if not sel:
                ax.set_visible(False)
                continue
            n = min(series[r["id"]]["t_from_onset_s"].shape[0] for r in sel)
            t = 1e3 * series[sel[0]["id"]]["t_from_onset_s"][:n]
            meas = np.mean([series[r["id"]]["torque_smoothed_Nm"][:n] for r in sel], axis=0)
            fitd = np.mean([series[r["id"]]["torque_fit_Nm"][:n] for r in sel], axis=0)
            ax.plot(t, meas, "k-", lw=1.2, label="measured")
            ax.plot(t, fitd, "r--", lw=1.2, label="fitted")
            ax.set_title(f"{vs[j]:g} rad/s, {Ts[i]:g} N m" if grid else conds[j], fontsize=8)
            ax.tick_params(labelsize=7)
            if i == nr - 1:
                ax.set_xlabel("time from onset (ms)", fontsize=8)
            if j == 0:
                ax.set_ylabel("torque (N m)", fontsize=8)
    axes[0][0].legend(fontsize=7)
    vaf = results.get("vaf_mean_pct")
    fig.suptitle("Measured (solid) and fitted (dashed) wrist torque, mean over subjects and repetitions "
                 f"(cf. [V] Fig. 3); VAF {vaf:.2f} %" if vaf is not None else "", fontsize=9)
    fig.tight_layout()
    name = f"figures/{prefix}fig3_torque_fits.png"
    fig.savefig(folder / name, dpi=100)
    plt.close(fig)
    out.append(name)
    group = results.get("group_by_torque_velocity")
    if grid and group:
        fig, axes = plt.subplots(1, 4, figsize=(14, 3.4))
        for ax, prm, unit, scale in zip(axes, _HUX, ("nm", "1/s", "1/s", "1/s"), (1e9, 1, 1, 1)):
            for T in Ts:
                row = group.get(f"{T:g}", {})
                xs = [v for v in vs if f"{v:g}" in row]
                m = [row[f"{v:g}"][prm]["mean"] * scale for v in xs]
                sd = [(row[f"{v:g}"][prm]["sd"] or 0.0) * scale / max(1, row[f"{v:g}"][prm]["n"]) ** 0.5 for v in xs]
                ax.errorbar(xs, m, yerr=sd, marker="o", ms=4, capsize=2, label=f"{T:g} N m")
            ax.set(title=prm, xlabel="velocity (rad/s)", ylabel=f"{prm} ({unit})")
            ax.grid(alpha=0.3)
        axes[0].legend(fontsize=7, title="initial torque")
        fig.suptitle("Estimated Huxley parameters per velocity and initial torque, mean +- s.e.m. over subjects "
                     "(cf. [V] Fig. 4)", fontsize=9)
        fig.tight_layout()
        name = f"figures/{prefix}fig4_parameters.png"
        fig.savefig(folder / name, dpi=100)
        plt.close(fig)
        out.append(name)
    return out


def figures(folder: Path, summary: Mapping[str, Any], series: Mapping[str, Mapping[str, np.ndarray]]) -> list[str]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder = Path(folder)
    (folder / "figures").mkdir(exist_ok=True)
    runs = summary["runs"]
    results = dict(summary["results"])
    out = []
    nom = [r for r in runs if r.get("kind") == "nominal"]
    if nom:
        Ts = sorted({r["initial_torque"] for r in nom})
        fig, axes = plt.subplots(1, len(Ts), figsize=(4.2 * len(Ts), 3.6), squeeze=False, sharey=True)
        cmap = plt.get_cmap("viridis")
        vs = sorted({r["velocity"] for r in nom})
        onset = summary["parameters"]["config"]["protocol"]["onset"]
        for ax, T in zip(axes[0], Ts):
            for r in sorted((r for r in nom if r["initial_torque"] == T), key=lambda r: r["velocity"]):
                s = series[r["id"]]
                c = cmap(vs.index(r["velocity"]) / max(1, len(vs) - 1))
                ax.plot(1e3 * (s["t_s"] - onset), s["torque_Nm"], color=c, lw=1, label=f"{r['velocity']:g} rad/s")
            ax.axvspan(0, 60, color="0.9", zorder=0)
            ax.set(title=f"initial torque {T:g} N m", xlabel="time from onset (ms)")
            ax.grid(alpha=0.3)
        axes[0][0].set_ylabel("interaction torque (N m)")
        axes[0][0].legend(fontsize=7)
        fig.suptitle("Nominal subject, MuJoCo wrist model: torque response to 0.15 rad ramp-and-hold extension "
                     "(shaded: the 60 ms fit window)", fontsize=9)
        fig.tight_layout()
        fig.savefig(folder / "figures/wrist_nominal_responses.png", dpi=100)
        plt.close(fig)
        out.append("figures/wrist_nominal_responses.png")
    out += _fit_figures(folder, runs, series, results, "" if summary.get("kind") == "fit" else "demo_", plt)
    return out


def notes(summary: Mapping[str, Any]) -> str:
    r = summary["results"]
    lines = []
    if "vaf_mean_pct" in r:
        lines.append(f"Fit: {r['n_subjects']} subject(s), {r['n_trials']} trial(s), {r.get('n_skipped', 0)} skipped; "
                     f"VAF {r['vaf_mean_pct']:.2f} +- {r['vaf_sd_pct'] or 0:.2f} % (min condition "
                     f"{r['vaf_min_condition_pct']:.2f} %), [V]: 96.8 +- 1.2 %. Fit wall time "
                     f"{r['fit_wall_seconds']:.1f} s.")
        if r.get("trade_offs"):
            pairs = ", ".join(f"{p['pair'][0]}-{p['pair'][1]} ({p['mean_correlation']:+.2f})" for p in r["trade_offs"])
            lines.append(f"Parameters that trade off (mean |correlation| > 0.9 over fits): {pairs}.")
        if "median_rel_stderr" in r:
            se = r["median_rel_stderr"]
            loose = [p for p, v in se.items() if v > 0.5]
            lines.append("Median relative standard error per trial fit (Newey-West): "
                         + ", ".join(f"{p} {100 * v:.3g} %" for p, v in se.items())
                         + (f"; {', '.join(loose)} not determined by these data (> 50 %)." if loose else "."))
        if "recovery" in r:
            rec = r["recovery"]
            errs = ", ".join(f"{p} {100 * v:.2g} %" for p, v in rec["max_abs_rel_error"].items())
            lines.append(f"Recovery against the synthetic truth (max |relative error| of condition means): {errs}; "
                         f"coverage of +-2 stderr: {100 * rec['coverage_2se_all']:.0f} %. These recordings come from "
                         "the fitted model itself; `musclesim run wrist_validation` fits data from another model "
                         "(recovery per noise level and condition, profile-likelihood intervals).")
    return " ".join(lines)
