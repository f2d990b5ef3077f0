"""Compare two results folders of `musclesim run` field by field: bit for bit, or to a relative tolerance.

    python scripts/compare_results.py BEFORE AFTER [--rel 1e-12] [--skip KEY ...]

Used to show that a refactoring leaves the results unchanged (docs/guide/scenarios.md, "Comparing
two runs"): run the same scenarios before and after, then compare the folders.

Every ``summary.json`` (the top level and each experiment sub-folder) is compared leaf by leaf:
numbers by their exact value (JSON keeps the shortest repr of a float64, so equal text is equal
bits), or with ``--rel R`` within ``|a - b| <= R max(|a|, |b|)``; strings, booleans and nulls by
equality, lists by length and element. A boolean that differs is a *verdict* change (a check's
``holds``, a comparison's ``agrees``) and is counted apart. Keys that hold wall times or clock
readings (a name containing ``wall``, ``elapsed``, ``timestamp``, ``started`` or ``finished``), and
those named with ``--skip`` (e.g. ``file``: the scenario file's path when the two runs come from two
checkouts), are skipped and listed. Every ``series/*.csv`` is compared byte for byte; with ``--rel`` a CSV whose
bytes differ is compared cell by cell, numbers within the tolerance. Files present on one side only
are differences. Figures and report.md are not compared (the report quotes the summaries; PNG files
carry renderer metadata).

Prints one line per difference (first 50), the largest relative difference of the numbers that were
not bit-equal, and a tally; exit status 0 when nothing differs beyond the tolerance, 1 when
something does, 2 on bad arguments.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

SKIP_PARTS = ("wall", "elapsed", "timestamp", "started", "finished")


def _skipped(key: str, extra: frozenset[str] = frozenset()) -> bool:
    k = key.lower()
    return key in extra or any(p in k for p in SKIP_PARTS)


@dataclass
class Tally:
    """What a comparison found: ``diffs`` (one line each), ``verdicts`` (booleans that differ),
    ``max_rel`` (largest relative difference of two numbers that were not bit-equal, within the
    tolerance or not), ``skipped`` keys."""

    rel: float = 0.0
    skip: frozenset[str] = frozenset()
    diffs: list[str] = field(default_factory=list)
    verdicts: list[str] = field(default_factory=list)
    skipped: set[str] = field(default_factory=set)
    max_rel: float = 0.0
    leaves: int = 0
    inexact: int = 0

    def number(self, a: float, b: float, where: str) -> None:
        """Compare two numbers (NaN equals NaN; an infinity only itself)."""
        if a == b or (isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b)):
            return
        scale = max(abs(a), abs(b))
        r = abs(a - b) / scale if math.isfinite(scale) and scale > 0 else math.inf
        self.inexact += 1
        self.max_rel = max(self.max_rel, r)
        if not r <= self.rel:
            self.diffs.append(f"{where}: {a!r} != {b!r} (relative {r:.3g})")


def compare_json(a, b, where: str, t: Tally) -> None:
    """Add the differences between JSON values ``a`` and ``b`` to ``t``."""
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            path = f"{where}.{k}"
            if _skipped(k, t.skip):
                t.skipped.add(k)
                continue
            if k not in a or k not in b:
                t.diffs.append(f"{path}: only in {'after' if k not in a else 'before'}")
                continue
            compare_json(a[k], b[k], path, t)
        return
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            t.diffs.append(f"{where}: length {len(a)} != {len(b)}")
            t.leaves += 1
            return
        for i, (x, y) in enumerate(zip(a, b)):
            compare_json(x, y, f"{where}[{i}]", t)
        return
    t.leaves += 1
    num = (int, float)
    if isinstance(a, bool) or isinstance(b, bool):  # bool before int (True == 1 in Python)
        if a is not b:
            line = f"{where}: {a!r} != {b!r}"
            t.diffs.append(line + (" (verdict)" if isinstance(a, bool) and isinstance(b, bool) else " (types differ)"))
            if isinstance(a, bool) and isinstance(b, bool):
                t.verdicts.append(line)
    elif isinstance(a, num) and isinstance(b, num):
        t.number(a, b, where)
    elif type(a) is not type(b):
        t.diffs.append(f"{where}: {a!r} != {b!r} (types differ)")
    elif a != b:
        t.diffs.append(f"{where}: {a!r} != {b!r}")


def _cell(text: str) -> float | None:
    try:
        return float(text)
    except ValueError:
        return None


def compare_csv(pa: Path, pb: Path, rel_path: str, t: Tally) -> None:
    """Byte for byte; if they differ and a tolerance is set, cell by cell."""
    da, db = pa.read_bytes(), pb.read_bytes()
    if da == db:
        return
    if t.rel <= 0.0:
        t.diffs.append(f"{rel_path}: contents differ ({len(da)} vs {len(db)} bytes)")
        return
    ra = list(csv.reader(da.decode().splitlines()))
    rb = list(csv.reader(db.decode().splitlines()))
    if len(ra) != len(rb):
        t.diffs.append(f"{rel_path}: {len(ra)} vs {len(rb)} rows")
        return
    for i, (x, y) in enumerate(zip(ra, rb)):
        if len(x) != len(y):
            t.diffs.append(f"{rel_path}: row {i}: {len(x)} vs {len(y)} columns")
            return
        for j, (u, v) in enumerate(zip(x, y)):
            if u == v:
                continue
            fu, fv = _cell(u), _cell(v)
            if fu is None or fv is None:
                t.diffs.append(f"{rel_path}: row {i} column {j}: {u!r} != {v!r}")
            else:
                t.number(fu, fv, f"{rel_path}: row {i} column {j}")


def compare(before: Path, after: Path, rel: float = 0.0, skip: tuple[str, ...] = ()) -> tuple[Tally, dict[str, int]]:
    """Compare two results folders; returns the tally and the counts of files and CSV bytes."""
    t = Tally(rel=rel, skip=frozenset(skip))
    counts = {"summary.json": 0, "csv": 0, "csv_bytes": 0}
    names = {p.relative_to(before) for p in before.rglob("*") if p.is_file()}
    names |= {p.relative_to(after) for p in after.rglob("*") if p.is_file()}
    for rel_path in sorted(names):
        if rel_path.name != "summary.json" and rel_path.suffix != ".csv":
            continue
        pa, pb = before / rel_path, after / rel_path
        if not pa.exists() or not pb.exists():
            t.diffs.append(f"{rel_path}: only in {'after' if not pa.exists() else 'before'}")
            continue
        if rel_path.name == "summary.json":
            counts["summary.json"] += 1
            compare_json(json.loads(pa.read_text()), json.loads(pb.read_text()), str(rel_path), t)
        else:
            counts["csv"] += 1
            counts["csv_bytes"] += pa.stat().st_size
            compare_csv(pa, pb, str(rel_path), t)
    return t, counts


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("before", type=Path)
    ap.add_argument("after", type=Path)
    ap.add_argument("--rel", type=float, default=0.0, metavar="R",
                    help="relative tolerance for numbers (default 0: bit for bit)")
    ap.add_argument("--skip", action="append", default=[], metavar="KEY", help="a summary key not to compare (repeatable)")
    try:
        a = ap.parse_args(argv)
    except SystemExit as exc:
        return 2 if exc.code else 0
    if not (a.before.is_dir() and a.after.is_dir()) or not (math.isfinite(a.rel) and a.rel >= 0.0):
        print("usage: compare_results.py BEFORE_DIR AFTER_DIR [--rel R] (two results folders, R >= 0)", file=sys.stderr)
        return 2
    t, counts = compare(a.before, a.after, a.rel, tuple(a.skip))
    for d in t.diffs[:50]:
        print("DIFF", d)
    if len(t.diffs) > 50:
        print(f"... and {len(t.diffs) - 50} more")
    print(f"summary.json files: {counts['summary.json']}, leaves compared: {t.leaves}, skipped keys: {sorted(t.skipped)}")
    print(f"series CSVs: {counts['csv']}, bytes: {counts['csv_bytes']}")
    print(f"numbers not bit-equal: {t.inexact}, largest relative difference: {t.max_rel:.3g} (tolerance {a.rel:g})")
    print(f"verdict changes: {len(t.verdicts)}")
    print(f"differences: {len(t.diffs)}")
    return 1 if t.diffs else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
