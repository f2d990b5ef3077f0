"""Model ensembles: ``musclesim run SCENARIO --ensemble N --seed S`` (docs/ensembles.md).

The scenario runs once as usual (the *nominal* run), then ``N`` times more, each *variant* with its
uncertain muscle parameters drawn from the table ``scenarios/ensemble.toml`` (:func:`load_table`:
per parameter a range, a distribution, how it applies and its source). Variant ``i``'s draw
depends only on ``(S, i)`` (:func:`draw`) and the same draw goes to every muscle kind of the
variant, so that "Huxley vs Hill" comparisons are paired; a kind without a parameter skips it
(:func:`skipped`). The draw reaches the muscles through the ``--set spec.*`` path
(:func:`.overrides.draw_values`).

Each variant is one task of the executor (:func:`variant_task`: the whole scenario, serially, in a
temporary folder; it returns whether each check holds), recorded in a :class:`TaskRecord` as it
finishes, so an interrupted ensemble resumes (``--resume``) and local processes, one process or a
Dask cluster give the same result. For each check, :func:`summarise` gives the fraction of variants
in which it holds with a Wilson score 95 % interval (:func:`wilson`).
"""

from __future__ import annotations

import math
import tempfile
import time
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from musclesim.executor import TaskRecord, config_fingerprint, get_executor
from musclesim.io import UserError, read_text
from musclesim.muscles import KINDS, create
from musclesim.progress import bar
from musclesim.resources import ensemble_path

from . import registry
from .stats import Z95, wilson
from .overrides import DRAW, kind_parameters, parse
from .protocol import RunOptions
from .variants import VARIANTS

__all__ = ["Param", "ParamTable", "EnsembleError", "load_table", "draw", "draw_record", "wilson", "skipped",
           "applicable", "variant_task", "run", "summarise", "DISTRIBUTIONS", "APPLY", "Z95", "METHOD"]

DISTRIBUTIONS = ("uniform", "loguniform")
APPLY = ("value", "scale")
_KEYS = ("quantity", "distribution", "range", "apply", "unit", "source")
#: the two-sided 95 % normal quantile of the Wilson interval
METHOD = "Wilson score interval, 95 %"


class EnsembleError(UserError):
    """The ensemble table is malformed: the message names the file, the key, the value and what is allowed."""


@dataclass(frozen=True)
class Param:
    """One uncertain parameter: drawn from ``distribution`` on ``[lo, hi]``; ``apply`` = ``value`` (the
    number is the parameter) or ``scale`` (it multiplies the muscle's own value)."""

    name: str
    quantity: str
    distribution: str
    lo: float
    hi: float
    apply: str
    unit: str
    source: str

    def record(self) -> dict[str, Any]:
        """The parameter as summary.json records it (quantity, distribution, range, apply, unit, source)."""
        return {"quantity": self.quantity, "distribution": self.distribution, "range": [self.lo, self.hi],
                "apply": self.apply, "unit": self.unit, "source": self.source}


@dataclass(frozen=True)
class ParamTable:
    """The validated ensemble table: its file, description and parameters."""

    path: Path
    description: str
    params: tuple[Param, ...]

    def record(self) -> dict[str, Any]:
        """Every parameter's record, by name."""
        return {p.name: p.record() for p in self.params}


# ---- the table ----------------------------------------------------------------------------------------
def _err(path: Path, key: str, msg: str) -> EnsembleError:
    return EnsembleError(f"{path}: {key}: {msg}")


def _kinds_with(name: str) -> list[str]:
    return [k for k in KINDS if name in kind_parameters(k)]


def _check_against_kinds(path: Path, p: Param) -> None:
    """Every value the range can give must be one the parameter accepts, in every kind that has it
    (the kinds' own ranges, :mod:`musclesim.muscles.params`, are the one owner of what is allowed)."""
    key = f"parameters.{p.name}.range"
    for kind in _kinds_with(p.name):
        default = kind_parameters(kind)[p.name]
        if isinstance(default, bool) or not isinstance(default, (int, float)):
            raise _err(path, f"parameters.{p.name}", f"{p.name} of kind {kind!r} is not a number "
                       f"(default {default!r}); only numeric parameters can be drawn")
        if isinstance(default, int) and p.apply == "value":
            raise _err(path, f"parameters.{p.name}", f"{p.name} is an integer parameter; only real-valued "
                       f"parameters can be drawn")
        for end, x in (("lo", p.lo), ("hi", p.hi)):
            value = x * default if p.apply == "scale" else x
            try:
                create(kind, **{p.name: value})
            except ValueError as exc:
                what = f"x {default:g} (kind {kind!r}'s default) = {value:g}: " if p.apply == "scale" else ""
                raise _err(path, key, f"{end} = {x!r}: {what}{exc}") from None


def _number(path: Path, key: str, v: Any) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)):
        raise _err(path, key, f"{v!r}: expected a finite number")
    return float(v)


def _param(path: Path, name: str, raw: Any) -> Param:
    where = f"parameters.{name}"
    if not isinstance(raw, dict):
        raise _err(path, where, f"{raw!r}: expected a table with keys {', '.join(_KEYS)}")
    unknown = sorted(set(raw) - set(_KEYS))
    if unknown:
        raise _err(path, where, f"unknown key(s) {', '.join(unknown)}; allowed: {', '.join(_KEYS)}")
    missing = [k for k in _KEYS if k not in raw]
    if missing:
        raise _err(path, where, f"missing key(s) {', '.join(missing)}")
    if not _kinds_with(name):
        every = sorted(set().union(*(kind_parameters(k) for k in KINDS)))
        raise _err(path, where, f"{name!r} is not a parameter of any muscle kind ({', '.join(KINDS)}); "
                   f"parameters: {', '.join(every)}")
    for k in ("quantity", "unit", "source"):
        if not isinstance(raw[k], str) or not raw[k].strip():
            raise _err(path, f"{where}.{k}", f"{raw[k]!r}: expected a non-empty string")
    if raw["distribution"] not in DISTRIBUTIONS:
        raise _err(path, f"{where}.distribution", f"{raw['distribution']!r}: allowed values are "
                   f"{', '.join(DISTRIBUTIONS)}")
    if raw["apply"] not in APPLY:
        raise _err(path, f"{where}.apply", f"{raw['apply']!r}: allowed values are {', '.join(APPLY)}")
    rng = raw["range"]
    if not isinstance(rng, list) or len(rng) != 2:
        raise _err(path, f"{where}.range", f"{rng!r}: expected [lo, hi]")
    lo, hi = (_number(path, f"{where}.range", v) for v in rng)
    if not lo <= hi:
        raise _err(path, f"{where}.range", f"{rng!r}: lo must not exceed hi")
    if raw["distribution"] == "loguniform" and lo <= 0:
        raise _err(path, f"{where}.range", f"{rng!r}: a loguniform range must be > 0")
    if raw["apply"] == "scale" and lo <= 0:
        raise _err(path, f"{where}.range", f"{rng!r}: a scale factor must be > 0")
    p = Param(name=name, quantity=raw["quantity"].strip(), distribution=raw["distribution"], lo=lo, hi=hi,
              apply=raw["apply"], unit=raw["unit"].strip(), source=raw["source"].strip())
    _check_against_kinds(path, p)
    return p


def load_table(path: str | Path | None = None) -> ParamTable:
    """The validated ensemble table (default: the shipped ``scenarios/ensemble.toml``); a malformed
    one is an :class:`EnsembleError` naming the file, the key, the value and the allowed range."""
    path = Path(path) if path is not None else ensemble_path()
    if not path.is_file():
        raise EnsembleError(f"{path}: the ensemble table is missing; reinstall musclesim")
    text = read_text(path, error=EnsembleError)
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise EnsembleError(f"{path}: not valid TOML ({exc})") from None
    unknown = sorted(set(raw) - {"description", "parameters"})
    if unknown:
        raise _err(path, "top level", f"unknown key(s) {', '.join(unknown)}; allowed: description, parameters")
    params = raw.get("parameters")
    if not isinstance(params, dict) or not params:
        raise _err(path, "parameters", "no [parameters.NAME] table: add at least one")
    desc = raw.get("description", "")
    if not isinstance(desc, str):
        raise _err(path, "description", f"{desc!r}: expected a string")
    return ParamTable(path=path, description=desc, params=tuple(_param(path, n, v) for n, v in params.items()))


# ---- draws, intervals -------------------------------------------------------------------------------
def draw(table: ParamTable, seed: int, i: int) -> dict[str, float]:
    """Variant ``i``'s numbers: one uniform number per parameter in table order from a generator
    seeded with ``(seed, i)``, so variant ``i`` is the same whatever ``N`` and wherever it runs."""
    rng = np.random.default_rng([int(seed), int(i)])
    out = {}
    for p in table.params:
        u = float(rng.random())
        if p.distribution == "loguniform":
            out[p.name] = math.exp(math.log(p.lo) + u * (math.log(p.hi) - math.log(p.lo)))
        else:
            out[p.name] = p.lo + u * (p.hi - p.lo)
    return out


def draw_record(table: ParamTable, seed: int, i: int) -> dict[str, Any]:
    """Variant ``i``'s draw as it travels in a config (``cfg[DRAW]``, :func:`.overrides.draw_values`)."""
    return {"variant": int(i), "values": draw(table, seed, i), "apply": {p.name: p.apply for p in table.params}}


def skipped(table: ParamTable, variants: Sequence[str]) -> dict[str, list[str]]:
    """``{kind: [parameters of the table that kind does not have]}`` for the kinds of ``variants``."""
    kinds = dict.fromkeys(VARIANTS[v].kind for v in variants)
    return {k: [p.name for p in table.params if p.name not in kind_parameters(k)] for k in kinds}


def applicable(name: str) -> str | None:
    """``None`` when scenario ``name`` takes an ensemble; else why not."""
    if registry.protocol(name).TAKES_SPEC:
        return None
    return (f"{name} takes no muscle parameters from outside (it builds its muscles from a frozen problem "
            f"description or estimates them): run nominal only")


# ---- one variant, the ensemble ----------------------------------------------------------------------
def variant_task(args: Mapping[str, Any]) -> dict[str, Any]:
    """One variant (module-level task for the executor): scenario ``args['scenario']`` with the draw
    ``args['draw']``, every simulation in this process, in a temporary folder; returns
    ``{"holds": {check id: bool}, "wall_s": ...}`` (JSON-able)."""
    t0 = time.perf_counter()
    name = args["scenario"]
    mod = registry.protocol(name)
    cfg = registry.load(name, quick=bool(args["quick"]), overrides=parse(args["set"]))
    cfg["seed"] = int(args["seed"])
    cfg[DRAW] = args["draw"]
    with tempfile.TemporaryDirectory(prefix=f"musclesim-{name}-v{args['draw']['variant']}-") as tmp:
        opts = RunOptions(scenario=name, work=Path(tmp) / name, workers=1, progress=False, load=registry.load)
        outcome = mod.run(cfg, list(args["variants"]), opts)
        _, checks = mod.analyse(cfg, outcome)
    return {"holds": {c["id"]: bool(c["holds"]) for c in checks}, "wall_s": time.perf_counter() - t0}


def _key(i: int) -> str:
    return f"v{i:04d}"


def summarise(holds: Mapping[str, Mapping[str, bool]]) -> dict[str, dict[str, Any]]:
    """``{check id: {"fraction", "ci95", "n", "holds_in"}}`` over the variants' ``{check id: holds}``."""
    ids: dict[str, None] = {}
    for h in holds.values():
        ids.update(dict.fromkeys(h))
    out = {}
    for cid in ids:
        got = [bool(h[cid]) for h in holds.values() if cid in h]
        k, n = sum(got), len(got)
        lo, hi = wilson(k, n)
        out[cid] = {"fraction": k / n, "ci95": [lo, hi], "n": n, "holds_in": k}
    return out


def run(name: str, n: int, seed: int, *, variants: Sequence[str], quick: bool, sets: Sequence[str],
        work: Path, workers: int = 1, executor: str = "local", address: str | None = None,
        progress: bool = True) -> dict[str, Any]:
    """The ensemble of ``n`` variants of scenario ``name``; its record is ``work/tasks.jsonl`` (a
    stopped ensemble resumes from it; one made with another table, seed or scenario set-up is
    refused). Returns what summary.json keeps as ``ensemble``."""
    t0 = time.perf_counter()
    table = load_table()
    why = applicable(name)
    if why is not None:
        return {"n": 0, "skipped": why}
    cfg = registry.load(name, quick=quick, overrides=parse(sets))
    setup = {"scenario": {k: v for k, v in cfg.items() if k != "file"}, "table": table.record(), "seed": seed,
             "quick": quick, "variants": list(variants), "set": list(sets)}
    work = Path(work)
    work.mkdir(parents=True, exist_ok=True)
    draws = {_key(i): draw_record(table, seed, i) for i in range(n)}
    record = TaskRecord(work / "tasks.jsonl", schema={"holds": dict, "wall_s": float})
    try:
        record.bind_config(config_fingerprint(setup), f"ensemble set-up of {name} (scenario, {table.path.name}, "
                           f"seed, --muscle, --set)", options=f"--seed {seed}{' --quick' if quick else ''}")
        todo = {k: {"scenario": name, "quick": quick, "set": list(sets), "seed": seed, "variants": list(variants),
                    "draw": d} for k, d in draws.items() if k not in record}
        reused = n - len(todo)
        with bar(total=len(todo), desc=f"{name} ensemble", unit="variant", enabled=progress) as pbar:
            if todo:
                n_workers = min(workers, len(todo)) if executor == "local" else workers
                with get_executor(executor, workers=n_workers, address=address) as ex:
                    for key, res in ex.map(variant_task, todo):
                        record.add(key, res)
                        pbar.set_postfix_str(key, refresh=False)
                        pbar.update(1)
        done = record.done
        holds = {k: done[k]["holds"] for k in draws}
        walls = [float(done[k]["wall_s"]) for k in draws]
    finally:
        record.close()
    return {"n": n, "seed": seed, "method": METHOD, "table": table.path.name, "description": table.description,
            "parameters": table.record(), "skipped_parameters": skipped(table, variants),
            "checks": summarise(holds), "holds": holds,
            "draws": {k: d["values"] for k, d in draws.items()},
            "variants_reused": reused, "variant_wall_seconds": {"mean": sum(walls) / n, "max": max(walls)},
            "wall_seconds": time.perf_counter() - t0, "workers": workers, "executor": executor}
