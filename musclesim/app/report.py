"""Figures and the Markdown report, made only from saved results (summary.json + series CSVs).

``build([folder, ...], md_path)`` regenerates every figure of every scenario folder (a suite folder
stands for its parts) and writes one report with, per scenario, the table
``quantity | thesis | ours | agrees?``: one row per published value in ``summary['thesis']`` and one
per published conclusion in ``summary['checks']``. A protocol module adds its figures through its
``figures()`` function and prose through ``notes(summary) -> str`` (:mod:`musclesim.experiments.protocol`).
"""

from __future__ import annotations

import math
import os
import warnings
from pathlib import Path
from typing import Any, Mapping

from .. import resources
from ..experiments import registry, srs_compare
from ..experiments.base import agrees
from ..io import UserError, atomic_write_text, read_series, read_summary

__all__ = ["build", "expand", "comparison_rows", "agrees", "fmt", "ensemble_cell", "ensemble_note"]


def fmt(v: Any, unit: str = "") -> str:
    """Compact text of a number, a [low, high] pair or a {model: value} mapping."""
    u = f" {unit}" if unit else ""
    if v is None:
        return "n/a"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (int, float)):
        if isinstance(v, float) and not math.isfinite(v):
            return "n/a"
        return f"{v:.4g}{u}"
    if isinstance(v, (list, tuple)) and len(v) == 2 and all(isinstance(x, (int, float)) for x in v):
        return f"{v[0]:.4g} to {v[1]:.4g}{u}"
    if isinstance(v, (list, tuple)) and all(isinstance(x, (int, float)) or x is None for x in v):
        return "[" + ", ".join(fmt(x) for x in v) + "]" + u
    if isinstance(v, Mapping):
        return "; ".join(f"{k}: {fmt(x, unit)}" for k, x in v.items())
    return str(v)


def _yes_no(v: bool | None) -> str:
    return "n/a" if v is None else ("yes" if v else "**no**")


def _numbers(nums: Mapping[str, Any]) -> str:
    parts = []
    for k, v in nums.items():
        parts.append(f"{k} = {fmt(v)}")
    return "; ".join(parts)


def comparison_rows(summary: Mapping[str, Any]) -> list[tuple[str, str, str, str]]:
    """Rows ``(quantity, thesis, ours, agrees?)`` of one scenario's summary."""
    rows = []
    results = summary["results"]
    for key, entry in summary["thesis"].items():
        ours = results.get(key)
        note = f" ({entry['note']})" if entry.get("note") else ""
        tol = f", tolerance {100 * entry['rel_tol']:g} %" if entry["compare"] == "rel" and "rel_tol" in entry else ""
        rows.append((f"{entry['quantity']} [{entry['source']}]{note}",
                     fmt(entry["value"], entry["unit"]),
                     fmt(ours, entry["unit"]),
                     _yes_no(agrees(entry, ours)) + (f" ({entry['compare']}{tol})" if entry["compare"] != "none" else "")))
    for c in summary["checks"]:
        why = ""
        if not c["holds"] and "cause" in c:  # experiments/causes.py
            also = f" (also {', '.join(c['also'])})" if c.get("also") else ""
            why = (f". **Cause: {c['cause'] or 'not analysed'}**{also}: {c.get('why', '')}; "
                   f"evidence: {_numbers(c.get('evidence', {}))}")
        rows.append((f"{c['claim']} [{c['source']}]",
                     "holds",
                     ("holds" if c["holds"] else "does not hold") + f": {c['criterion']}; {_numbers(c['numbers'])}"
                     + why,
                     _yes_no(bool(c["holds"]))))
    return rows


def ensemble_cell(check: Mapping[str, Any]) -> str:
    """The ensemble column of a check: ``k of n (fraction %, 95 % CI lo-hi %)``; "" without an ensemble."""
    e = check.get("ensemble")
    if not e:
        return ""
    k = round(e["fraction"] * e["n"])
    lo, hi = e["ci95"]
    return f"{k} of {e['n']} ({100 * e['fraction']:.0f} %; 95 % CI {100 * lo:.0f}-{100 * hi:.0f} %)"


def ensemble_note(s: Mapping[str, Any]) -> str:
    """What the ensemble of one scenario was (one paragraph; "" without one)."""
    e = s.get("ensemble")
    if not e:
        return ""
    if e.get("skipped"):
        return f"Ensemble: not run for this scenario ({e['skipped']})."
    skipped = "; ".join(f"{k} skips {', '.join(v)}" for k, v in e["skipped_parameters"].items() if v)
    params = ", ".join(f"{n} {p['range'][0]:g}-{p['range'][1]:g}{' (x)' if p['apply'] == 'scale' else ''}"
                       for n, p in e["parameters"].items())
    return (f"Ensemble: {e['n']} variants (seed {e['seed']}), parameters drawn from {e['table']} "
            f"(docs/ensembles.md): {params}; every muscle kind of variant i gets the same draw"
            f"{' (' + skipped + ', parameters it does not have)' if skipped else ''}. The last column: in how "
            f"many variants the conclusion holds, with a {e['method']}. Mean wall time per variant "
            f"{e['variant_wall_seconds']['mean']:.1f} s; {e['variants_reused']} variants reused from the record.")


def _cell(s: str) -> str:
    return s.replace("|", "\\|").replace("\n", " ")


def expand(folders: list[Path]) -> list[tuple[Path, dict[str, Any]]]:
    """``(scenario folder, summary)`` for every scenario in ``folders`` (a suite folder gives its parts)."""
    out = []
    for f in folders:
        f = Path(f)
        s = read_summary(f)
        if s["scenario"] in registry.SUITES or "parts" in s:
            for part, info in s["parts"].items():
                out.append((f / info["folder"], read_summary(f / info["folder"])))
        else:
            out.append((f, s))
    return out


def _figures(folder: Path, summary: Mapping[str, Any]) -> list[Path]:
    name = summary["scenario"]
    if name not in registry.PROTOCOLS:
        raise UserError(f"{folder}: scenario {name!r} is not known to this musclesim; "
                        f"known: {', '.join(registry.PROTOCOLS)}")
    mod = registry.PROTOCOLS[name]
    try:
        series = {r["id"]: read_series(folder / r["file"]) for r in summary["runs"]}
    except OSError as exc:
        raise UserError(f"{folder}: a series file cannot be read ({exc}); rerun the scenario") from None
    (folder / "figures").mkdir(exist_ok=True)
    with warnings.catch_warnings():
        # the drawing library's notes on an empty panel (a subject whose trials were all skipped, a
        # curve of NaN from a failed variant): the figure is still right, and a user cannot act on them
        warnings.filterwarnings("ignore", message=r"No artists with labels found", category=UserWarning)
        warnings.filterwarnings("ignore", message=r"(Data has no positive values|Attempt(ed)? to set non-positive)",
                                category=UserWarning)
        warnings.filterwarnings("ignore", message=r"All-NaN (slice|axis) encountered", category=RuntimeWarning)
        return [folder / p for p in mod.figures(folder, summary, series)]


#: the documents a report refers to, shipped with the package (musclesim.resources.doc_path)
_DOCS = ("models", "coupling")


def _model_card_link(md_path: Path) -> str:
    """A Markdown link to the model card that works wherever the report is read.

    A report inside a results folder gets its own copy of the shipped documents in ``docs/`` (so
    the folder stays self-contained when it is moved or shared, and the protocols' notes that cite
    ``docs/models.md`` resolve relative to it); a report written elsewhere links to the copy the
    installed package carries."""
    folder = md_path.parent
    if not (folder / "summary.json").is_file():
        card = resources.doc_path("models").resolve()
        return f"[{card.name}]({card.as_uri()})"
    (folder / "docs").mkdir(exist_ok=True)
    for name in _DOCS:
        atomic_write_text(folder / "docs" / f"{name}.md", resources.doc_path(name).read_text(encoding="utf-8"))
    return "[docs/models.md](docs/models.md)"


#: what a summary.json edited by hand (a value of another type, a missing entry) makes the report raise
_LAYOUT_ERRORS = (KeyError, TypeError, ValueError, IndexError, AttributeError)


def build(folders: list[Path], md_path: Path, *, display_root: Path | None = None,
          saved: bool = False) -> Path:
    """Rebuild figures in every scenario folder of ``folders`` and write the report to ``md_path``.

    ``saved``: the folders are saved results that may have been edited since (``musclesim report``):
    a summary.json that does not have the layout musclesim writes is a :class:`UserError` naming
    it, not a traceback."""
    catch = _LAYOUT_ERRORS if saved else ()
    try:
        entries = expand(folders)
    except catch as exc:
        raise UserError(f"{', '.join(map(str, folders))}: a summary.json does not have the layout musclesim "
                        f"writes ({type(exc).__name__}: {exc}); rerun the scenario or restore the file") from None
    md_path = Path(md_path)
    base = md_path.parent
    sections = []
    n_checks = n_hold = 0
    total_wall = 0.0
    for folder, s in entries:
        try:
            n_checks += len(s["checks"])
            n_hold += sum(bool(c["holds"]) for c in s["checks"])
            total_wall += float(s["wall_seconds"])
            sections.append(_section(folder, s, base))
        except catch as exc:
            raise UserError(f"{folder / 'summary.json'}: does not have the layout musclesim writes "
                            f"({type(exc).__name__}: {exc}); rerun the scenario or restore the file") from None
    causes: dict[str, int] = {}
    for _, s in entries:
        for c in s["checks"]:
            if not c["holds"]:
                causes[str(c.get("cause"))] = causes.get(str(c.get("cause")), 0) + 1
    cause_line = ("Causes of the conclusions that do not hold (each row's **Cause**; musclesim/experiments/causes.py): "
                  + ", ".join(f"{k} {v}" for k, v in sorted(causes.items())) + ".") if causes else ""
    head = ["# musclesim report", "",
            f"Results: {', '.join(str(display_root or f) for f in folders)}. Figures and this file are made "
            f"from summary.json and the series CSVs; `musclesim report` rebuilds them without re-simulating.",
            "",
            f"**{n_hold} of {n_checks} published conclusions tested hold in our data.** "
            f"Total simulation wall time {total_wall:.1f} s. Where our numbers differ from the thesis, "
            f"the model card ({_model_card_link(md_path)}) says why.", ""] + ([cause_line, ""] if cause_line else [])
    atomic_write_text(md_path, "\n".join(head + sections) + "\n")
    return md_path


def _section(folder: Path, s: Mapping[str, Any], base: Path) -> str:
    """One scenario's part of the report (its figures are rebuilt last, once the text is made)."""
    mod = registry.PROTOCOLS.get(s["scenario"])
    rows = comparison_rows(s)
    quick = s["parameters"].get("quick", False)
    lines = [f"## {s['scenario']}: {s.get('description', '')}", "",
             f"Source: {s['parameters']['config'].get('source', '')}. Models: {', '.join(s['models'])}. "
             f"Wall time {s['wall_seconds']:.1f} s, seed {s['seed']}, musclesim {s['version']}"
             f"{', **--quick (reduced fidelity)**' if quick else ''}.", ""]
    ens = ensemble_note(s)
    if s.get("ensemble", {}).get("checks"):  # a column: how often each conclusion holds in the ensemble
        extra = [""] * len(s["thesis"]) + [ensemble_cell(c) for c in s["checks"]]
        rows = [r + (x,) for r, x in zip(rows, extra)]
        lines += ["| quantity | thesis | ours | agrees? | holds in the ensemble |", "|---|---|---|---|---|"]
    else:
        lines += ["| quantity | thesis | ours | agrees? |", "|---|---|---|---|"]
    lines += [f"| {' | '.join(_cell(x) for x in r)} |" for r in rows]
    lines.append("")
    if ens:
        lines += [ens, ""]
    skipped = s.get("checks_skipped", [])
    for sk in skipped:
        lines.append(f"- not tested: {sk['claim']} [{sk['source']}] -- {sk['reason']}")
    if skipped:
        lines.append("")
    if mod is not None:  # an unknown scenario is refused by _figures below
        lines += [mod.notes(s), ""]
        srs = srs_compare.notes(s)  # hill_srs vs Huxley, where both ran (every scenario, Exp 3 included)
        if srs:
            lines += [srs, ""]
    for fig in _figures(folder, s):
        rel = os.path.relpath(fig, base)
        lines += [f"![{fig.stem}]({rel})", ""]
    return "\n".join(lines)
