#!/usr/bin/env python3
"""Splice generated tables into the Markdown docs; ``--check`` fails on a stale page.

A page asks for a table with two marker lines::

    <!-- generated: bench/results/bench_coupling.json coupling -->
    (anything here is replaced)
    <!-- end generated -->

The first word after ``generated:`` is a JSON file relative to the repository root, the second a
key of its ``tables`` object (written by ``bench/_record.py:save`` or by a script that writes
the same shape). ``python scripts/doc_tables.py`` rewrites every page under ``docs/`` and the
README; ``--check`` rewrites nothing and exits 1, naming each page and table that differs, when a
documented number no longer matches its source.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
MARK = re.compile(r"(<!-- generated: (\S+) (\S+) -->\n)(.*?)(<!-- end generated -->)", re.S)


def pages(root: Path = ROOT) -> list[Path]:
    """The pages that carry generated tables: README.md and docs/ (not the docs build's outputs,
    ``_build`` and ``_generated``, which hold copies the tutorials write)."""
    return sorted(p for p in [root / "README.md", *(root / "docs").rglob("*.md")]
                  if p.is_file() and not {"_build", "_generated"} & set(p.parts))


def render(text: str, root: Path = ROOT, where: str = "") -> tuple[str, list[str]]:
    """Return ``text`` with every generated block filled, and a list of errors."""
    errors: list[str] = []
    cache: dict[str, dict] = {}

    def fill(m: re.Match) -> str:
        src, key = m.group(2), m.group(3)
        if src not in cache:
            try:
                cache[src] = json.loads((root / src).read_text())
            except (OSError, ValueError) as exc:
                errors.append(f"{where}: generated table source {src}: {exc}")
                return m.group(0)
        tables = cache[src].get("tables", {})
        if key not in tables:
            errors.append(f"{where}: {src} has no table {key!r} (has: {', '.join(sorted(tables)) or 'none'})")
            return m.group(0)
        return m.group(1) + tables[key].rstrip() + "\n" + m.group(5)

    return MARK.sub(fill, text), errors


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="change nothing; exit 1 if a page is stale")
    args = ap.parse_args(argv)
    stale, errors = [], []
    for page in pages():
        old = page.read_text()
        new, errs = render(old, ROOT, str(page.relative_to(ROOT)))
        errors += errs
        if new != old:
            stale.append(str(page.relative_to(ROOT)))
            if not args.check:
                page.write_text(new)
    for e in errors:
        print(f"doc_tables: {e}", file=sys.stderr)
    if args.check and stale:
        print("doc_tables: stale generated tables in " + ", ".join(stale)
              + " (run: python scripts/doc_tables.py)", file=sys.stderr)
        return 1
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
