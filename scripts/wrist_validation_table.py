#!/usr/bin/env python3
"""Write the tables of a ``musclesim run wrist_validation`` results folder into
``docs/data/wrist_validation.json`` (the shape ``scripts/doc_tables.py`` splices into docs/models.md).

    musclesim run wrist_validation --out RESULTS
    python scripts/wrist_validation_table.py RESULTS [--force]
    python scripts/doc_tables.py

The tables are rendered by ``musclesim.experiments.wrist_validation.tables`` (its ``tables`` hook) -- the same function
that writes them into the run's report.md -- so the docs and the report cannot disagree. Refuses a
``--quick`` run and an existing file without ``--force``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "docs" / "data" / "wrist_validation.json"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", type=Path, help="results folder of 'musclesim run wrist_validation'")
    ap.add_argument("--force", action="store_true", help="overwrite docs/data/wrist_validation.json")
    ap.add_argument("--out", type=Path, default=OUT)
    a = ap.parse_args(argv)
    from musclesim.experiments.wrist_validation import tables

    path = a.results / "summary.json"
    try:
        s = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        print(f"wrist_validation_table: cannot read {path}: {exc}", file=sys.stderr)
        return 1
    if s.get("scenario") != "wrist_validation":
        print(f"wrist_validation_table: {path} is a {s.get('scenario')!r} run, not wrist_validation", file=sys.stderr)
        return 1
    if s["parameters"].get("quick"):
        print(f"wrist_validation_table: {path} is a --quick run; the docs quote the default fidelity", file=sys.stderr)
        return 1
    if a.out.exists() and not a.force:
        print(f"wrist_validation_table: {a.out} exists; use --force to overwrite", file=sys.stderr)
        return 1
    r = s["results"]
    stamp = (f"*From `musclesim run wrist_validation` (seed {s['seed']}, musclesim {s['version']}), "
             f"{s['wall_seconds']:.0f} s wall; written by scripts/wrist_validation_table.py*")
    payload = {"source": "musclesim run wrist_validation", "seed": s["seed"], "wall_seconds": s["wall_seconds"],
               "checks": [{"id": c["id"], "holds": c["holds"], "numbers": c["numbers"]} for c in s["checks"]],
               "results": {k: r[k] for k in ("vaf_pct", "paper_loss", "profile_summary", "generator", "sensor",
                                             "sensor_modelled_in_fit") if k in r},
               "tables": {k: v.rstrip() + "\n\n" + stamp for k, v in tables(s).items()}}
    a.out.parent.mkdir(parents=True, exist_ok=True)
    tmp = a.out.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(payload, indent=1) + "\n")
    os.replace(tmp, a.out)
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
