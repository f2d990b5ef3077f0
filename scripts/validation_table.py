#!/usr/bin/env python3
"""Write the kind table and the figures of a ``musclesim run validation`` results folder into the docs:
``docs/data/validation.json`` (the shape ``scripts/doc_tables.py`` splices into docs/guide/kirsch1994.md
and herzog_leonard2002.md) and ``docs/images/validation/*.png``.

    musclesim run validation --out RESULTS
    python scripts/validation_table.py RESULTS [--force]
    python scripts/doc_tables.py

The table is rendered by ``musclesim.experiments.validation_common.kind_table`` and each scenario's
by its ``notes()`` -- the functions that write them into the run's report.md. Refuses a ``--quick``
run and existing outputs without ``--force``.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "docs" / "data" / "validation.json"
IMAGES = ROOT / "docs" / "images" / "validation"
#: the figures the docs pages show (the others are in every run's report)
DOC_FIGURES = (("kirsch1994", "kirsch1994_fig12.png"), ("kirsch1994", "kirsch1994_fig3.png"),
               ("herzog_leonard2002", "herzog_leonard2002_27mm_per_s.png"),
               ("herzog_leonard2002", "herzog_leonard2002_enhancement.png"))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", type=Path, help="results folder of 'musclesim run validation'")
    ap.add_argument("--force", action="store_true", help="overwrite docs/data/validation.json and the images")
    a = ap.parse_args(argv)
    from musclesim.experiments import herzog_leonard2002, kirsch1994
    from musclesim.experiments.validation_common import kind_table

    try:
        s = json.loads((a.results / "summary.json").read_text())
        parts = {p: json.loads((a.results / p / "summary.json").read_text()) for p in ("kirsch1994", "herzog_leonard2002")}
    except (OSError, ValueError) as exc:
        print(f"validation_table: cannot read {a.results}: {exc}", file=sys.stderr)
        return 1
    if s.get("scenario") != "validation":
        print(f"validation_table: {a.results} is a {s.get('scenario')!r} run, not validation", file=sys.stderr)
        return 1
    if s["parameters"].get("quick"):
        print("validation_table: a --quick run; the docs quote the default fidelity", file=sys.stderr)
        return 1
    if (OUT.exists() or any(IMAGES.glob("*.png"))) and not a.force:
        print(f"validation_table: {OUT} or {IMAGES} exists; use --force to overwrite", file=sys.stderr)
        return 1
    k, h = parts["kirsch1994"], parts["herzog_leonard2002"]
    stamp = (f"*From `musclesim run validation` (seed {s['seed']}, musclesim {s['version']}), "
             f"{s['wall_seconds']:.0f} s wall; written by scripts/validation_table.py*")
    tables = {"kinds": kind_table(k["results"], h["results"], s["models"]),
              "kirsch1994": kirsch1994.notes(k), "herzog_leonard2002": herzog_leonard2002.notes(h)}
    checks = {p: [{"id": c["id"], "model": c.get("model"), "holds": c["holds"], "cause": c.get("cause")}
                  for c in ps["checks"]] for p, ps in parts.items()}
    payload = {"source": "musclesim run validation", "seed": s["seed"], "wall_seconds": s["wall_seconds"],
               "checks": checks, "tables": {n: t.rstrip() + "\n\n" + stamp for n, t in tables.items()}}
    OUT.parent.mkdir(parents=True, exist_ok=True)
    tmp = OUT.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(payload, indent=1) + "\n")
    os.replace(tmp, OUT)
    IMAGES.mkdir(parents=True, exist_ok=True)
    for p, name in DOC_FIGURES:
        shutil.copyfile(a.results / p / "figures" / name, IMAGES / name)
    print(f"wrote {OUT} and {IMAGES}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
