"""Figures and the Markdown report, made only from saved results (summary.json + series CSVs).

``build([folder, ...], md_path)`` regenerates every figure of every scenario folder (a suite folder
stands for its parts) and writes one report a researcher reads in minutes: first the headline (how
many published conclusions hold, do not hold or are inconclusive, per experiment, and their causes);
then per scenario one line per published conclusion (``claim | thesis | ours | verdict | cause``),
the table ``quantity | thesis | ours | agrees?`` of its published values, and its evidence once (the
criteria, the numbers and the causes' reasoning, collapsed). No table row is longer than
:data:`MAX_ROW` characters. A check's verdict is its ``verdict`` field where present, else read from
``holds`` (:func:`verdict`). A protocol module adds its figures through its ``figures()`` function
and prose through ``notes(summary) -> str`` (:mod:`musclesim.experiments.protocol`).
"""

from __future__ import annotations

import math
import os
import re
import warnings
from pathlib import Path
from typing import Any, Mapping

from .. import resources
from ..experiments import registry, srs_compare
from ..experiments.base import VERDICTS, agrees, verdict_of
from ..io import UserError, atomic_write_text, read_series, read_summary

__all__ = ["build", "expand", "comparison_rows", "claim_rows", "value_rows", "evidence_block", "headline", "verdict",
           "cause_phrase", "agrees", "fmt", "ensemble_cell", "ensemble_note", "VERDICT_TEXT", "CAUSE_PHRASES", "MAX_ROW"]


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


#: how the report writes the three verdicts (:data:`musclesim.experiments.base.VERDICTS`, headline order)
VERDICT_TEXT = {"holds": "holds", "does_not_hold": "does not hold", "inconclusive": "inconclusive"}
assert tuple(VERDICT_TEXT) == VERDICTS

#: each cause of experiments/causes.py in a phrase (the report's "cause" column)
CAUSE_PHRASES = {
    "physics": "the models as the thesis states them cannot do it",
    "seed_gap": "hinges on a value the sources do not give",
    "seed_inconsistent": "the thesis's own numbers disagree",
    "protocol_reading": "depends on how an ambiguous protocol is read",
    "numerics": "discretisation or solver",
    "tolerance": "within reach of the agreement band",
}

#: no table row of the report is longer than this (characters); a longer cell is cut, and what it
#: held is in the experiment's evidence block
MAX_ROW = 600
_CLAIM_CHARS, _OURS_CHARS, _CAUSE_CHARS = 200, 150, 100


def verdict(check: Mapping[str, Any]) -> str:
    """The check's verdict, one of :data:`VERDICT_TEXT`'s keys: its ``verdict`` where the summary has one,
    else from ``holds`` (True: holds, False: does not hold, None: inconclusive); the rule is
    :func:`musclesim.experiments.base.verdict_of`."""
    return verdict_of(check)


def _numbers(nums: Mapping[str, Any]) -> str:
    return "; ".join(f"{k} = {fmt(v)}" for k, v in nums.items())


def _cut(text: str, n: int) -> str:
    """``text`` in at most ``n`` characters (cut at a word, with an ellipsis)."""
    text = " ".join(str(text).split())
    if len(text) <= n:
        return text
    return text[: n - 1].rsplit(" ", 1)[0].rstrip(";,:") + "…"


def cause_phrase(check: Mapping[str, Any]) -> str:
    """The cause of a conclusion that does not hold, in a phrase ("" for one that holds); an
    inconclusive one gives its reason."""
    if verdict(check) == "inconclusive" and check.get("inconclusive_because"):
        return f"inconclusive: {check['inconclusive_because']}"
    if verdict(check) == "holds" or "cause" not in check:
        return ""
    cause = check.get("cause")
    if not cause:
        return "not analysed"
    also = f" (also {', '.join(check['also'])})" if check.get("also") else ""
    return f"{cause}: {CAUSE_PHRASES.get(cause, cause)}{also}"


def value_rows(summary: Mapping[str, Any]) -> list[tuple[str, str, str, str]]:
    """Rows ``(quantity, thesis, ours, agrees?)``: one per published value in ``summary['thesis']``."""
    rows = []
    results = summary["results"]
    for key, entry in summary["thesis"].items():
        ours = results.get(key)
        note = f" ({entry['note']})" if entry.get("note") else ""
        tol = f", tolerance {100 * entry['rel_tol']:g} %" if entry["compare"] == "rel" and "rel_tol" in entry else ""
        rows.append((_cut(f"{entry['quantity']} [{entry['source']}]{note}", _CLAIM_CHARS),
                     _cut(fmt(entry["value"], entry["unit"]), _OURS_CHARS),
                     _cut(fmt(ours, entry["unit"]), _OURS_CHARS),
                     _yes_no(agrees(entry, ours)) + (f" ({entry['compare']}{tol})" if entry["compare"] != "none" else "")))
    return rows


def claim_rows(summary: Mapping[str, Any]) -> list[tuple[str, str, str, str, str]]:
    """Rows ``(claim, thesis, ours, verdict, cause)``: one line per published conclusion in
    ``summary['checks']``. The criterion, the full numbers and the causes' reasoning are not
    repeated here: they are in the experiment's evidence block (:func:`evidence_block`)."""
    rows = []
    for c in summary["checks"]:
        v = verdict(c)
        rows.append((_cut(c["claim"], _CLAIM_CHARS),
                     f"holds [{c['source']}]",
                     _cut(_numbers(c.get("numbers", {})), _OURS_CHARS),
                     VERDICT_TEXT[v] if v == "holds" else f"**{VERDICT_TEXT[v]}**",
                     _cut(cause_phrase(c), _CAUSE_CHARS)))
    return rows


def comparison_rows(summary: Mapping[str, Any]) -> list[tuple[str, ...]]:
    """Every table row of one scenario: :func:`value_rows`, then :func:`claim_rows`."""
    return [*value_rows(summary), *claim_rows(summary)]


def evidence_block(summary: Mapping[str, Any]) -> str:
    """The evidence of one experiment, once: per conclusion its criterion, our numbers and (where it
    does not hold) the cause's reasoning, then one table of every number the causes cite (a number
    several conclusions cite is listed once), in a collapsed ``<details>`` block ("" without checks)."""
    checks = summary["checks"]
    if not checks:
        return ""
    items, cited, seen = [], {}, set()
    for c in checks:
        why = ""
        if verdict(c) == "inconclusive" and c.get("inconclusive_because"):
            why = f" Inconclusive: {' '.join(str(c['inconclusive_because']).split())}."
        if verdict(c) != "holds" and c.get("why"):
            why += f" Why ({c.get('cause') or 'not analysed'}): {' '.join(str(c['why']).split())}"
        items.append(f"- *{c['claim']}* [{c['source']}] — {VERDICT_TEXT[verdict(c)]}. Criterion: {c['criterion']}; "
                     f"ours: {_numbers(c.get('numbers', {})) or 'n/a'}.{why}")
        for k, x in (c.get("evidence") or {}).items():
            text = fmt(x)
            if (k, text) in seen:
                continue
            seen.add((k, text))
            cited.setdefault(k, []).append((c.get("id", c["claim"]), text))
    table = []
    if cited:
        table = ["", "| number the causes cite | value |", "|---|---|"]
        for k, vals in cited.items():
            for cid, text in vals:
                name = k if len(vals) == 1 else f"{k} ({cid})"
                table.append(_row([_cut(name, 120), text]))
    return "\n".join(["<details>", "<summary>Evidence: the criterion and our numbers behind each verdict, "
                       "and the reasoning of each cause</summary>", "", *items, *table, "", "</details>"])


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


def _row(cells: tuple[str, ...] | list[str]) -> str:
    """One Markdown table row of ``cells``, at most :data:`MAX_ROW` characters (the longest cell is
    cut until it fits; the cells are already short, this is the guarantee)."""
    cells = [_cell(" ".join(str(c).split())) for c in cells]
    while True:
        row = f"| {' | '.join(cells)} |"
        over = len(row) - MAX_ROW
        if over <= 0:
            return row
        i = max(range(len(cells)), key=lambda j: len(cells[j]))
        cells[i] = _cell(_cut(cells[i].replace("\\|", "|"), max(1, len(cells[i]) - over - 2)))


def _fit_rows(text: str) -> str:
    """Every Markdown table row of ``text`` (the protocols' notes included) cut to :data:`MAX_ROW`."""
    out = []
    for line in text.split("\n"):
        if line.startswith("|") and len(line) > MAX_ROW:
            cells = re.split(r"(?<!\\)\|", line.strip())[1:-1]
            line = _row([c.strip().replace("\\|", "|") for c in cells])
        out.append(line)
    return "\n".join(out)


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


def headline(entries: list[tuple[Path, Mapping[str, Any]]]) -> list[str]:
    """The report's first lines: the count of each verdict over every published conclusion, a table
    with one row per experiment, and the causes of those that do not hold."""
    counts = {v: 0 for v in VERDICTS}
    causes: dict[str, int] = {}
    rows = []
    for _, s in entries:
        per = {v: 0 for v in VERDICTS}
        for c in s["checks"]:
            v = verdict(c)
            per[v] += 1
            if v == "does_not_hold":
                causes[str(c.get("cause"))] = causes.get(str(c.get("cause")), 0) + 1
        for v in VERDICTS:
            counts[v] += per[v]
        judged = [agrees(e, s["results"].get(k)) for k, e in s["thesis"].items()]
        judged = [a for a in judged if a is not None]
        values = f"{sum(judged)} of {len(judged)}" if judged else "none compared"
        rows.append(_row([f"{s['scenario']}: {_cut(s.get('description', ''), 200)}",
                          *(str(per[v]) if s["checks"] else "-" for v in VERDICTS), values]))
    n = sum(counts.values())
    lines = [f"**{counts['holds']} of {n} published conclusions tested hold in our data.** "
             f"{counts['does_not_hold']} do not hold, {counts['inconclusive']} are inconclusive.", "",
             "| experiment | holds | does not hold | inconclusive | published values that agree |",
             "|---|---|---|---|---|", *rows, ""]
    if causes:
        lines += ["Causes of the conclusions that do not hold (musclesim/experiments/causes.py): "
                  + "; ".join(f"{k} {v} ({CAUSE_PHRASES.get(k, 'not analysed')})" for k, v in sorted(causes.items()))
                  + ".", ""]
    return lines


def build(folders: list[Path], md_path: Path, *, display_root: Path | None = None,
          saved: bool = False) -> Path:
    """Rebuild figures in every scenario folder of ``folders`` and write the report to ``md_path``:
    the headline (:func:`headline`), then one section per scenario (its conclusions, one line each;
    its published values; its evidence once, collapsed; notes and figures).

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
    total_wall = 0.0
    for folder, s in entries:
        try:
            total_wall += float(s["wall_seconds"])
            sections.append(_section(folder, s, base))
        except catch as exc:
            raise UserError(f"{folder / 'summary.json'}: does not have the layout musclesim writes "
                            f"({type(exc).__name__}: {exc}); rerun the scenario or restore the file") from None
    try:
        top = headline(entries)
    except catch as exc:
        raise UserError(f"{', '.join(map(str, folders))}: a summary.json does not have the layout musclesim "
                        f"writes ({type(exc).__name__}: {exc}); rerun the scenario or restore the file") from None
    head = ["# musclesim report", "", *top,
            f"Results: {', '.join(str(display_root or f) for f in folders)}; total simulation wall time "
            f"{total_wall:.1f} s. Figures and this file are made from summary.json and the series CSVs; "
            f"`musclesim report` rebuilds them without re-simulating. Where our numbers differ from the "
            f"thesis, the model card ({_model_card_link(md_path)}) says why.", ""]
    atomic_write_text(md_path, _fit_rows("\n".join(head + sections)) + "\n")
    return md_path


def _versions(s: Mapping[str, Any]) -> str:
    """`` (mujoco 4.2.0, numba 0.68.1, ...)``: the versions summary.json records ("" in older ones)."""
    v = {k: x for k, x in (s.get("versions") or {}).items() if k != "musclesim"}
    return f" ({', '.join(f'{k} {x}' for k, x in v.items())})" if v else ""


def _section(folder: Path, s: Mapping[str, Any], base: Path) -> str:
    """One scenario's part of the report (its figures are rebuilt last, once the text is made)."""
    mod = registry.PROTOCOLS.get(s["scenario"])
    quick = s["parameters"].get("quick", False)
    lines = [f"## {s['scenario']}: {s.get('description', '')}", "",
             f"Source: {s['parameters']['config'].get('source', '')}. Models: {', '.join(s['models'])}. "
             f"Wall time {s['wall_seconds']:.1f} s, seed {s['seed']}, musclesim {s['version']}{_versions(s)}"
             f"{', **--quick (reduced fidelity)**' if quick else ''}.", ""]
    claims = claim_rows(s)
    if claims:
        head = ["claim", "thesis", "ours", "verdict", "cause"]
        if s.get("ensemble", {}).get("checks"):  # a column: how often each conclusion holds in the ensemble
            head.append("holds in the ensemble")
            claims = [r + (ensemble_cell(c),) for r, c in zip(claims, s["checks"])]
        lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        lines += [_row(r) for r in claims]
        lines.append("")
    values = value_rows(s)
    if values:
        lines += ["Published values:", "", "| quantity | thesis | ours | agrees? |", "|---|---|---|---|"]
        lines += [_row(r) for r in values]
        lines.append("")
    evidence = evidence_block(s)
    if evidence:
        lines += [evidence, ""]
    ens = ensemble_note(s)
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
