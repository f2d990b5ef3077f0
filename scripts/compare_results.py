"""Compare two results folders of `musclesim run` field by field, bit for bit.

    python scripts/compare_results.py BEFORE AFTER

Every ``summary.json`` (the top level and each experiment sub-folder) is compared leaf by leaf:
numbers by their exact value (JSON keeps the shortest repr of a float64, so equal text is equal
bits), strings, booleans and nulls by equality, lists by length and element. Keys that hold wall
times or clock readings (a name containing ``wall``, ``elapsed``, ``timestamp``, ``started`` or
``finished``) are skipped and listed. Every ``series/*.csv`` is compared byte for byte. Files present
on one side only are differences. Figures and report.md are not compared (the report quotes the
summaries; PNG files carry renderer metadata).

Prints one line per difference (first 50) and a tally; exit status 0 when nothing differs, 1 when
something does, 2 on bad arguments.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

SKIP_PARTS = ("wall", "elapsed", "timestamp", "started", "finished")


def _skipped(key: str) -> bool:
    k = key.lower()
    return any(p in k for p in SKIP_PARTS)


def compare_json(a, b, where: str, diffs: list[str], skipped: set[str]) -> int:
    """Append the differences between ``a`` and ``b`` to ``diffs``; return the leaves compared."""
    if isinstance(a, dict) and isinstance(b, dict):
        n = 0
        for k in sorted(set(a) | set(b)):
            path = f"{where}.{k}"
            if _skipped(k):
                skipped.add(k)
                continue
            if k not in a or k not in b:
                diffs.append(f"{path}: only in {'after' if k not in a else 'before'}")
                continue
            n += compare_json(a[k], b[k], path, diffs, skipped)
        return n
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            diffs.append(f"{where}: length {len(a)} != {len(b)}")
            return 1
        return sum(compare_json(x, y, f"{where}[{i}]", diffs, skipped) for i, (x, y) in enumerate(zip(a, b)))
    # leaves: bool before int (True == 1 in Python), floats by exact value
    if type(a) is not type(b) and not (isinstance(a, (int, float)) and isinstance(b, (int, float))
                                       and not isinstance(a, bool) and not isinstance(b, bool)):
        diffs.append(f"{where}: {a!r} != {b!r} (types differ)")
    elif a != b:
        diffs.append(f"{where}: {a!r} != {b!r}")
    return 1


def main(argv: list[str]) -> int:
    if len(argv) != 2 or not all(Path(p).is_dir() for p in argv):
        print("usage: compare_results.py BEFORE_DIR AFTER_DIR (two results folders)", file=sys.stderr)
        return 2
    before, after = (Path(p) for p in argv)
    diffs: list[str] = []
    skipped: set[str] = set()
    n_json = n_leaves = n_csv = n_bytes = 0
    names = {p.relative_to(before) for p in before.rglob("*") if p.is_file()}
    names |= {p.relative_to(after) for p in after.rglob("*") if p.is_file()}
    for rel in sorted(names):
        if rel.name != "summary.json" and rel.suffix != ".csv":
            continue
        pa, pb = before / rel, after / rel
        if not pa.exists() or not pb.exists():
            diffs.append(f"{rel}: only in {'after' if not pa.exists() else 'before'}")
            continue
        if rel.name == "summary.json":
            n_json += 1
            n_leaves += compare_json(json.loads(pa.read_text()), json.loads(pb.read_text()), str(rel),
                                     diffs, skipped)
        else:
            n_csv += 1
            da, db = pa.read_bytes(), pb.read_bytes()
            n_bytes += len(da)
            if da != db:
                diffs.append(f"{rel}: contents differ ({len(da)} vs {len(db)} bytes)")
    for d in diffs[:50]:
        print("DIFF", d)
    if len(diffs) > 50:
        print(f"... and {len(diffs) - 50} more")
    print(f"summary.json files: {n_json}, leaves compared: {n_leaves}, skipped keys: {sorted(skipped)}")
    print(f"series CSVs: {n_csv}, bytes compared: {n_bytes}")
    print(f"differences: {len(diffs)}")
    return 1 if diffs else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
