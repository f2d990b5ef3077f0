"""Why a published conclusion does not hold: a ``cause`` and the ``evidence`` behind it, per check.

:func:`annotate` gives every check that does not hold in a set of scenario summaries

* ``cause`` -- one of :data:`CAUSES`:
  ``physics`` (the models, implemented as the thesis states them, cannot do what is claimed),
  ``seed_gap`` (the claim hinges on a value the sources do not give; our choice decides it),
  ``seed_inconsistent`` (the thesis's own numbers contradict each other or the claim),
  ``protocol_reading`` (the verdict depends on how an ambiguous protocol or criterion is read),
  ``numerics`` (discretisation or solver behaviour), ``tolerance`` (within reach of the agreement
  band we chose);
* ``also`` -- further causes that contribute (may be empty);
* ``evidence`` -- the numbers behind it, taken from the analyses (the Exp 2 stability bound, the
  dynamic stiffness of ``exp1b_dynamic``, the published values themselves);
* ``why`` -- one sentence built from those numbers.

The rules are each experiment's own: the ``causes(cid, summary, check, summaries)`` hook of its
package (:class:`musclesim.experiments.protocol.Protocol`; e.g. ``exp2/analysis.py``), built with :func:`explain`. Each
reads only summaries (``results``, ``thesis``, ``parameters``), so a report can be re-annotated
without simulating. A failing check without a rule gets ``cause`` None and is listed by
:func:`unexplained`. Evidence from another scenario (``exp1b_dynamic`` for Exp 1b) is used when that
scenario is among the summaries (``run thesis``). :func:`musclesim.experiments.registry.annotate`
hands every scenario's hook to :func:`annotate`.
"""

from __future__ import annotations

import math
from typing import Any, Callable, Mapping

__all__ = ["CAUSES", "Rule", "explain", "annotate", "unexplained"]

CAUSES = ("physics", "seed_gap", "seed_inconsistent", "protocol_reading", "numerics", "tolerance")

#: a causes hook: ``(check id, summary, check, every summary of the run) -> cause dict`` (``{}``: none)
Rule = Callable[[str, Mapping[str, Any], Mapping[str, Any], Mapping[str, Mapping[str, Any]]], dict[str, Any]]


def _r(x: Any, n: int = 4) -> Any:
    if isinstance(x, float):
        return float(f"{x:.{n}g}") if math.isfinite(x) else None
    if isinstance(x, Mapping):
        return {k: _r(v, n) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_r(v, n) for v in x]
    return x


def explain(cause: str, why: str, also: list[str] | None = None, **evidence: Any) -> dict[str, Any]:
    """What a causes hook returns for a check that does not hold: ``cause`` (one of :data:`CAUSES`),
    ``also`` (further causes), ``why`` (one sentence) and ``evidence`` (its numbers, floats to 4 digits)."""
    assert cause in CAUSES and all(a in CAUSES for a in (also or []))
    return {"cause": cause, "also": list(also or []), "why": why, "evidence": _r(evidence)}


def _hill_gap(c: dict[str, Any]) -> None:
    """A check whose verdict flips inside the plausible range of the reconstructed Hill constants
    (:mod:`.hill_controls`) is decided by a gap of the seeds: ``seed_gap``, the rule's cause kept in
    ``also``."""
    h = c.get("hill_controls")
    if not h or not h.get("flips"):
        return
    from .hill_controls import text

    prev = c.get("cause")
    c["also"] = [x for x in [prev, *c.get("also", [])] if x and x != "seed_gap"]
    c["cause"] = "seed_gap"
    c["why"] = text(c) + ("; " + c["why"] if c.get("why") else "")
    c.setdefault("evidence", {})["hill_controls"] = {k: h[k] for k in ("verdicts", "fraction", "ci95", "n", "flips")}


def annotate(summaries: Mapping[str, Mapping[str, Any]], rule_of: Callable[[str], Rule | None]) -> None:
    """Add ``cause``, ``also``, ``evidence``, ``why`` to every check that does not hold, in place
    (``summaries``: scenario name -> summary; ``rule_of(name)``: that scenario's causes hook, None
    for none)."""
    for name, s in summaries.items():
        rule = rule_of(name)
        for c in s.get("checks", []):
            for k in ("cause", "also", "evidence", "why"):
                c.pop(k, None)
            if c["holds"]:
                continue
            got = rule(c["id"], s, c, summaries) if rule else {}
            if not got and c.get("inconclusive_because"):  # the verdict says itself why it is not decided
                got = {"cause": None, "also": [], "evidence": {}, "why": c["inconclusive_because"]}
            c.update(got or {"cause": None, "also": [], "evidence": {}, "why": "no analysis of this check yet"})
            _hill_gap(c)


def unexplained(summaries: Mapping[str, Mapping[str, Any]]) -> list[str]:
    """``scenario/check`` of every failing check without a cause."""
    return [f"{n}/{c['id']}" for n, s in summaries.items() for c in s.get("checks", [])
            if not c["holds"] and c.get("cause") is None and not c.get("inconclusive_because")]
