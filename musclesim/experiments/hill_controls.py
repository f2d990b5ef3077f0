"""Hill-side controls: the verdicts of a protocol over the plausible ranges of the reconstructed Hill
constants (the Hill counterpart of the ``huxley_thesis`` numerics control).

The Hill_expanded force-velocity curve is reconstructed ([T] eq. 2.6/2.9 are garbled; docs/models.md
section 3), and its constants decide several Exp 1 comparisons. A scenario's ``[hill_controls]`` table
gives, per constant, a plausible ``range`` and its ``source``. :func:`attach` re-runs the protocol's
Hill models (only: the Huxley runs do not depend on these constants and are reused) at each end of
each range, one constant at a time, through the ensemble draw path (:data:`.overrides.DRAW`: the
same route ``--ensemble`` takes, so a kind without the constant ignores it), re-analyses with the
nominal runs of the other models, and gives every check ``hill_controls``: its verdict at each
point, the fraction of points where it holds with a Wilson 95 % interval (:func:`.stats.wilson`)
and ``flips`` (the points where the verdict differs from the nominal). :mod:`.causes` then files a
check that flips inside the range under ``seed_gap``.

Works for protocols whose outcome is a list of runs each of one ``model`` with its own series
(:func:`musclesim.experiments.protocol.run_planned`: Exp 1a-1c).
"""

from __future__ import annotations

import copy
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

from .config import Key, Table
from .overrides import DRAW
from .protocol import Outcome, RunOptions
from .variants import VARIANTS

__all__ = ["SCHEMA", "HillRange", "HillControls", "APPLY", "points", "attach", "text"]

#: how each constant's range applies: ``scale`` multiplies the muscle's own value, ``value`` replaces it
APPLY = {"v_vm": "scale", "v_shl": "value", "v_ml": "value", "v_sh": "value"}
_WHAT = {"v_vm": "V_vm (scale of the maximal shortening velocity)", "v_shl": "V_shl (eccentric curvature)",
         "v_ml": "V_ml (eccentric force limit)", "v_sh": "V_sh (concentric curvature)"}


def _param(name: str) -> Table:
    return Table({"range": Key("floats", "-", lo=0.0, lo_open=True, min_len=2, doc="the ends tried"),
                  "source": Key("str", doc="where the range comes from")}, required=False, doc=_WHAT[name])


@dataclass(frozen=True)
class HillRange:
    """One constant of ``[hill_controls]``: the ends tried (-) and where they come from."""

    range: tuple[float, ...]
    source: str


@dataclass(frozen=True)
class HillControls:
    """``[hill_controls]`` (:data:`SCHEMA`), typed and frozen: the range of each constant given, and the
    Hill models re-run (``None``: every Hill model of the run)."""

    v_vm: HillRange | None = None
    v_shl: HillRange | None = None
    v_ml: HillRange | None = None
    v_sh: HillRange | None = None
    models: tuple[str, ...] | None = None


#: ``[hill_controls]`` of a scenario (declared once, used by every protocol that runs the controls)
SCHEMA = Table({**{n: _param(n) for n in APPLY},
                "models": Key("strs", choices=tuple(VARIANTS), required=False,
                              doc="the Hill models re-run (default: every Hill model of the run)")},
               required=False, doc="reconstructed Hill constants: plausible ranges (hill_controls.py)")


def points(cfg: Mapping[str, Any]) -> list[tuple[str, float]]:
    """``(constant, value)`` for each end of each range of ``cfg['hill_controls']``."""
    hc = cfg.get("hill_controls") or {}
    return [(n, float(x)) for n in APPLY if n in hc for x in hc[n]["range"]]


def _hill(variants: Sequence[str], cfg: Mapping[str, Any]) -> list[str]:
    want = (cfg.get("hill_controls") or {}).get("models")
    return [v for v in variants if VARIANTS[v].kind.startswith("hill") and (want is None or v in want)]


def attach(cfg: Mapping[str, Any], outcome: Outcome, checks: list[dict[str, Any]], *,
           run: Callable[..., Outcome], analyse: Callable[..., tuple[dict[str, Any], list[dict[str, Any]]]]
           ) -> dict[str, Any] | None:
    """Run the controls and add ``hill_controls`` to each of ``checks`` (in place); returns the
    results' ``hill_controls`` entry (None without a table). ``run``/``analyse``: the protocol's
    (``analyse`` must not run the controls itself)."""
    from .stats import wilson

    pts = points(cfg)
    variants = list(dict.fromkeys(r["model"] for r in outcome.runs))
    hill = _hill(variants, cfg)
    if not pts or not hill:
        return None
    t0 = time.perf_counter()
    verdicts: dict[str, dict[str, Any]] = {}
    for name, x in pts:
        c2 = copy.deepcopy(dict(cfg))
        c2[DRAW] = {"variant": -1, "values": {name: x}, "apply": {name: APPLY[name]}}
        with tempfile.TemporaryDirectory(prefix="musclesim-hill-control-") as tmp:
            o2 = run(c2, hill, RunOptions(scenario="hill_controls", work=Path(tmp) / "w", workers=1, progress=False))
        runs = [r for r in outcome.runs if r["model"] not in hill] + list(o2.runs)
        series = {**{k: v for k, v in outcome.series.items()}, **o2.series}
        spliced = Outcome(runs=runs, series=series, muscles={**outcome.muscles, **o2.muscles},
                          context=outcome.context, record=outcome.record)
        _, ch = analyse(c2, spliced)
        verdicts[f"{name}={x:g}"] = {c["id"]: c["holds"] for c in ch}
    for c in checks:
        got = {p: v.get(c["id"]) for p, v in verdicts.items()}
        known = [bool(v) for v in got.values() if v is not None]
        held = sum(known)
        c["hill_controls"] = {"verdicts": got, "fraction": held / len(known) if known else None,
                              "ci95": list(wilson(held, len(known))) if known else None, "n": len(known),
                              "flips": [p for p, v in got.items() if v is not None and c["holds"] is not None
                                        and bool(v) != bool(c["holds"])]}
        c["criterion"] += f"; Hill-side controls: {text(c)}"
    hc = cfg["hill_controls"]
    return {"models": hill, "points": [f"{n}={x:g}" for n, x in pts], "one_at_a_time": True,
            "ranges": {n: {"range": list(hc[n]["range"]), "apply": APPLY[n], "source": hc[n]["source"]}
                       for n in APPLY if n in hc},
            "wall_seconds": time.perf_counter() - t0}


def text(c: Mapping[str, Any]) -> str:
    """One phrase for a check's ``hill_controls`` (empty without them)."""
    h = c.get("hill_controls")
    if not h or not h["n"]:
        return ""
    if h["flips"]:
        return (f"the verdict flips inside the plausible range of the reconstructed Hill constants, at "
                + ", ".join(h["flips"]) + f" (holds at {round(h['fraction'] * h['n'])} of {h['n']} range ends, one "
                "constant at a time)")
    return f"the same verdict at all {h['n']} range ends of the reconstructed Hill constants (one at a time)"
