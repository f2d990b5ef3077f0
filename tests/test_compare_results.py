"""scripts/compare_results.py (the comparison of two `musclesim run` results folders that shows a
change left the results alone; docs/guide/scenarios.md) on two small hand-made folders."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "scripts" / "compare_results.py"


def _folder(path: Path, summary: dict, csv: str, extra: dict[str, str] | None = None) -> Path:
    (path / "series").mkdir(parents=True)
    (path / "summary.json").write_text(json.dumps(summary))
    (path / "series" / "huxley.csv").write_text(csv)
    for name, text in (extra or {}).items():
        (path / name).parent.mkdir(parents=True, exist_ok=True)
        (path / name).write_text(text)
    return path


SUMMARY = {"wall_seconds": 3.2, "results": {"k_N_per_m": 1234.5678901234567, "n": 3, "label": "huxley"},
           "checks": [{"id": "a", "holds": True, "numbers": {"x": [0.1, 0.2]}}],
           "parameters": {"config": {"file": "/a/scenarios/exp1b.toml"}}}
CSV = "t_s,force_N\n0,0.1\n0.001,0.300000000001\n"


def _run(*args: str) -> tuple[int, str]:
    r = subprocess.run([sys.executable, str(SCRIPT), *map(str, args)], capture_output=True, text=True, timeout=60)
    return r.returncode, r.stdout + r.stderr


def _tail(out: str, key: str) -> str:
    return next(line for line in out.splitlines() if line.startswith(key))


def test_identical_folders_agree_except_wall_times(tmp_path):
    a = _folder(tmp_path / "a", SUMMARY, CSV)
    b = _folder(tmp_path / "b", {**SUMMARY, "wall_seconds": 9.9}, CSV)
    rc, out = _run(a, b)
    assert rc == 0 and "differences: 0" in out and "'wall_seconds'" in out
    assert "leaves compared: 8" in out   # k, n, label, holds, x[0], x[1], id, file


def test_last_bit_difference_is_a_difference_unless_within_rel(tmp_path):
    changed = json.loads(json.dumps(SUMMARY))
    changed["results"]["k_N_per_m"] = 1234.567890123457   # 1.8e-16 relative: the next float but one
    changed["parameters"]["config"]["file"] = "/b/scenarios/exp1b.toml"
    a, b = _folder(tmp_path / "a", SUMMARY, CSV), _folder(tmp_path / "b", changed, CSV)
    rc, out = _run(a, b)
    assert rc == 1 and "summary.json.results.k_N_per_m: 1234.5678901234567 != 1234.567890123457" in out
    assert "differences: 2" in out                          # the number and the path
    rc, out = _run(a, b, "--rel", "1e-12", "--skip", "file")
    assert rc == 0 and "numbers not bit-equal: 1" in out and "differences: 0" in out
    assert float(_tail(out, "numbers not bit-equal").split("largest relative difference: ")[1].split()[0]) < 1e-15


def test_a_verdict_change_is_counted_and_never_tolerated(tmp_path):
    changed = json.loads(json.dumps(SUMMARY))
    changed["checks"][0]["holds"] = False
    a, b = _folder(tmp_path / "a", SUMMARY, CSV), _folder(tmp_path / "b", changed, CSV)
    rc, out = _run(a, b, "--rel", "1", "--skip", "file")
    assert rc == 1 and "verdict changes: 1" in out and "checks[0].holds: True != False (verdict)" in out


def test_series_compared_bytes_then_cells(tmp_path):
    a = _folder(tmp_path / "a", SUMMARY, CSV)
    b = _folder(tmp_path / "b", SUMMARY, CSV.replace("0.300000000001", "0.300000000002"))
    rc, out = _run(a, b)
    assert rc == 1 and "series/huxley.csv: contents differ" in out
    rc, out = _run(a, b, "--rel", "1e-11")
    assert rc == 0 and "numbers not bit-equal: 1" in out
    rc, out = _run(a, b, "--rel", "1e-13")
    assert rc == 1 and "series/huxley.csv: row 2 column 1: 0.300000000001 != 0.300000000002" in out


def test_a_file_on_one_side_and_bad_arguments(tmp_path):
    a = _folder(tmp_path / "a", SUMMARY, CSV)
    b = _folder(tmp_path / "b", SUMMARY, CSV, {"exp1b/summary.json": json.dumps(SUMMARY)})
    rc, out = _run(a, b)
    assert rc == 1 and "exp1b/summary.json: only in after" in out
    assert _run(a)[0] == 2
    assert _run(a, tmp_path / "missing")[0] == 2
    assert _run(a, b, "--rel", "-1")[0] == 2
