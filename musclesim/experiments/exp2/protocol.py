"""Experiment 2 (stability of an upright arm): the simulations of the scenario (``run``; the
:class:`~musclesim.experiments.protocol.Protocol` contract)."""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from musclesim.executor import TaskRecord, config_fingerprint, get_executor
from musclesim.io import UserError, read_series, write_series
from musclesim.muscles import create
from musclesim.progress import bar
from musclesim.sim import Event, Simulation, rollout

from ..base import bin_override, passive_start
from ..config import ScenarioError
from ..stability import Criterion, SearchSpec, SimulationLimit, ThresholdSearch, classify, drive, exc_key, fell
from ..overrides import merge_spec
from ..protocol import Outcome, RunOptions
from ..variants import VARIANTS
from .config import GROUPS, of


# ---- configuration pieces -------------------------------------------------------------------------
def criterion(cfg: Mapping[str, Any]) -> Criterion:
    """The stability criterion of the scenario's ``[stability]`` table."""
    return Criterion(**cfg["stability"])


def search_spec(cfg: Mapping[str, Any]) -> SearchSpec:
    """The threshold search of the scenario's ``[search]`` table (a bad value is a :class:`~musclesim.io.UserError` naming it)."""
    c = of(cfg)
    s = c.search
    try:
        return SearchSpec(coarse=tuple(s.coarse), tolerance=s.tolerance,
                          probes_above=tuple(s.probes_above if s.probes_above is not None else (1.0, 2.0)),
                          probes_below=tuple(s.probes_below if s.probes_below is not None else (1.0,)))
    except ValueError as exc:
        raise ScenarioError(f"{c.file}: {exc}") from None


def _groups(cfg: Mapping[str, Any]) -> dict[str, tuple[str, ...]]:
    m = of(cfg).muscles
    return {g: getattr(m, g) for g in GROUPS if getattr(m, g) is not None}


def region_overrides(cfg: Mapping[str, Any], region: Mapping[str, Any], variant: str) -> dict[str, dict[str, Any]]:
    """Per-muscle overrides for ``Simulation.load``: the region's l_ce_opt; a tendon slack of
    ``se_slack_ratio * l_ce_opt`` (table A.1); ``l_rest`` (the MTC length in the start pose) =
    l_ce0 + l_se_slack, so that the passive CE starts at the region's l_ce0 (table A.3;
    :func:`.base.passive_start`); Hill_simple's
    rigid tendon l_t = l_se_slack; Huxley's bin count; the variant's fixed options."""
    c = of(cfg)
    var = VARIANTS[variant]
    over: dict[str, dict[str, Any]] = {}
    for g, names in _groups(cfg).items():
        if g not in region:
            raise ScenarioError(f"{c.file}: region {region['id']!r} has no '{g}' lengths, but muscles.{g} "
                                f"names {', '.join(names)}")
        l_opt, l0 = region[g]["l_ce_opt"], region[g]["l_ce0"]
        l_rest, slack = passive_start(l0, tendon=c.muscles.se_slack_ratio * l_opt,
                                      what=f"region {region['id']!r}, {g}")
        p = {"l_ce_opt": l_opt, "l_se_slack": slack, "l_t": slack, "l_rest": l_rest, **var.options}
        p.update(bin_override(cfg, var.kind))
        for n in names:
            over[n] = dict(p)
    # musclesim run --set spec.MUSCLE.PARAM=VALUE on top, then an ensemble variant's draw
    return merge_spec(over, cfg, kind=var.kind, model=c.arm.model)


def preflight(cfg: Mapping[str, Any], variants: list[str]) -> None:
    """Before any simulation (:func:`musclesim.experiments.protocol.preflight`): the joints and the site the scenario
    names exist in its model, and every region's muscles bind on it for every variant (a bad
    ``--set spec`` value or a rest length at or below the tendon's is refused here, naming the
    region, the model and the muscle, not in a worker after the searches started)."""
    c = of(cfg)
    where = c.file
    t_end = c.stability.t_end
    for key, t in (("excitation.t_on", c.excitation.t_on), ("perturbation.time", c.perturbation.time)):
        if t >= t_end:
            raise ScenarioError(f"{where}: key '{key}' = {t!r} s: at or after the end of every simulation "
                                f"(stability.t_end = {t_end:g} s); lower it or raise stability.t_end")
    for v in variants:
        for region in cfg["regions"]:  # region_overrides takes the config's entries
            try:
                sim = Simulation.load(c.arm.model, kind=VARIANTS[v].kind,
                                      overrides=region_overrides(cfg, region, v), activation=0.0)
            except UserError as exc:
                raise ScenarioError(f"{where}: region {region['id']!r}, model {v}: {exc}") from None
    m = sim.model
    joints = [m.joint(i).name for i in range(m.njnt)]
    for key, name in [("perturbation.joint", c.perturbation.joint)] + \
                     [(f"arm.limb_joints[{i}]", j) for i, j in enumerate(c.arm.limb_joints)]:
        if name not in joints:
            raise ScenarioError(f"{where}: key '{key}' = {name!r}: model {c.arm.model!r} has no such joint; "
                                f"its joints: {', '.join(joints)}")
    sites = list(sim.muscles.spec.record_sites)
    if c.arm.ball_site not in sites:
        raise ScenarioError(f"{where}: key 'arm.ball_site' = {c.arm.ball_site!r}: model "
                            f"{c.arm.model!r} records no such site; its recorded sites: {', '.join(sites)}")


def task_args(cfg: Mapping[str, Any], variant: str, region_id: str, e: float) -> dict[str, Any]:
    """Arguments of :func:`simulate_task` for one excitation (plain, picklable, JSON-able)."""
    c = of(cfg)
    region = next(r for r in cfg["regions"] if r["id"] == region_id)  # region_overrides takes the config's entry
    # the [perturbation] and [stability] tables travel as the config's plain dicts (the task's fingerprint)
    return {"model": c.arm.model, "kind": VARIANTS[variant].kind,
            "overrides": region_overrides(cfg, region, variant), "excitation": float(e),
            "t_on": c.excitation.t_on, "perturbation": dict(cfg["perturbation"]),
            "ball_site": c.arm.ball_site, "limb_joints": list(c.arm.limb_joints),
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
    return [r.id for r in of(cfg).regions]


#: what every recorded simulation's result holds (the task record is checked line by line on --resume)
RECORD_SCHEMA = {"stable": bool, "simulated_s": float, "wall_s": float}


def run(cfg: Mapping[str, Any], variants: list[str], opts: RunOptions) -> Outcome:
    """Run every (model, region) search, then the example runs; the outcome's ``runs`` describe the
    saved example series, ``muscles`` the parameters per variant and ``context`` the search outcomes
    (for :func:`musclesim.experiments.exp2.analysis.analyse`).

    ``opts.work`` holds the task record (``tasks.jsonl``) and the example series while the run is in
    progress; a run stopped for any reason resumes from it."""
    work, workers, max_sims, progress = opts.work, opts.workers, opts.max_sims, opts.progress
    executor, address = opts.executor, opts.address
    c = of(cfg)
    try:
        criterion(cfg)  # validate before anything runs
    except ValueError as exc:
        raise ScenarioError(f"{c.file}: {exc}") from None
    spec = search_spec(cfg)
    ids = _region_ids(cfg)
    if len(set(ids)) != len(ids):
        raise ScenarioError(f"{c.file}: regions: each id may appear once (got {', '.join(ids)})")
    work = Path(work)
    work.mkdir(parents=True, exist_ok=True)
    fp = fingerprint(cfg)
    t0 = time.perf_counter()
    record = TaskRecord(work / "tasks.jsonl", schema=RECORD_SCHEMA)
    try:
        record.bind_config(fp, f"configuration of {Path(c.file).name}")
        n_before = len(record)
        searches = {f"{m}/{r}": ThresholdSearch(spec) for m in variants for r in ids}
        stats = {"sims": 0, "reused": 0, "simulated_s": 0.0, "wall_s": 0.0}

        with bar(total=0, desc=Path(c.file).stem, unit="sim", enabled=progress) as pbar:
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
                    a["stride"] = c.output.stride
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
            muscles[m] = {"kind": mus.kind, "region": c.regions[0].id, **dataclasses.asdict(mus.params),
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
    c = of(cfg)
    if c.linear is None:
        return None
    from ..linear_stability import LinearSpec
    try:
        return dataclasses.asdict(LinearSpec(**cfg["linear"]))  # the keys given; LinearSpec's defaults for the rest
    except ValueError as exc:
        raise ScenarioError(f"{c.file}: {exc}") from None


def _linear_searches(cfg: Mapping[str, Any], outcomes: Mapping[str, Mapping[str, Any]], ex: Any, record: Any,
                     stats: dict[str, Any], max_sims: int | None, pbar: Any) -> dict[str, Any] | None:
    """Per (model, region) the least linearly stable excitation (:class:`.linear_stability.LinearSearch`
    from the simulation's threshold, or 1 where there is none; first guess the static bound), every
    evaluation recorded as ``linear/<model>/<region>/<e>`` (resumable)."""
    spec = linear_spec(cfg)
    if spec is None:
        return None
    from ..linear_stability import LinearSearch, evaluate
    from ..stability_bound import Arm, least_activation

    c = of(cfg)
    tol = float(c.search.tolerance)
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
        a.update(linear=spec, kick_joints=[c.perturbation.joint])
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
    from ..linear_stability import describe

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
