#!/usr/bin/env python3
"""Write ``docs/data/srs_compare.json``: hill_srs (augmented stiffness) beside Huxley (intrinsic)
and Hill_expanded, from results folders of ``musclesim run`` that ran all three.

    python scripts/srs_compare_table.py RESULTS_DIR [RESULTS_DIR ...]
    python scripts/doc_tables.py        # splices the tables into docs/models.md ("hill_srs")

Each RESULTS_DIR holds a ``summary.json`` of exp1b, exp2a, exp2b or exp3 (a ``thesis`` folder: its
parts are found one level down). The numbers are read, never recomputed, through
:mod:`musclesim.experiments.srs_compare`, the same code that writes the report's lines.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))

from _record import markdown_table, save  # noqa: E402

from musclesim.experiments import srs_compare  # noqa: E402

MODELS = ("huxley", "hill_expanded", "hill_srs")
#: shown too where the folder ran it: the turnover variant (tau = 35 ms, our choice)
EXTRA = ("hill_srs_turnover",)


def _summaries(folders: list[Path]) -> dict[str, dict]:
    out = {}
    for f in folders:
        for p in [f / "summary.json", *sorted(f.glob("*/summary.json"))]:
            if p.is_file():
                s = json.loads(p.read_text())
                if s.get("scenario") in ("exp1b", "exp2a", "exp2b", "exp3"):
                    out[s["scenario"]] = s
    return out


def _g(x, fmt=".3g"):
    return "none" if x is None else format(x, fmt)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folders", nargs="+", type=Path)
    a = ap.parse_args(argv)
    found = _summaries(a.folders)
    tables, results = {}, {}
    for sc, s in sorted(found.items()):
        res = s["results"]
        c = srs_compare.results(sc, s["parameters"]["config"], res)
        if c is None:
            print(f"{sc}: skipped (needs {', '.join(MODELS)}; ran {', '.join(s['models'])})", file=sys.stderr)
            continue
        results[sc] = {"comparison": c, "quick": s["parameters"].get("quick", False), "models": s["models"]}
        models = MODELS + tuple(m for m in EXTRA if m in s["models"])
        if sc == "exp1b":
            rows = []
            for m in models:
                k = res["stiffness_N_per_m"][m]
                row = c.get(m, {})
                rows.append([m, _g(max(k)), int(k.index(max(k))), row.get("segments_above_hill_expanded", "-"),
                             "-" if m not in c else f"{row['duration_ms'][0]:.0f}-{row['duration_ms'][1]:.0f}",
                             _g(max(res["damping_Ns_per_m"][m]))])
            tables["exp1b"] = markdown_table(["model", "peak k (N/m)", "peak segment", "segments k > Hill_expanded's",
                                              "their duration (ms)", "peak b (N s/m)"], rows)
        elif sc in ("exp2a", "exp2b"):
            # the published stable_threshold (linear verdict and simulation), the simulation's after a slash
            # where it differs (a horizon false positive)
            mx, st = res["min_excitation"], res.get("stable_threshold") or res["min_excitation"]
            regions = list(mx["huxley"])
            cell = lambda m, r: _g(st[m][r], ".4f") + ("" if st[m][r] == mx[m][r] else f" (sim {_g(mx[m][r], '.4f')})")  # noqa: E731
            tables[sc] = markdown_table(["model"] + [r.replace("_", " ") for r in regions],
                                        [[m] + [cell(m, r) for r in regions] for m in models])
        else:
            cost = c["cost"]
            rob = c.get("robustness_mean_normalised_change", {})
            params = list(rob.get("huxley", {}))
            tables["exp3"] = markdown_table(["model", "minimal cost (m^2 s)"] + [f"robustness {p}" for p in params],
                                            [[m, _g(cost.get(m))] + [_g(rob.get(m, {}).get(p)) for p in params]
                                             for m in models if m in cost])
    if not tables:
        print("no results folder ran huxley, hill_expanded and hill_srs together", file=sys.stderr)
        return 1
    path = save("srs_compare", results, tables=tables, directory=ROOT / "docs" / "data")
    print(f"wrote {path.relative_to(ROOT)}: tables {', '.join(tables)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
