"""The musclesim command, called in-process: list, run, report, and every kind of bad input."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

from musclesim.app import cli
from musclesim.experiments import base, protocol, registry
from musclesim.io import SUMMARY_KEYS, ResultsDir, UserError, read_series


def run_cli(capsys, *argv: str) -> tuple[int, str, str]:
    rc = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


def one_line_error(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    assert lines[0].startswith("musclesim: error: ")
    return lines[0]


def snapshot(folder: Path) -> dict[str, tuple[int, float]]:
    return {str(p.relative_to(folder)): (p.stat().st_size, p.stat().st_mtime_ns)
            for p in sorted(folder.rglob("*"))}


@pytest.fixture(scope="module")
def exp1a_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("runs") / "exp1a"
    rc = cli.main(["run", "exp1a", "--quick", "--out", str(out), "--no-progress"])
    assert rc == 0
    return out


# ---- list ----------------------------------------------------------------------------------------
def test_list_names_every_scenario_with_its_description(capsys):
    from musclesim.muscles import KINDS

    rc, out, err = run_cli(capsys, "list")
    assert rc == 0 and err == ""
    scenarios, kinds = out.strip().split("\n\n")
    lines = scenarios.splitlines()
    assert [ln.split()[0] for ln in lines] == registry.names()
    assert kinds.split(": ", 1)[1].split(" (")[0].split(", ") == list(KINDS)   # every kind, hill_srs and huxley_dm too
    assert registry.names()[:3] == ["exp1a", "exp1b", "exp1c"] and registry.names()[-1] == "thesis"
    assert "Fig. 3.2" in lines[1] and "report.md" in lines[-1]


def test_list_kinds_names_every_muscle_kind(capsys):
    from musclesim.muscles import KINDS

    rc, out, err = run_cli(capsys, "list", "--kinds")
    lines = out.strip().splitlines()
    assert rc == 0 and err == "" and [ln.split()[0] for ln in lines] == list(KINDS)
    assert "hill_srs" in KINDS and "short-range stiffness" in lines[KINDS.index("hill_srs")]
    from musclesim.muscles import KIND_SUMMARY
    assert set(KIND_SUMMARY) == set(KINDS)                      # one line for every kind, none stale


# ---- run -----------------------------------------------------------------------------------------
def test_run_exp1a_quick_writes_data_figures_and_report(exp1a_dir):
    s = json.loads((exp1a_dir / "summary.json").read_text())
    assert set(SUMMARY_KEYS) <= set(s)
    assert s["scenario"] == "exp1a" and s["seed"] == 0 and s["wall_seconds"] > 0
    assert s["models"] == ["huxley", "hill_expanded", "hill_simple", "hill_expanded_nofv"]
    assert s["parameters"]["quick"] is True
    assert s["parameters"]["muscles"]["hill_expanded_nofv"]["force_velocity"] is False
    assert s["parameters"]["muscles"]["huxley"]["l_ce_opt"] == 0.26716
    # one series file per run, units in the column names
    files = sorted(p.name for p in (exp1a_dir / "series").iterdir())
    assert files == sorted(f"{m}.csv" for m in s["models"])
    cols = read_series(exp1a_dir / "series" / "huxley.csv")
    for c in ("t_s", "l_mtc_m", "force_N", "l_ce_m", "v_ce_m_per_s", "v_mtc_m_per_s", "stiffness_N_per_m"):
        assert c in cols
    assert cols["l_ce_m"][0] == pytest.approx(0.26678, abs=1e-9)
    assert cols["force_N"][cols["t_s"] > 1.0][0] == pytest.approx(1.0, abs=0.02)   # fully active, isometric
    # the central conclusion, computed from our data
    checks = {c["id"]: c for c in s["checks"]}
    only = checks["only_huxley_without_fv"]
    assert only["holds"] is True
    assert only["numbers"]["huxley_peak_rise_N"] > 1e-3
    assert only["numbers"]["hill_expanded_nofv_peak_rise_N"] <= 1e-4
    png = exp1a_dir / "figures" / "exp1a_fig3_1.png"
    assert png.stat().st_size > 20_000
    md = (exp1a_dir / "report.md").read_text()
    assert "| quantity | thesis | ours | agrees? |" in md and "figures/exp1a_fig3_1.png" in md
    # nothing temporary is left beside the result
    assert [p.name for p in exp1a_dir.parent.iterdir() if p.name.startswith(".")] == []


def test_run_exp1b_quick_with_two_workers_and_progress(tmp_path, capsys):
    out = tmp_path / "b"
    rc, stdout, err = run_cli(capsys, "run", "exp1b", "--quick", "--out", out, "--workers", "2",
                              "--muscle", "hill_simple", "--seed", "7")
    assert rc == 0, err
    assert "exp1b" in err and "3/3" in err          # the tqdm bar, on stderr
    assert str(out) in stdout
    s = json.loads((out / "summary.json").read_text())
    assert s["models"] == ["hill_simple"] and s["seed"] == 7
    assert len(s["runs"]) == 3
    k = np.array(s["results"]["stiffness_N_per_m"]["hill_simple"])
    assert k.shape == (20,) and np.all(k < 0)
    # checks that need models that did not run are left out, not faked
    assert {c["id"] for c in s["checks"]} == {"hill_simple_negative_stiffness", "hill_simple_negative_damping"}
    assert len(s["checks_skipped"]) == 6 and "did not run" in s["checks_skipped"][0]["reason"]
    assert "- not tested: The Huxley model displays a peak stiffness" in (out / "report.md").read_text()


def test_run_thesis_quick_writes_one_report(tmp_path, capsys):
    out = tmp_path / "thesis"
    rc, stdout, err = run_cli(capsys, "run", "thesis", "--quick", "--out", out, "--no-progress")
    assert rc == 0, err
    s = json.loads((out / "summary.json").read_text())
    assert set(SUMMARY_KEYS) <= set(s)
    parts = list(registry.SUITES["thesis"])
    assert s["scenario"] == "thesis" and list(s["parts"]) == parts
    assert {c["scenario"] for c in s["checks"]} == {p for p in parts if registry.load(p)["claims"]}
    from musclesim.experiments.causes import CAUSES
    failing = [c for c in s["checks"] if c["verdict"] == "does_not_hold"]
    assert failing and all(c["cause"] in CAUSES and c["evidence"] and c["why"] for c in failing)
    assert all(c["why"] for c in s["checks"] if c["verdict"] == "inconclusive")
    assert s["thesis"]["exp1b"]["peak_stiffness_huxley"]["value"] == 0.414
    md = (out / "report.md").read_text()
    for part in parts:
        assert f"## {part}:" in md
        assert (out / part / "summary.json").is_file()
    assert "exp1b/figures/exp1b_fig3_2.png" in md
    n = len(s["checks"])
    held = sum(bool(c["holds"]) for c in s["checks"])
    no = sum(c["verdict"] == "does_not_hold" for c in s["checks"])
    assert (f"**{held} of {n} published conclusions tested hold in our data.** {no} do not hold, "
            f"{n - held - no} are inconclusive.") in md


# ---- report --------------------------------------------------------------------------------------
def test_report_rebuilds_without_simulating(exp1a_dir, capsys, monkeypatch, tmp_path):
    def boom(spec):
        raise AssertionError("report must not simulate")
    monkeypatch.setattr(base, "execute", boom)
    monkeypatch.setattr(protocol, "execute", boom)
    (exp1a_dir / "report.md").unlink()
    (exp1a_dir / "figures" / "exp1a_fig3_1.png").unlink()
    rc, out, err = run_cli(capsys, "report", exp1a_dir)
    assert rc == 0, err
    assert out.strip() == str(exp1a_dir / "report.md")
    assert (exp1a_dir / "figures" / "exp1a_fig3_1.png").stat().st_size > 20_000
    assert "only_huxley" not in (exp1a_dir / "report.md").read_text()  # claims are shown in words
    assert "Only the Huxley model can show a positive stiffness" in (exp1a_dir / "report.md").read_text()
    md = tmp_path / "r.md"
    rc, out, err = run_cli(capsys, "report", exp1a_dir, exp1a_dir, "--out", md)
    assert rc == 0 and md.read_text().count("## exp1a:") == 2


def test_report_of_a_folder_without_results(tmp_path, capsys):
    rc, _, err = run_cli(capsys, "report", tmp_path)
    assert rc == 2
    assert "no summary.json" in one_line_error(err)
    rc, _, err = run_cli(capsys, "report", tmp_path / "missing")
    assert rc == 2 and "no such results folder" in one_line_error(err)


# ---- bad input -------------------------------------------------------------------------------------
def test_unknown_scenario_lists_the_valid_ones(capsys, tmp_path):
    rc, _, err = run_cli(capsys, "run", "exp9", "--out", tmp_path / "x")
    assert rc == 2
    line = one_line_error(err)
    assert "'exp9'" in line and ", ".join(registry.names()) in line
    assert not (tmp_path / "x").exists()


def test_unknown_muscle_lists_the_valid_ones(capsys, tmp_path):
    rc, _, err = run_cli(capsys, "run", "exp1a", "--muscle", "hill", "--out", tmp_path / "x")
    assert rc == 2
    assert "huxley, hill_expanded, hill_simple, huxley_thesis, huxley_dm, hill_srs, all" in one_line_error(err)
    assert not (tmp_path / "x").exists()


def test_scenario_without_the_muscle(capsys, tmp_path, monkeypatch):
    real = registry.load

    def only_huxley(name, *, quick=False, overrides=None, full=False):
        cfg = real(name, quick=quick, full=full)
        cfg["models"] = ["huxley"]
        return cfg
    monkeypatch.setattr(registry, "load", only_huxley)
    rc, _, err = run_cli(capsys, "run", "exp1a", "--muscle", "hill_simple", "--out", tmp_path / "x")
    assert rc == 2 and "no model of kind 'hill_simple'" in one_line_error(err)
    assert list(tmp_path.iterdir()) == []


def test_bad_option_is_one_line(capsys):
    rc, _, err = run_cli(capsys, "run", "exp1a", "--fast")
    assert rc == 2 and "--fast" in one_line_error(err)
    rc, _, err = run_cli(capsys, "run", "exp1a", "--workers", "0")
    assert rc == 2 and "--workers 0" in one_line_error(err)
    rc, _, err = run_cli(capsys)
    assert rc == 2


def test_help_exits_zero(capsys):
    rc, out, _ = run_cli(capsys, "run", "--help")
    assert rc == 0 and "--quick" in out


def test_existing_nonempty_out_is_refused_and_untouched(capsys, tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("keep me")
    before = snapshot(out)
    rc, _, err = run_cli(capsys, "run", "exp1a", "--quick", "--out", out)
    assert rc == 2 and "not empty; pass --force" in one_line_error(err)
    # --force does not delete a folder that is not a musclesim result
    rc, _, err = run_cli(capsys, "run", "exp1a", "--quick", "--out", out, "--force")
    assert rc == 2 and "not a musclesim results folder" in one_line_error(err)
    assert snapshot(out) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine"]


def test_force_replaces_a_previous_result(capsys, tmp_path):
    out = tmp_path / "r"
    assert cli.main(["run", "exp1c", "--quick", "--muscle", "hill_simple", "--out", str(out), "--no-progress"]) == 0
    (out / "stale.txt").write_text("old")
    rc, _, err = run_cli(capsys, "run", "exp1c", "--quick", "--muscle", "hill_simple", "--out", out, "--no-progress")
    assert rc == 2 and "--force" in one_line_error(err)
    rc, _, err = run_cli(capsys, "run", "exp1c", "--quick", "--muscle", "hill_simple", "--out", out, "--force",
                         "--no-progress")
    assert rc == 0, err
    assert not (out / "stale.txt").exists() and (out / "summary.json").is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r"]


def test_unwritable_out(capsys, tmp_path):
    blocker = tmp_path / "file.txt"
    blocker.write_text("x")
    rc, _, err = run_cli(capsys, "run", "exp1a", "--quick", "--out", blocker / "sub")
    assert rc == 2 and "cannot write" in one_line_error(err)
    rc, _, err = run_cli(capsys, "run", "exp1a", "--quick", "--out", blocker)
    assert rc == 2 and "not a folder" in one_line_error(err)


@pytest.mark.skipif(os.geteuid() == 0, reason="root can write anywhere")
def test_read_only_parent(capsys, tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        rc, _, err = run_cli(capsys, "run", "exp1a", "--quick", "--out", ro / "x")
        assert rc == 2 and "permission denied" in one_line_error(err)
    finally:
        ro.chmod(0o700)


def test_ctrl_c_leaves_nothing_that_looks_finished(capsys, tmp_path, monkeypatch):
    calls = []
    real = base.execute

    def interrupted(spec):
        calls.append(spec.id)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(spec)
    monkeypatch.setattr(protocol, "execute", interrupted)
    out = tmp_path / "r"
    rc, _, err = run_cli(capsys, "run", "exp1a", "--quick", "--out", out, "--no-progress", "--workers", "1")
    assert rc == 130
    assert "interrupted" in err and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []          # neither the target nor a temporary folder


def test_malformed_scenario_file_is_one_line(capsys, tmp_path, monkeypatch):
    bad = tmp_path / "exp1a.toml"
    bad.write_text("description = 'x'\n[simulation\n")
    monkeypatch.setattr(registry, "scenario_file", lambda name: bad)
    rc, _, err = run_cli(capsys, "run", "exp1a", "--out", tmp_path / "o")
    line = one_line_error(err)
    assert rc == 2 and str(bad) in line and "malformed TOML" in line
    rc, _, err = run_cli(capsys, "list")
    assert rc == 2 and str(bad) in one_line_error(err)


def test_results_dir_removes_its_temporary_folder_on_error(tmp_path):
    target = tmp_path / "t"
    with pytest.raises(RuntimeError):
        with ResultsDir(target) as tmp:
            (tmp / "summary.json").write_text("{}")
            assert tmp.name.startswith(".t.partial-")
            raise RuntimeError("boom")
    assert list(tmp_path.iterdir()) == []
    with ResultsDir(target) as tmp:
        (tmp / "summary.json").write_text("{}")
    assert (target / "summary.json").read_text() == "{}"
    with pytest.raises(UserError):
        ResultsDir(target)


def test_python_dash_m_entry_point():
    import subprocess
    import sys
    p = subprocess.run([sys.executable, "-m", "musclesim", "list"], capture_output=True, text=True, timeout=60,
                       cwd=Path(__file__).resolve().parent.parent)
    assert p.returncode == 0 and p.stdout.startswith("exp1a")
