"""Experiments 2a and 2b (thesis 2.4, 3.2, Figs. 3.5/3.6, table A.3): the least symmetric
co-contraction that keeps an upright arm holding a ball stable, with no feedback.

(Size, ~540 lines: schema, one simulation, the resumable search driver, analysis and figures of one
protocol; the search itself is the state machine of :mod:`.stability`.)

One module serves both scenarios (``scenarios/exp2a.toml``: 1-DoF arm, two muscles;
``scenarios/exp2b.toml``: 2-DoF arm, six muscles); everything that differs is in the TOML.

Per (model, stiffness region) a :class:`~.stability.ThresholdSearch` looks for the least excitation
in [0, 1] that passes the criterion of :mod:`.stability`. Each simulation (:func:`simulate_task`):
the arm starts upright at rest with every muscle at its passive isometric equilibrium, all muscles
get the same excitation from ``excitation.t_on``, the joint named in ``[perturbation]`` gets an
angular-velocity kick at ``perturbation.time``, and the run goes to ``stability.t_end`` unless the
ball falls first. Searches run in parallel through :mod:`musclesim.executor`, every verdict is
recorded as it finishes (resumable). After the searches, the run at each threshold is simulated
once more with its series saved (the example time series of the figures).

The protocol contract (:mod:`.protocol`): :func:`run` drives the searches, then :func:`analyse`.
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from musclesim.executor import TaskRecord, config_fingerprint, get_executor
from musclesim.io import UserError, read_series, write_series
from musclesim.muscles import HuxleyThesisParams, create
from musclesim.progress import bar
from musclesim.sim import Event, Simulation, rollout

from .base import N_BINS, N_BINS_THESIS, agrees, bin_override, check, passive_start, save_figure
from .config import ArrayOfTables, Key, ScenarioError, Table
from .stability import Criterion, SearchSpec, SimulationLimit, ThresholdSearch, classify, drive, exc_key, fell
from .overrides import merge_spec
from .protocol import Outcome, RunOptions
from . import srs_compare
from .variants import VARIANTS, published

__all__ = ["SCHEMA", "THESIS_KEYS", "CLAIM_KEYS", "REGION_IDS", "run", "analyse", "figures", "notes",
           "simulate_task", "simulate_series", "task_args", "criterion", "search_spec"]

REGION_IDS = ("high_positive", "medium_positive", "low_positive", "low_negative", "high_negative")
GROUPS = ("long", "short")
HILL = ("hill_expanded", "hill_simple", "hill_expanded_nofv")

_LENGTHS = Table({"l_ce_opt": Key("float", "m", lo=0.0, lo_open=True, doc="optimal CE length"),
                  "l_ce0": Key("float", "m", lo=0.0, lo_open=True, doc="passive CE length at the start")},
                 required=False)

SCHEMA: dict[str, Any] = {
    "arm": Table({
        "model": Key("str", doc="shipped MJCF model (musclesim.sim.Simulation.load)"),
        "ball_site": Key("str", doc="site whose distance from its start position is the ball's deviation"),
        "limb_joints": Key("strs", min_len=1,
                           doc="hinges whose qpos sum to the absolute angle of the ball-carrying limb"),
    }),
    "muscles": Table({
        "long": Key("strs", required=False, doc="muscles that take the long-muscle lengths of table A.3"),
        "short": Key("strs", required=False, doc="muscles that take the short-muscle lengths of table A.3"),
        "se_slack_ratio": Key("float", "-", lo=0.0, lo_open=True, doc="l_se_slack / l_ce_opt (table A.1)"),
    }),
    "simulation": Table({
        "n_bins": N_BINS,
        "n_bins_thesis": N_BINS_THESIS,
    }),
    "excitation": Table({"t_on": Key("float", "s", lo=0.0, doc="symmetric excitation starts")}),
    "perturbation": Table({
        "time": Key("float", "s", lo=0.0),
        "joint": Key("str", doc="hinge that gets the kick"),
        "dqvel": Key("float", "rad/s", doc="added to the hinge's angular velocity"),
    }),
    "stability": Table({
        "t_end": Key("float", "s", lo=0.0, lo_open=True, hi=120.0),
        "band": Key("float", "m", lo=0.0, lo_open=True),
        "window": Key("float", "s", lo=0.0, lo_open=True),
        "outward_velocity_tol": Key("float", "rad/s", lo=0.0),
        "fall_distance": Key("float", "m", lo=0.0, lo_open=True),
        "check_every": Key("float", "s", lo=0.0, lo_open=True),
    }),
    "search": Table({
        "coarse": Key("floats", "-", lo=0.0, hi=1.0, min_len=1),
        "tolerance": Key("float", "-", lo=1e-6, hi=1.0),  # task keys resolve 1e-9 (stability.exc_key)
        "probes_above": Key("floats", "-", lo=0.0, lo_open=True, required=False),
        "probes_below": Key("floats", "-", lo=0.0, lo_open=True, required=False),
    }),
    "linear": Table({
        "horizon": Key("float", "s", lo=0.0, lo_open=True, hi=30.0, doc="length of each kicked run"),
        "sample": Key("float", "s", lo=0.0, lo_open=True, doc="interval of the response samples"),
        "kick": Key("float", "rad/s", lo=0.0, lo_open=True, doc="angular-velocity kick of the impulse response"),
        "max_order": Key("int", "-", lo=2, hi=64, required=False, doc="most modes ERA keeps"),
        "growth_tol": Key("float", "1/s", lo=0.0, required=False,
                          doc="a slowest mode with real part above -growth_tol is not stable"),
    }, required=False, doc="linear stability of the upright equilibrium (linear_stability.py)"),
    "regions": ArrayOfTables(Table({
        "id": Key("str", choices=REGION_IDS),
        "label": Key("str"),
        "long": _LENGTHS,
        "short": _LENGTHS,
    }), min_len=1),
    "analysis": Table({
        "expected_stable": Table({m: Key("strs", choices=REGION_IDS, required=False) for m in VARIANTS},
                                 doc="regions where the thesis reports stabilisation, per model"),
        "more_positive_strict": Key("bool", doc="true: 'lower' excitation in more positive regions; false: "
                                                "'equal or lower'"),
        "example_region": Key("str", choices=REGION_IDS, doc="region of the example time-series figure"),
        "sawtooth": Table({
            "bins": Key("floats", "-", lo=60, hi=60000, min_len=1, doc="huxley_thesis bin counts of the staircase"),
            "seeds": Key("floats", "-", lo=0, min_len=1, doc="seeds of their random positions"),
        }, required=False, doc="huxley_thesis's static force vs length at its operating point (sawtooth.py)"),
    }),
    "output": Table({"stride": Key("int", "-", lo=1, doc="example series: every stride-th step")}),
}


def _pct_keys() -> tuple[str, ...]:
    keys = []
    for r in REGION_IDS:
        for m in HILL:
            keys.append(f"huxley_less_than_{m}_{r}_pct")
    for m in VARIANTS:
        for r in REGION_IDS[1:]:
            keys.append(f"{m}_more_{r}_vs_high_positive_pct")
    return tuple(keys)


THESIS_KEYS = _pct_keys()
CLAIM_KEYS = ("huxley_lower_than_hill", "huxley_stabilises_all", "hill_expanded_stable_regions",
              "hill_simple_stable_regions", "more_positive_needs_less", "published_percentages")


# ---- configuration pieces -------------------------------------------------------------------------
def criterion(cfg: Mapping[str, Any]) -> Criterion:
    """The stability criterion of the scenario's ``[stability]`` table."""
    return Criterion(**cfg["stability"])


def search_spec(cfg: Mapping[str, Any]) -> SearchSpec:
    """The threshold search of the scenario's ``[search]`` table (a bad value is a :class:`~musclesim.io.UserError` naming it)."""
    s = cfg["search"]
    try:
        return SearchSpec(coarse=tuple(s["coarse"]), tolerance=s["tolerance"],
                          probes_above=tuple(s.get("probes_above", (1.0, 2.0))),
                          probes_below=tuple(s.get("probes_below", (1.0,))))
    except ValueError as exc:
        raise ScenarioError(f"{cfg['file']}: {exc}") from None


def _groups(cfg: Mapping[str, Any]) -> dict[str, list[str]]:
    return {g: cfg["muscles"][g] for g in GROUPS if g in cfg["muscles"]}


def region_overrides(cfg: Mapping[str, Any], region: Mapping[str, Any], variant: str) -> dict[str, dict[str, Any]]:
    """Per-muscle overrides for ``Simulation.load``: the region's l_ce_opt; a tendon slack of
    ``se_slack_ratio * l_ce_opt`` (table A.1); ``l_rest`` (the MTC length in the start pose) =
    l_ce0 + l_se_slack, so that the passive CE starts at the region's l_ce0 (table A.3;
    :func:`.base.passive_start`); Hill_simple's
    rigid tendon l_t = l_se_slack; Huxley's bin count; the variant's fixed options."""
    var = VARIANTS[variant]
    over: dict[str, dict[str, Any]] = {}
    for g, names in _groups(cfg).items():
        if g not in region:
            raise ScenarioError(f"{cfg['file']}: region {region['id']!r} has no '{g}' lengths, but muscles.{g} "
                                f"names {', '.join(names)}")
        l_opt, l0 = region[g]["l_ce_opt"], region[g]["l_ce0"]
        l_rest, slack = passive_start(l0, tendon=cfg["muscles"]["se_slack_ratio"] * l_opt,
                                      what=f"region {region['id']!r}, {g}")
        p = {"l_ce_opt": l_opt, "l_se_slack": slack, "l_t": slack, "l_rest": l_rest, **var.options}
        p.update(bin_override(cfg, var.kind))
        for n in names:
            over[n] = dict(p)
    # musclesim run --set spec.MUSCLE.PARAM=VALUE on top, then an ensemble variant's draw
    return merge_spec(over, cfg, kind=var.kind, model=cfg["arm"]["model"])


def preflight(cfg: Mapping[str, Any], variants: list[str]) -> None:
    """Before any simulation (:func:`.protocol.preflight`): the joints and the site the scenario
    names exist in its model, and every region's muscles bind on it for every variant (a bad
    ``--set spec`` value or a rest length at or below the tendon's is refused here, naming the
    region, the model and the muscle, not in a worker after the searches started)."""
    where = cfg["file"]
    t_end = cfg["stability"]["t_end"]
    for key, t in (("excitation.t_on", cfg["excitation"]["t_on"]), ("perturbation.time", cfg["perturbation"]["time"])):
        if t >= t_end:
            raise ScenarioError(f"{where}: key '{key}' = {t!r} s: at or after the end of every simulation "
                                f"(stability.t_end = {t_end:g} s); lower it or raise stability.t_end")
    for v in variants:
        for region in cfg["regions"]:
            try:
                sim = Simulation.load(cfg["arm"]["model"], kind=VARIANTS[v].kind,
                                      overrides=region_overrides(cfg, region, v), activation=0.0)
            except UserError as exc:
                raise ScenarioError(f"{where}: region {region['id']!r}, model {v}: {exc}") from None
    m = sim.model
    joints = [m.joint(i).name for i in range(m.njnt)]
    for key, name in [("perturbation.joint", cfg["perturbation"]["joint"])] + \
                     [(f"arm.limb_joints[{i}]", j) for i, j in enumerate(cfg["arm"]["limb_joints"])]:
        if name not in joints:
            raise ScenarioError(f"{where}: key '{key}' = {name!r}: model {cfg['arm']['model']!r} has no such joint; "
                                f"its joints: {', '.join(joints)}")
    sites = list(sim.muscles.spec.record_sites)
    if cfg["arm"]["ball_site"] not in sites:
        raise ScenarioError(f"{where}: key 'arm.ball_site' = {cfg['arm']['ball_site']!r}: model "
                            f"{cfg['arm']['model']!r} records no such site; its recorded sites: {', '.join(sites)}")


def task_args(cfg: Mapping[str, Any], variant: str, region_id: str, e: float) -> dict[str, Any]:
    """Arguments of :func:`simulate_task` for one excitation (plain, picklable, JSON-able)."""
    region = next(r for r in cfg["regions"] if r["id"] == region_id)
    return {"model": cfg["arm"]["model"], "kind": VARIANTS[variant].kind,
            "overrides": region_overrides(cfg, region, variant), "excitation": float(e),
            "t_on": cfg["excitation"]["t_on"], "perturbation": dict(cfg["perturbation"]),
            "ball_site": cfg["arm"]["ball_site"], "limb_joints": list(cfg["arm"]["limb_joints"]),
            "criterion": dict(cfg["stability"])}


# ---- one simulation ---------------------------------------------------------------------------------
def kick_event(pert: Mapping[str, Any]) -> Event:
    """The protocol's kick (``[perturbation]``: ``dqvel`` on ``joint`` at ``time``), which is also the
    stretch onset of a hill_srs element (De Groote's fixed reference; docs/models.md, "hill_srs")."""
    return Event(float(pert["time"]), dqvel={pert["joint"]: float(pert["dqvel"])}, srs_onset=True)


def _simulate(args: Mapping[str, Any], keep: bool) -> tuple[dict[str, Any], dict[str, np.ndarray] | None]:
    wall0 = time.perf_counter()
    crit = Criterion(**args["criterion"])
    sim = Simulation.load(args["model"], kind=args["kind"], overrides=args["overrides"], activation=0.0)
    try:
        dt = float(sim.model.opt.timestep)
        e, t_on = float(args["excitation"]), float(args["t_on"])
        pert = args["perturbation"]
        sched = lambda t: e * (t >= t_on - 0.5 * dt)  # noqa: E731 -- vectorised schedule of time
        bounds = [0.0, float(pert["time"])]
        while bounds[-1] < crit.t_end - 0.5 * dt:
            bounds.append(min(bounds[-1] + crit.check_every, crit.t_end))
        chunks: list[Any] = []
        neutral = None
        for i in range(1, len(bounds)):
            ev = [kick_event(pert)] if i == 1 else []
            rec = rollout(sim, bounds[i] - bounds[i - 1], excitation=sched, events=ev)
            ball = rec.sites[args["ball_site"]]
            limb = sum(rec.joint(j)[0] for j in args["limb_joints"])
            if neutral is None:
                neutral = (ball[0].copy(), float(limb[0]))
            sl = slice(0, None) if i == 1 else slice(1, None)  # sample 0 repeats the previous chunk's last
            dev = np.linalg.norm(ball[sl] - neutral[0], axis=1)
            chunks.append((rec, sl, dev, limb[sl] - neutral[1]))
            if fell(dev, crit):
                break
        t = np.concatenate([c[0].t[c[1]] for c in chunks])
        dev = np.concatenate([c[2] for c in chunks])
        ldev = np.concatenate([c[3] for c in chunks])
        verdict = classify(t, dev, ldev, crit)
        verdict["excitation"] = e
        verdict["simulated_s"] = float(t[-1])
        verdict["wall_s"] = time.perf_counter() - wall0
        cols = None
        if keep:
            stride = int(args.get("stride", 1))
            cat = lambda f: np.concatenate([f(c[0])[c[1]] for c in chunks])  # noqa: E731
            ball = cat(lambda r: r.sites[args["ball_site"]])
            idx = np.arange(0, t.size, stride)
            if idx[-1] != t.size - 1:
                idx = np.append(idx, t.size - 1)
            cols = {"t_s": t[idx], "limb_angle_dev_rad": ldev[idx], "ball_dev_m": dev[idx],
                    "ball_x_m": ball[idx, 0], "ball_z_m": ball[idx, 2]}
            for k, name in enumerate(chunks[0][0].muscle_names):
                cols[f"force_{name}_N"] = cat(lambda r: r.force[:, k])[idx]
                cols[f"act_{name}"] = cat(lambda r: r.activation[:, k])[idx]
                cols[f"l_ce_{name}_m"] = cat(lambda r: r.l_ce[:, k])[idx]
        return verdict, cols
    finally:
        sim.close()


def simulate_task(args: Mapping[str, Any]) -> dict[str, Any]:
    """One stability run (module-level task for the executor): JSON-able verdict of
    :func:`.stability.classify` plus ``excitation``, ``simulated_s`` and ``wall_s``."""
    return _simulate(args, keep=False)[0]


def simulate_series(args: Mapping[str, Any]) -> dict[str, Any]:
    """The same run with its series written to ``args['series_path']`` (CSV, every
    ``args['stride']``-th step); returns the verdict. Used for the example runs at the thresholds."""

    verdict, cols = _simulate(args, keep=True)
    path = Path(args["series_path"])
    path.parent.mkdir(parents=True, exist_ok=True)
    write_series(path, cols)
    return verdict


# ---- the protocol hook ------------------------------------------------------------------------------
def fingerprint(cfg: Mapping[str, Any]) -> str:
    """Hash of everything that decides a simulation's verdict (not models, thesis values, claims)."""

    keys = ("arm", "muscles", "simulation", "excitation", "perturbation", "stability", "search", "regions", "linear")
    return config_fingerprint({k: cfg[k] for k in keys if k in cfg})


def _region_ids(cfg: Mapping[str, Any]) -> list[str]:
    return [r["id"] for r in cfg["regions"]]


#: what every recorded simulation's result holds (the task record is checked line by line on --resume)
RECORD_SCHEMA = {"stable": bool, "simulated_s": float, "wall_s": float}


def run(cfg: Mapping[str, Any], variants: list[str], opts: RunOptions) -> Outcome:
    """Run every (model, region) search, then the example runs; the outcome's ``runs`` describe the
    saved example series, ``muscles`` the parameters per variant and ``context`` the search outcomes
    (for :func:`analyse`).

    ``opts.work`` holds the task record (``tasks.jsonl``) and the example series while the run is in
    progress; a run stopped for any reason resumes from it."""
    work, workers, max_sims, progress = opts.work, opts.workers, opts.max_sims, opts.progress
    executor, address = opts.executor, opts.address
    try:
        criterion(cfg)  # validate before anything runs
    except ValueError as exc:
        raise ScenarioError(f"{cfg['file']}: {exc}") from None
    spec = search_spec(cfg)
    ids = _region_ids(cfg)
    if len(set(ids)) != len(ids):
        raise ScenarioError(f"{cfg['file']}: regions: each id may appear once (got {', '.join(ids)})")
    work = Path(work)
    work.mkdir(parents=True, exist_ok=True)
    fp = fingerprint(cfg)
    t0 = time.perf_counter()
    record = TaskRecord(work / "tasks.jsonl", schema=RECORD_SCHEMA)
    try:
        record.bind_config(fp, f"configuration of {Path(cfg['file']).name}")
        n_before = len(record)
        searches = {f"{m}/{r}": ThresholdSearch(spec) for m in variants for r in ids}
        stats = {"sims": 0, "reused": 0, "simulated_s": 0.0, "wall_s": 0.0}

        with bar(total=0, desc=Path(cfg["file"]).stem, unit="sim", enabled=progress) as pbar:
            def on_result(key: str, res: Mapping[str, Any], reused: bool) -> None:
                stats["reused" if reused else "sims"] += 1
                if not reused:
                    stats["simulated_s"] += res["simulated_s"]
                    stats["wall_s"] += res["wall_s"]
                    pbar.update(1)
                    pbar.set_postfix_str(key, refresh=False)

            def make(sk: str, e: float) -> dict[str, Any]:
                m, r = sk.split("/")
                return task_args(cfg, m, r, e)

            with get_executor(executor, workers=workers, address=address) as ex:
                drive(searches, make, simulate_task, ex, record, max_new=max_sims, on_result=on_result)
                outcomes = {sk: s.result() for sk, s in searches.items()}
                # example runs at each threshold, series kept (recorded too: resumable)
                ex_tasks, ex_ids = {}, {}
                for sk, res in outcomes.items():
                    if res["min_excitation"] is None:
                        continue
                    rid = sk.replace("/", "_")
                    key = f"example/{sk}/{exc_key(res['min_excitation'])}"
                    path = work / "series" / f"{rid}.csv"
                    ex_ids[key] = (sk, rid)
                    if key in record and path.is_file():
                        continue
                    a = task_args(cfg, *sk.split("/"), res["min_excitation"])
                    a["series_path"] = str(path)
                    a["stride"] = cfg["output"]["stride"]
                    ex_tasks[key] = a
                limit = SimulationLimit(f"stopped after {max_sims} new simulations (limit {max_sims}); "
                                        f"every finished one is recorded, resume with --resume")
                if ex_tasks and max_sims is not None and stats["sims"] >= max_sims:
                    raise limit
                for key, verdict in ex.map(simulate_series, ex_tasks):
                    record.add(key, verdict)
                    stats["sims"] += 1
                    stats["simulated_s"] += verdict["simulated_s"]
                    stats["wall_s"] += verdict["wall_s"]
                    pbar.update(1)
                    if max_sims is not None and stats["sims"] >= max_sims and \
                            not all(k in record for k in ex_tasks):
                        raise limit
                linear = _linear_searches(cfg, outcomes, ex, record, stats, max_sims, pbar)
        runs, series = [], {}
        for key, (sk, rid) in ex_ids.items():
            m, r = sk.split("/")
            v = record.done[key]
            series[rid] = read_series(work / "series" / f"{rid}.csv")
            runs.append({"id": rid, "model": m, "region": r, "file": f"series/{rid}.csv",
                         "excitation": outcomes[sk]["min_excitation"], "stable": v["stable"],
                         "n_samples": int(series[rid]["t_s"].shape[0])})
        muscles = {}
        for m in variants:
            ov = region_overrides(cfg, cfg["regions"][0], m)
            first = next(iter(ov.values()))
            p = {k: v for k, v in first.items() if k != "l_rest"}
            mus = create(VARIANTS[m].kind, **p)
            muscles[m] = {"kind": mus.kind, "region": cfg["regions"][0]["id"], **dataclasses.asdict(mus.params),
                          "note": "parameters of the first muscle in the first region; per-muscle values "
                                  "(f_max, fl_width, lengths) come from the model's .muscles.toml and the region"}
        verdicts = {sk: {exc_key(e): record.done[f"{sk}/{exc_key(e)}"] for e, _ in res["evaluated"]
                         if f"{sk}/{exc_key(e)}" in record.done} for sk, res in outcomes.items()}
        context = {"searches": outcomes, "verdicts": verdicts, "linear": linear, "variants": list(variants), "regions": ids,
                   "simulations_run": stats["sims"], "simulations_reused": stats["reused"],
                   "simulated_seconds": stats["simulated_s"], "worker_wall_seconds": stats["wall_s"],
                   "wall_seconds": time.perf_counter() - t0, "workers": workers, "fingerprint": fp,
                   "record_lines_before": n_before}
        return Outcome(runs=runs, series=series, muscles=muscles, context=context, record=record.path)
    finally:
        record.close()


def linear_spec(cfg: Mapping[str, Any]) -> dict[str, Any] | None:
    """The ``[linear]`` table as :class:`.linear_stability.LinearSpec` fields (None: not run)."""
    if "linear" not in cfg:
        return None
    from .linear_stability import LinearSpec
    try:
        return dataclasses.asdict(LinearSpec(**cfg["linear"]))
    except ValueError as exc:
        raise ScenarioError(f"{cfg['file']}: {exc}") from None


def _linear_searches(cfg: Mapping[str, Any], outcomes: Mapping[str, Mapping[str, Any]], ex: Any, record: Any,
                     stats: dict[str, Any], max_sims: int | None, pbar: Any) -> dict[str, Any] | None:
    """Per (model, region) the least linearly stable excitation (:class:`.linear_stability.LinearSearch`
    from the simulation's threshold, or 1 where there is none; first guess the static bound), every
    evaluation recorded as ``linear/<model>/<region>/<e>`` (resumable)."""
    spec = linear_spec(cfg)
    if spec is None:
        return None
    from .linear_stability import LinearSearch, evaluate
    from .stability_bound import Arm, least_activation

    tol = float(cfg["search"]["tolerance"])
    searches, bounds = {}, {}
    for sk, res in outcomes.items():
        m, r = sk.split("/")
        a = task_args(cfg, m, r, 0.0)
        js = Arm(a["model"], a["kind"], a["overrides"]).stiffness
        b = least_activation(lambda e: js(e)["lambda_min"])
        bounds[sk] = b
        start = res["min_excitation"] if res["min_excitation"] is not None else 1.0
        searches[sk] = LinearSearch(start, tol, guess=None if b is None else min(1.0, b + 0.5 * tol))

    def make(sk: str, e: float) -> dict[str, Any]:
        a = task_args(cfg, *sk.split("/"), e)
        a.update(linear=spec, kick_joints=[cfg["perturbation"]["joint"]])
        return a

    while True:
        batch, where = {}, {}
        for sk, s in searches.items():
            for e in s.pending():
                key = f"linear/{sk}/{exc_key(e)}"
                if key in record:
                    s.tell(e, record.done[key])
                    continue
                batch[key], where[key] = make(sk, e), (sk, e)
        if not batch:
            if all(s.done for s in searches.values()):
                break
            continue
        for key, res in ex.map(evaluate, batch):
            record.add(key, res)
            stats["sims"] += 1
            stats["simulated_s"] += res["simulated_s"]
            stats["wall_s"] += res["wall_s"]
            pbar.update(1)
            searches[where[key][0]].tell(where[key][1], res)
            if max_sims is not None and stats["sims"] >= max_sims:
                raise SimulationLimit(f"stopped after {stats['sims']} new simulations (limit {max_sims}); "
                                      f"every finished one is recorded, resume with --resume")
    return {sk: {**s.result(), "static_bound": bounds[sk]} for sk, s in searches.items()}


def stable_thresholds(mx: Mapping[str, Mapping[str, float | None]], linear: Mapping[str, Any], t_end: float
                      ) -> tuple[dict[str, dict[str, float | None]], dict[str, dict[str, dict[str, Any]]]]:
    """The published threshold per (model, region) and why: the least excitation at which the
    linearised system is stable *and* the simulation passes the criterion (the simulation's searches
    are monotone above their threshold, checked by their probes): ``max(simulation, linear)``, None
    where either is none <= 1. Returns ``(stable_threshold, verdict)``; ``verdict[m][r]`` has
    ``agreement`` (``agree`` | ``false_positive``: the simulation passes where the linear system
    diverges, a horizon effect | ``slow_decay``: the linear system is stable below the simulation's
    threshold, which the criterion does not see settle in time | ``none``), the linear verdict at the
    simulation's threshold (or at 1) and ``text``."""
    from .linear_stability import describe

    st: dict[str, dict[str, float | None]] = {}
    ver: dict[str, dict[str, dict[str, Any]]] = {}
    for m, row in mx.items():
        st[m], ver[m] = {}, {}
        for r, e_sim in row.items():
            lin = linear[f"{m}/{r}"]
            ev = dict(lin["evaluated"])
            e_lin = lin["linear_threshold"]
            at = ev.get(round(e_sim, 9)) if e_sim is not None else ev.get(1.0)
            if e_sim is None:
                thr = None
                kind = "none" if e_lin is None else "slow_decay"
            elif e_lin is None:
                thr, kind = None, "false_positive"
            elif e_lin > e_sim:
                thr, kind = e_lin, "false_positive"
            else:
                thr, kind = e_sim, "agree"
            where = "1" if e_sim is None else f"{e_sim:.4g}"
            phrase = describe(at) if at else "not evaluated"
            if kind == "false_positive":
                efold = at.get("efold_s") if at else None
                text = (f"the simulation's threshold {e_sim:.4g} is a false positive: at u = {e_sim:.4g} the linearised "
                        f"system is {phrase}" + (f": the {t_end:g} s criterion cannot see it" if efold else "")
                        + ("; no excitation <= 1 is linearly stable" if e_lin is None else
                           f"; linearly stable from {e_lin:.4g}, which the published comparisons use"))
            elif kind == "slow_decay":
                text = (f"linearly stable from {e_lin:.4g} but the simulation passes nowhere <= 1 (at u = 1 "
                        f"{phrase}): too slow to settle within the criterion's horizon")
            elif kind == "agree":
                text = f"the simulation and the linearised system agree (at u = {where}: {phrase})"
            else:
                text = f"neither the simulation nor the linearised system is stable at u <= 1 (at u = 1: {phrase})"
            st[m][r] = thr
            ver[m][r] = {"agreement": kind, "simulation": e_sim, "linear": e_lin, "at": where,
                         "linear_at": at, "text": text}
    return st, ver


# ---- analysis ---------------------------------------------------------------------------------------
def _pct_less(h: float | None, m: float | None) -> float | None:
    if h is None or m is None or m == 0:
        return None
    return 100.0 * (m - h) / m


def _pct_more(x: float | None, ref: float | None) -> float | None:
    if x is None or ref is None or ref == 0:
        return None
    return 100.0 * (x - ref) / ref


def analyse(cfg: Mapping[str, Any], outcome: Outcome) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    context = outcome.context
    out = context["searches"]
    models, regions = context["variants"], context["regions"]
    mx = {m: {r: out[f"{m}/{r}"]["min_excitation"] for r in regions} for m in models}
    res: dict[str, Any] = {
        "min_excitation": mx,
        "bracket": {m: {r: out[f"{m}/{r}"]["bracket"] for r in regions} for m in models},
        "monotone": {m: {r: out[f"{m}/{r}"]["monotone"] for r in regions} for m in models},
        "monotone_violations": {f"{m}/{r}": out[f"{m}/{r}"]["violations"] for m in models for r in regions
                                if not out[f"{m}/{r}"]["monotone"]},
        "evaluated": {m: {r: out[f"{m}/{r}"]["evaluated"] for r in regions} for m in models},
        "thesis_stabilises": {m: {r: r in cfg["analysis"]["expected_stable"].get(m, []) for r in regions}
                              for m in models if m in cfg["analysis"]["expected_stable"]},
        "tolerance": cfg["search"]["tolerance"],
        "simulations_run": context["simulations_run"],
        "simulations_reused": context["simulations_reused"],
        "simulated_seconds": context["simulated_seconds"],
        "worker_wall_seconds": context["worker_wall_seconds"],
        "search_wall_seconds": context["wall_seconds"],
        "workers": context["workers"],
    }
    # the horizon-independent verdict (linear_stability.py): the threshold the published checks use
    pub = mx
    if context.get("linear"):
        st, ver = stable_thresholds(mx, context["linear"], float(cfg["stability"]["t_end"]))
        res["stable_threshold"] = st
        res["stability_verdict"] = ver
        res["linear_stability"] = context["linear"]
        res["linear_spec"] = linear_spec(cfg)
        pub = st
    res["published_threshold"] = "stable_threshold" if pub is not mx else "min_excitation"
    res["t_end_s"] = float(cfg["stability"]["t_end"])
    # the static-stiffness bound beside each threshold (stability_bound.py)
    from .stability_bound import compare
    res.update(compare(cfg, models, regions, out, context.get("verdicts", {}), task_args=task_args))
    # the bound's "stable below the bound" explanations, with the linear verdict's number: a horizon
    # effect where it is a false positive, else (linearly stable too) what the bound leaves out
    from .stability_bound import why as bound_why
    for m, row in res.get("stability_verdict", {}).items():
        for r, v in row.items():
            d = res["stability_bound_detail"].get(m, {}).get(r)
            if d is None or not d.get("why"):
                continue
            if v["agreement"] == "false_positive":
                d["why"] += f"; linear verdict: {v['text']}"
            elif v["agreement"] == "agree" and any(x["stable"] for x in d.get("contradicting_runs", [])):
                d["why"] = bound_why(d, cfg["stability"], linear=v)
    # how the seeds' gap choices move that bound (gap_sensitivity.py)
    from .gap_sensitivity import sensitivity
    res["gap_sensitivity"] = sensitivity(cfg, models, regions, task_args=task_args)
    ws = context["worker_wall_seconds"]
    res["sim_seconds_per_wall_second_per_worker"] = context["simulated_seconds"] / ws if ws > 0 else None
    # percentages the thesis quotes (every pair we can compute; the TOML picks the published ones)
    for r in regions:
        for m in HILL:
            for hx in ("huxley", "huxley_thesis"):
                if hx in models and m in models:
                    res[f"{hx}_less_than_{m}_{r}_pct"] = _pct_less(pub[hx][r], pub[m][r])
    res["augmented_vs_intrinsic"] = srs_compare.exp2(res)  # hill_srs beside Huxley (None without it)
    res["huxley_thesis_sawtooth"] = _sawtooth(cfg, res, regions) if "huxley_thesis" in models else None
    if "huxley_thesis" in models:  # how long its runs survived (2b: the excitation onset is what they fail)
        stops = [v.get("t_stop_s") for k, per in context.get("verdicts", {}).items() if k.startswith("huxley_thesis/")
                 for v in per.values() if v.get("reason") == "fell"]
        n_all = sum(len(per) for k, per in context.get("verdicts", {}).items() if k.startswith("huxley_thesis/"))
        res["huxley_thesis_falls"] = {"fell": len(stops), "runs": n_all,
                                      "latest_fall_s": max(stops) if stops else None,
                                      "excitation_onset_s": float(cfg["excitation"]["t_on"])}
    models = published(models)  # the checks: the thesis's models only (a control runs beside them)
    if "high_positive" in regions:
        for m in models:
            for r in regions:
                if r != "high_positive":
                    res[f"{m}_more_{r}_vs_high_positive_pct"] = _pct_more(pub[m][r], pub[m]["high_positive"])

    checks = []
    claims = cfg["claims"]
    thr_name = ("thresholds: the linear-and-simulation stable_threshold (the simulation's min_excitation where "
                "it is not a false positive)" if pub is not mx else "thresholds: the simulation's min_excitation")
    hills = [m for m in models if m in HILL]
    if "huxley_lower_than_hill" in claims and "huxley" in models and hills:
        pairs = {f"{m}/{r}": [pub["huxley"][r], pub[m][r]] for m in hills for r in regions if pub[m][r] is not None}
        holds = bool(pairs) and all(h is not None and h < x for h, x in pairs.values())
        checks.append(check(cfg, "huxley_lower_than_hill", holds,
                            "in every region where a Hill model stabilises, Huxley's min excitation is lower "
                            "(both found to the search tolerance)", huxley_vs_hill=pairs))
    if "huxley_stabilises_all" in claims and "huxley" in models:
        checks.append(check(cfg, "huxley_stabilises_all", all(pub["huxley"][r] is not None for r in regions),
                            "Huxley has a min excitation <= 1 in every region", huxley=pub["huxley"]))
    for m in ("hill_expanded", "hill_simple"):
        key = f"{m}_stable_regions"
        if key in claims and m in models:
            want = sorted(cfg["analysis"]["expected_stable"].get(m, []))
            got = sorted(r for r in regions if pub[m][r] is not None)
            checks.append(check(cfg, key, got == want, f"{m} stabilises exactly in the thesis's regions",
                                ours=got, thesis=want))
    if "more_positive_needs_less" in claims:
        strict = cfg["analysis"]["more_positive_strict"]
        per = {}
        ok = True
        for m in models:
            vals = [pub[m][r] for r in regions if pub[m][r] is not None]
            per[m] = vals
            if len(vals) >= 2:
                good = all((b > a) if strict else (b >= a) for a, b in zip(vals, vals[1:]))
                ok = ok and good
        checks.append(check(cfg, "more_positive_needs_less", ok,
                            f"for every model with two or more stable regions, min excitation "
                            f"{'increases' if strict else 'does not decrease'} from more to less positive "
                            f"regions (regions in table A.3 order)", **per))
    if "published_percentages" in claims:
        rows = {k: {"thesis": e["value"], "ours": res.get(k), "agrees": agrees(e, res.get(k))}
                for k, e in cfg["thesis"].items()}
        checks.append(check(cfg, "published_percentages", all(v["agrees"] for v in rows.values()),
                            "every published percentage agrees within its rel_tol", **rows))
    for c in checks:
        c["criterion"] += f" ({thr_name})"
    return res, checks


# ---- figures ----------------------------------------------------------------------------------------
def figures(folder: Path, summary: Mapping[str, Any], series: Mapping[str, Mapping[str, np.ndarray]]) -> list[str]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    res, cfg = summary["results"], summary["parameters"]["config"]
    name = summary["scenario"]
    models = summary["models"]
    regions = [r["id"] for r in cfg["regions"]]
    labels = {r["id"]: r["label"] for r in cfg["regions"]}
    fig_no = "3.5" if name.endswith("a") else "3.6"
    out = []
    fig, axes = plt.subplots(1, len(models), figsize=(4.2 * len(models), 4), sharey=True, squeeze=False)
    for ax, m in zip(axes[0], models):
        x = np.arange(len(regions))
        for i, r in enumerate(regions):
            v = res["min_excitation"][m][r]
            if v is None:
                ax.plot(i, 0.05, "x", color="red", ms=12, mew=3)
            else:
                ax.bar(i, v, color=VARIANTS[m].color, alpha=0.8)
                ax.text(i, v + 0.02, f"{v:.3f}", ha="center", fontsize=8)
                if not res["monotone"][m][r]:
                    ax.text(i, v + 0.08, "non-monotone", ha="center", fontsize=7, color="red")
        ax.set_xticks(x, [labels[r].replace(" ", "\n") for r in regions], fontsize=8)
        ax.set(title=VARIANTS[m].label, ylim=(0, 1.1))
        ax.grid(alpha=0.3, axis="y")
    axes[0][0].set_ylabel("least stabilising excitation")
    fig.suptitle(f"{name}: least symmetric co-contraction that stabilises the arm (red x: none <= 1; "
                 f"tolerance {res['tolerance']:g}; cf. thesis Fig. {fig_no})")
    out.append(save_figure(fig, folder, f"{name}_fig{fig_no.replace('.', '_')}.png"))

    from .stability_bound import figure as bound_figure
    bf = bound_figure(folder, summary)
    if bf is not None:
        out.append(bf)

    # example time series at the threshold
    ex = cfg["analysis"]["example_region"]
    runs = [r for r in summary["runs"] if r["region"] == ex]
    if runs:
        fig, ax = plt.subplots(2, 2, figsize=(12, 7.5))
        for r in runs:
            s = series[r["id"]]
            c, lab = VARIANTS[r["model"]].color, f"{VARIANTS[r['model']].label} (u = {r['excitation']:.3f})"
            ax[0, 0].plot(s["t_s"], 1e3 * s["limb_angle_dev_rad"], color=c, lw=0.8, label=lab)
            ax[0, 1].plot(s["t_s"], 1e3 * s["ball_dev_m"], color=c, lw=0.8, label=lab)
            fcols = [k for k in s if k.startswith("force_")]
            for k, ls in zip(fcols[:2], ("-", "--")):
                ax[1, 0].plot(s["t_s"], s[k], color=c, lw=0.8, ls=ls,
                              label=f"{VARIANTS[r['model']].label} {k[6:-2]}")
            late = s["t_s"] >= s["t_s"][-1] - 1.0
            ax[1, 1].plot(s["t_s"][late], 1e3 * s["limb_angle_dev_rad"][late], color=c, lw=0.8, label=lab)
        band = cfg["stability"]["band"]
        ax[0, 1].axhline(1e3 * band, color="0.3", ls=":", lw=1)
        ax[0, 0].set(ylabel="limb angle - neutral (mrad)", title="(A) ball-carrying limb angle")
        ax[0, 1].set(ylabel="ball distance from neutral (mm)", title=f"(B) ball deviation (dotted: {1e3 * band:g} mm)")
        ax[1, 0].set(ylabel="MTC force (N)", xlabel="t (s)", title="(C) forces of the first antagonist pair")
        ax[1, 1].set(ylabel="limb angle - neutral (mrad)", xlabel="t (s)", title="(D) last second: the criterion window")
        for a in ax.flat:
            a.grid(alpha=0.3)
            a.legend(fontsize=7)
        ax[0, 1].set_ylim(0, 3e3 * band)
        fig.suptitle(f"{name}: runs at the threshold excitation, region '{labels[ex]}'")
        out.append(save_figure(fig, folder, f"{name}_examples_{ex}.png"))
    return out


def _sawtooth(cfg: Mapping[str, Any], res: Mapping[str, Any], regions: list[str]) -> dict[str, Any] | None:
    """:func:`.sawtooth.measure` at huxley_thesis's operating point in the first region where it has a
    threshold and the static bound is none <= 1 (else where it has one at all): its first muscle at
    that threshold's activation, for ``analysis.sawtooth`` bins and seeds."""
    spec = cfg["analysis"].get("sawtooth")
    thr = res["min_excitation"].get("huxley_thesis", {})
    if not spec or not any(v is not None for v in thr.values()):
        return None
    bound = res.get("stability_bound", {}).get("huxley_thesis", {})
    cand = [r for r in regions if thr.get(r) is not None and bound.get(r) is None] or \
           [r for r in regions if thr.get(r) is not None]
    r = cand[0]
    from .sawtooth import measure
    region = next(x for x in cfg["regions"] if x["id"] == r)
    out = measure(cfg["arm"]["model"], region_overrides(cfg, region, "huxley_thesis"), float(thr[r]),
                  bins=tuple(int(b) for b in spec["bins"]), seeds=tuple(int(x) for x in spec["seeds"]))
    out["region"] = r
    return out


def linear_table(res: Mapping[str, Any], regions: list[str]) -> str:
    """The report's table of the horizon-independent verdict: per (model, region) the simulation's
    threshold, the published ``stable_threshold``, the linear verdict and where they disagree, why."""
    ver = res.get("stability_verdict")
    if not ver:
        return ""
    sp = res.get("linear_spec") or {}
    n_fp = sum(v["agreement"] == "false_positive" for row in ver.values() for v in row.values())
    lines = [f"**Linear stability of the upright equilibrium** (horizon-independent; impulse response of the full "
             f"model, muscle states included, to a +-{sp.get('kick', 0):g} rad/s kick over {sp.get('horizon', 0):g} s, "
             f"eigenvalues by ERA: docs/models.md, 'Experiment 2: linear stability'). The published comparisons use "
             f"`stable_threshold`, the least excitation at which the linearised system is stable and the simulation "
             f"passes; {n_fp} simulation threshold(s) are false positives of the {res.get('t_end_s', 10):g} s criterion "
             f"and are replaced by the linear one.", "",
             "| model | region | simulation threshold | stable_threshold | slowest mode at the simulation's threshold "
             "(or at u = 1) | verdict |", "|---|---|---|---|---|---|"]
    f = lambda v: "none <= 1" if v is None else f"{v:.4f}"  # noqa: E731
    for m, row in ver.items():
        for r in regions:
            v = row[r]
            at = v.get("linear_at") or {}
            g = at.get("growth_rate_per_s")
            mode = "n/a" if g is None else (f"growth {g:+.3g} 1/s" + (f", period {at['period_s']:.3g} s"
                                                                        if at.get("period_s") else ""))
            lines.append(f"| {m} | {r} | {f(v['simulation'])} | {f(res['stable_threshold'][m][r])} | {mode} | "
                         + ("**" + v["text"] + "**" if v["agreement"] == "false_positive" else v["text"]) + " |")
    return "\n".join(lines)


def _saw_text(st: Mapping[str, Any]) -> str:
    from .sawtooth import describe
    return describe(st)


def notes(summary: Mapping[str, Any]) -> str:
    res, cfg = summary["results"], summary["parameters"]["config"]
    regions = [r["id"] for r in cfg["regions"]]
    head = "| model | " + " | ".join(r.replace("_", " ") for r in regions) + " |"
    lines = ["Least stabilising excitation (ours, the simulation's threshold; where the linearised system "
             "diverges there, the published `stable_threshold` after the arrow, as 'sim -> linear'; thesis: x = no "
             "stabilisation reported, s = stabilised, exact values only as the percentages above):", "", head,
             "|---" * (len(regions) + 1) + "|"]
    th = res.get("thesis_stabilises", {})
    st = res.get("stable_threshold", {})
    for m, row in res["min_excitation"].items():
        cells = []
        for r in regions:
            v = row[r]
            t = th.get(m, {}).get(r)
            mark = "" if t is None else (" (thesis s)" if t else " (thesis x)")
            mono = "" if res["monotone"][m][r] else " non-monotone"
            txt = "none" if v is None else f"{v:.4f}"
            if m in st and st[m][r] != v:
                txt += " -> " + ("none" if st[m][r] is None else f"{st[m][r]:.4f}")
            cells.append(txt + mark + mono)
        lines.append(f"| {m} | " + " | ".join(cells) + " |")
    lines += ["", f"{res['simulations_run']} simulations run ({res['simulations_reused']} reused from the record), "
              f"{res['simulated_seconds']:.0f} simulated s, {res['sim_seconds_per_wall_second_per_worker'] or 0:.1f} "
              f"simulated s per wall s per worker, {res['workers']} worker(s). Criterion and perturbation: "
              "docs/models.md, 'Experiment 2: stability criterion and perturbation'."]
    if "huxley_thesis" in res["min_excitation"]:
        lines.append("`huxley_thesis` is a control, not one of the thesis's models: the same Huxley model with the "
                     "thesis's numerics (random bins, forward Euler, no drift correction, [T] 2.1.2). The published "
                     "checks count only huxley and the Hill models.")
        mt, mh = res["min_excitation"]["huxley_thesis"], res["min_excitation"].get("huxley", {})
        extra = [r for r in regions if mt.get(r) is not None and mh.get(r) is None]
        bins = cfg["simulation"].get("n_bins_thesis") or HuxleyThesisParams.n_bins  # the kind's default
        if extra and "huxley" in res["min_excitation"]:
            lines.append(f"**With the thesis's numerics ({bins} random bins) Huxley passes the criterion in "
                         f"{', '.join(r.replace('_', ' ') for r in extra)}, where the same model with converged "
                         f"numerics (`huxley`) does not and the static bound says no model can**: the thesis's "
                         f"stabilisation claims are reproduced by its discretisation, not by the model"
                         + (": " + _saw_text(res["huxley_thesis_sawtooth"]) + "." if res.get("huxley_thesis_sawtooth")
                            else "."))
        elif "huxley" in res["min_excitation"]:
            hf = res.get("huxley_thesis_falls") or {}
            if hf.get("runs") and hf["fell"] == hf["runs"]:
                soon = hf["latest_fall_s"] <= hf["excitation_onset_s"] + 0.5
                lines.append(f"With the thesis's numerics ({bins} random bins) every one of its {hf['runs']} runs fell, "
                             f"the last at t = {hf['latest_fall_s']:.3g} s"
                             + (f", within {hf['latest_fall_s'] - hf['excitation_onset_s']:.3g} s of the excitation step "
                                f"at {hf['excitation_onset_s']:g} s: the explicit scheme does not survive the onset on "
                                f"this arm" if soon else "")
                             + "; it stabilises nothing here (its linear verdict, from the equilibrium at the "
                               "activation, is in the linear-stability table).")
            else:
                lines.append(f"With the thesis's numerics ({bins} random bins) Huxley stabilises no region that `huxley` "
                             f"does not: here the thesis's numbers do not come from its numerics.")
    lt = linear_table(res, regions)
    if lt:
        lines += ["", lt]
    from .stability_bound import notes as bound_notes
    bn = bound_notes(summary)
    if bn:
        lines += ["", bn]
    from .gap_sensitivity import table as gap_table
    gt = gap_table(res, regions, {r["id"]: r["label"] for r in cfg["regions"]})
    if gt:
        lines += ["", gt]
    if res["monotone_violations"]:
        lines.append("Non-monotone searches (an unstable excitation above a stable one): "
                     + "; ".join(f"{k}: {v}" for k, v in res["monotone_violations"].items()) + ".")
    return "\n".join(lines)
