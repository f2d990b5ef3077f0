"""Model ensembles (musclesim.experiments.ensemble, ``musclesim run --ensemble N``).

* the Wilson interval against its closed form at k = 0 and k = n and against SciPy's;
* the shipped table loads; a malformed one is one line naming file, key, value and allowed range;
* a variant's draw depends on (seed, i) only, lies in its range and reaches every kind's muscles
  (value and scale entries; a kind without a parameter skips it) in Exp 1 and Exp 2;
* ``run exp2a --quick --ensemble``: every check carries fraction and interval; an interrupted
  ensemble resumes to the same result; the same result on a Dask cluster.

Reduced fidelity: --quick and one muscle kind (hill_simple) where the test is about the machinery.
"""

from __future__ import annotations

import contextlib
import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from musclesim.app import cli
from musclesim.experiments import base, ensemble, exp2, registry
from musclesim.experiments.overrides import DRAW, bound_parameters, draw_values, kind_parameters
from musclesim.experiments.variants import VARIANTS
from musclesim.muscles import KINDS
from musclesim.sim import Simulation

Z = ensemble.Z95


def _run(*argv) -> int:
    return cli.main([str(a) for a in argv] + ["--no-progress"])


def _summary(folder: Path) -> dict:
    return json.loads((folder / "summary.json").read_text())


# ---- the interval ------------------------------------------------------------------------------------
def test_z95_is_the_normal_quantile():
    assert Z == pytest.approx(stats.norm.ppf(0.975), rel=1e-12)
    assert Z == pytest.approx(1.959963984540054, rel=1e-12)


@pytest.mark.parametrize("n", [1, 2, 3, 5, 20, 100])
def test_wilson_closed_form_at_the_ends(n):
    # k = 0: [0, z^2 / (n + z^2)]; k = n: [n / (n + z^2), 1] (the centre and half-width coincide)
    assert ensemble.wilson(0, n) == (0.0, pytest.approx(Z * Z / (n + Z * Z), rel=1e-12))
    assert ensemble.wilson(n, n) == (pytest.approx(n / (n + Z * Z), rel=1e-12), 1.0)


def test_wilson_matches_scipy_for_every_k():
    for n in (1, 2, 3, 7, 20, 100):
        for k in range(n + 1):
            ci = stats.binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
            lo, hi = ensemble.wilson(k, n)
            assert lo == pytest.approx(ci.low, abs=1e-12) and hi == pytest.approx(ci.high, abs=1e-12), (k, n)
            assert lo <= k / n <= hi


def test_wilson_by_hand():
    # k = 7, n = 20: p = 0.35; centre (p + z^2/2n) / (1 + z^2/n), half-width z sqrt(p q / n + z^2 / 4n^2) / (...)
    p, n = 0.35, 20
    d = 1 + Z * Z / n
    c = (p + Z * Z / (2 * n)) / d
    h = Z * math.sqrt(p * (1 - p) / n + Z * Z / (4 * n * n)) / d
    assert ensemble.wilson(7, 20) == (pytest.approx(c - h, rel=1e-12), pytest.approx(c + h, rel=1e-12))
    assert ensemble.wilson(7, 20)[0] == pytest.approx(0.1812, abs=1e-4)
    assert ensemble.wilson(7, 20)[1] == pytest.approx(0.5671, abs=1e-4)
    with pytest.raises(ValueError):
        ensemble.wilson(3, 2)


def test_summarise_counts_per_check():
    holds = {"v0": {"a": True, "b": False}, "v1": {"a": True, "b": True}, "v2": {"a": False, "b": False}}
    s = ensemble.summarise(holds)
    assert s["a"]["fraction"] == pytest.approx(2 / 3) and s["a"]["n"] == 3 and s["a"]["holds_in"] == 2
    assert s["b"]["ci95"] == list(ensemble.wilson(1, 3))


# ---- the table ---------------------------------------------------------------------------------------
def test_shipped_table_loads_with_the_issue_parameters():
    t = ensemble.load_table()
    names = [p.name for p in t.params]
    for want in ("f1", "g1", "g2", "g3", "se_strain", "fl_width", "f_max", "t_act", "t_deact", "v_sh", "v_shl",
                 "v_ml"):
        assert want in names
    se = next(p for p in t.params if p.name == "se_strain")
    assert (se.lo, se.hi, se.apply) == (0.04, 0.06, "value")
    assert all(p.source for p in t.params)


_GOOD = """description = "x"
[parameters.se_strain]
quantity = "tendon strain"
distribution = "uniform"
range = [0.04, 0.06]
apply = "value"
unit = "-"
source = "test"
"""


@pytest.mark.parametrize("old, new, message", [
    ("range = [0.04, 0.06]", "range = [0.04, 1.5]",
     r"parameters\.se_strain\.range: hi = 1\.5: .*se_strain = 1\.5 -: allowed range is \(0, 1\]"),
    ("range = [0.04, 0.06]", "range = [0.06, 0.04]", r"parameters\.se_strain\.range: \[0\.06, 0\.04\]: lo must not"),
    ("range = [0.04, 0.06]", "range = [0.04]", r"parameters\.se_strain\.range: \[0\.04\]: expected \[lo, hi\]"),
    ("range = [0.04, 0.06]", 'range = [0.04, "a"]', r"parameters\.se_strain\.range: 'a': expected a finite number"),
    ('distribution = "uniform"', 'distribution = "normal"',
     r"parameters\.se_strain\.distribution: 'normal': allowed values are uniform, loguniform"),
    ('apply = "value"', 'apply = "add"', r"parameters\.se_strain\.apply: 'add': allowed values are value, scale"),
    ("[parameters.se_strain]", "[parameters.se_stran]",
     r"parameters\.se_stran: 'se_stran' is not a parameter of any muscle kind"),
    ('unit = "-"\n', 'unit = "-"\ncolour = 1\n', r"parameters\.se_strain: unknown key\(s\) colour"),
    ('source = "test"\n', "", r"parameters\.se_strain: missing key\(s\) source"),
    ('apply = "value"', 'apply = "scale"',  # 0.06 x the default 0.06 is fine; scale lo > 0 needed
     None),
    ('range = [0.04, 0.06]\napply = "value"', 'range = [0.0, 0.06]\napply = "scale"',
     r"parameters\.se_strain\.range: \[0\.0, 0\.06\]: a scale factor must be > 0"),
    ('distribution = "uniform"\nrange = [0.04, 0.06]', 'distribution = "loguniform"\nrange = [-0.01, 0.06]',
     r"parameters\.se_strain\.range: \[-0\.01, 0\.06\]: a loguniform range must be > 0"),
    ('description = "x"', 'description = "x"\nmodels = 1', r"top level: unknown key\(s\) models"),
    ("[parameters.se_strain]", "[parameters.tendon]", r"parameters\.tendon: tendon of kind 'huxley' is not a number"),
    ("[parameters.se_strain]", "[parameters.n_bins]", r"parameters\.n_bins: n_bins is an integer parameter"),
])
def test_a_bad_table_names_file_key_value_and_allowed_range(tmp_path, old, new, message):
    assert old in _GOOD
    f = tmp_path / "ensemble.toml"
    f.write_text(_GOOD.replace(old, new))
    if message is None:
        ensemble.load_table(f)
        return
    with pytest.raises(ensemble.EnsembleError, match=message) as exc:
        ensemble.load_table(f)
    assert str(exc.value).startswith(f"{f}: ")


def test_a_scale_range_is_checked_against_every_kind_default(tmp_path):
    f = tmp_path / "ensemble.toml"
    f.write_text(_GOOD.replace('apply = "value"', 'apply = "scale"').replace("[0.04, 0.06]", "[1.0, 20.0]"))
    with pytest.raises(ensemble.EnsembleError, match=r"hi = 20\.0: x 0\.06 \(kind 'huxley'\'s default\) = 1\.2: "
                                                     r"HuxleyParams\.se_strain = 1\.2"):
        ensemble.load_table(f)


def test_a_bad_table_stops_the_command_before_anything_runs(tmp_path, monkeypatch, capsys):
    f = tmp_path / "ensemble.toml"
    f.write_text(_GOOD.replace("[0.04, 0.06]", "[0.04, 2.0]"))
    monkeypatch.setattr(ensemble, "ensemble_path", lambda: f)
    assert _run("run", "exp2a", "--quick", "--ensemble", "2", "--out", tmp_path / "out") == 2
    err = capsys.readouterr().err
    assert f"{f}: parameters.se_strain.range: hi = 2.0" in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()


def test_ensemble_size_is_checked(tmp_path, capsys):
    assert _run("run", "exp2a", "--ensemble", "0", "--out", tmp_path / "o") == 2
    assert "--ensemble 0: allowed range is [1, 10000]" in capsys.readouterr().err


# ---- draws -------------------------------------------------------------------------------------------
def test_a_draw_depends_on_seed_and_index_only_and_lies_in_its_range():
    t = ensemble.load_table()
    d = [ensemble.draw(t, 7, i) for i in range(200)]
    assert ensemble.draw(t, 7, 3) == d[3]
    assert ensemble.draw(t, 8, 3) != d[3] and d[4] != d[3]
    for p in t.params:
        x = np.array([v[p.name] for v in d])
        assert (x >= p.lo).all() and (x <= p.hi).all(), p.name
        # uniform in the value (or in its log): the mean of 200 draws within 4 standard errors
        y, a, b = (np.log(x), math.log(p.lo), math.log(p.hi)) if p.distribution == "loguniform" else (x, p.lo, p.hi)
        assert abs(y.mean() - (a + b) / 2) < 4 * (b - a) / math.sqrt(12 * 200), p.name


def _with_draw(cfg: dict, values: dict, apply: dict) -> dict:
    cfg = dict(cfg)
    cfg[DRAW] = {"variant": 0, "values": values, "apply": apply}
    return cfg


def test_exp2_muscles_of_every_kind_get_the_same_draw_and_skip_what_they_lack():
    cfg = registry.load("exp2a", quick=True)
    vals = {"f1": 1.2, "v_sh": 0.33, "se_strain": 0.05, "f_max": 1.5, "fl_width": 0.9}
    apply = {"f1": "scale", "v_sh": "value", "se_strain": "value", "f_max": "scale", "fl_width": "scale"}
    d = _with_draw(cfg, vals, apply)
    region = cfg["regions"][0]
    for variant in ("huxley", "huxley_thesis", "hill_expanded", "hill_simple"):
        kind = VARIANTS[variant].kind
        plain = exp2.region_overrides(cfg, region, variant)["m1"]
        drawn = exp2.region_overrides(d, region, variant)["m1"]
        bound = bound_parameters(cfg["arm"]["model"], kind)["m1"]
        assert drawn["se_strain"] == 0.05
        assert drawn["f_max"] == pytest.approx(1.5 * 600.0)  # models/arm_1dof_ball.muscles.toml: 600 N
        assert drawn["fl_width"] == pytest.approx(0.9 * bound["fl_width"])  # the eq. 2.3 rule's width
        if "f1" in kind_parameters(kind):
            assert drawn["f1"] == pytest.approx(1.2 * kind_parameters(kind)["f1"]) and "v_sh" not in drawn
        else:
            assert drawn["v_sh"] == 0.33 and "f1" not in drawn
        assert {k: v for k, v in drawn.items() if k not in vals} == {k: v for k, v in plain.items() if k not in vals}
    # the muscles are built with them (the binding accepts every value)
    sim = Simulation.load(cfg["arm"]["model"], kind="huxley",
                               overrides=exp2.region_overrides(d, region, "huxley"))
    try:
        p = sim.muscles.muscles[0].muscle.params
        assert p.f_max == pytest.approx(900.0) and p.se_strain == 0.05
    finally:
        sim.close()


def test_exp1_muscles_get_the_draw_too():
    cfg = registry.load("exp1a", quick=True)
    d = _with_draw(cfg, {"g3": 0.8, "f_max": 2.0, "t_act": 0.02}, {"g3": "scale", "f_max": "scale", "t_act": "value"})
    ini = cfg["initial"]
    kw = dict(l_ce_opt=ini["l_ce_opt"], l_mtc0=ini["l_mtc"], l_ce0=ini["l_ce0"])
    hux = base.muscle_overrides(d, "huxley", **kw)
    hill = base.muscle_overrides(d, "hill_expanded", **kw)
    assert hux["g3"] == pytest.approx(0.8 * kind_parameters("huxley")["g3"]) and "g3" not in hill
    assert hux["f_max"] == hill["f_max"] == pytest.approx(2.0 * cfg["muscle"]["f_max"])
    assert hux["t_act"] == hill["t_act"] == 0.02
    assert draw_values(cfg, "huxley", {}) == {}  # no draw, nothing changes


def test_skipped_parameters_per_kind_and_scenarios_without_muscle_parameters():
    t = ensemble.load_table()
    s = ensemble.skipped(t, ["huxley", "hill_simple"])
    assert s["huxley"] == ["v_sh", "v_shl", "v_ml"] and s["hill_simple"] == ["f1", "g1", "g2", "g3"]
    assert set(s) <= set(KINDS)
    assert ensemble.applicable("exp2a") is None and "nominal only" in ensemble.applicable("exp3")


# ---- the command line --------------------------------------------------------------------------------
COMMON = ("run", "exp2a", "--quick", "--muscle", "hill_simple", "--workers", "1")
TIMING = ("wall", "workers", "executor", "reused", "per_wall")


def _comparable(x):
    if isinstance(x, dict):
        return {k: _comparable(v) for k, v in x.items() if not any(t in k for t in TIMING)}
    if isinstance(x, list):
        return [_comparable(v) for v in x]
    return x


@pytest.fixture(scope="module")
def three(tmp_path_factory):
    """An uninterrupted ensemble of 3 variants (hill_simple, --quick)."""
    out = tmp_path_factory.mktemp("ens") / "three"
    assert _run(*COMMON, "--ensemble", "3", "--seed", "5", "--out", out) == 0
    return out


def test_every_check_carries_fraction_and_interval(three):
    s = _summary(three)
    e = s["ensemble"]
    assert e["n"] == 3 and e["seed"] == 5 and e["method"].startswith("Wilson")
    assert e["skipped_parameters"] == {"hill_simple": ["f1", "g1", "g2", "g3"]}
    assert set(e["draws"]) == {"v0000", "v0001", "v0002"}
    assert e["draws"]["v0001"] == ensemble.draw(ensemble.load_table(), 5, 1)
    assert s["checks"]
    for c in s["checks"]:
        got = [e["holds"][v][c["id"]] for v in e["draws"]]
        assert c["ensemble"] == {"fraction": sum(got) / 3, "ci95": list(ensemble.wilson(sum(got), 3)), "n": 3}
    assert (three / "tasks" / "exp2a.ensemble.jsonl").is_file()
    report = (three / "report.md").read_text()
    assert "holds in the ensemble" in report and "Ensemble: 3 variants (seed 5)" in report


class _Stop(KeyboardInterrupt):
    pass


def test_an_interrupted_ensemble_resumes_to_the_same_result(three, tmp_path, monkeypatch):
    out = tmp_path / "stopped"
    real = ensemble.variant_task
    calls = []

    def stop_on_the_second(args):
        calls.append(args["draw"]["variant"])
        if len(calls) == 2:
            raise _Stop()
        return real(args)

    monkeypatch.setattr(ensemble, "variant_task", stop_on_the_second)
    assert _run(*COMMON, "--ensemble", "3", "--seed", "5", "--out", out) == 130
    assert not out.exists()
    monkeypatch.setattr(ensemble, "variant_task", real)
    assert _run(*COMMON, "--ensemble", "3", "--seed", "5", "--resume", out) == 0
    s, full = _summary(out), _summary(three)
    assert s["ensemble"]["variants_reused"] == 1
    assert _comparable(s["ensemble"]) == _comparable(full["ensemble"])
    assert [c["ensemble"] for c in s["checks"]] == [c["ensemble"] for c in full["checks"]]
    # another seed is another set-up: refused, naming the stopped run's options
    monkeypatch.setattr(ensemble, "variant_task", stop_on_the_second)
    calls.clear()
    out2 = tmp_path / "other"
    assert _run(*COMMON, "--ensemble", "3", "--seed", "5", "--out", out2) == 130
    monkeypatch.setattr(ensemble, "variant_task", real)
    assert _run(*COMMON, "--ensemble", "3", "--seed", "6", "--resume", out2) == 2


@contextlib.contextmanager
def _local_cluster(n_workers: int = 2):
    distributed = pytest.importorskip("distributed", reason="the dask extra: pip install 'musclesim[dask]'")
    with distributed.LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=":0", worker_dashboard_address=":0") as cluster:
        yield cluster


def test_the_same_ensemble_on_a_dask_cluster(three, tmp_path):
    out = tmp_path / "dask"
    with _local_cluster(2) as cluster:
        assert _run(*COMMON[:-2], "--ensemble", "3", "--seed", "5", "--out", out, "--executor", "dask",
                    "--address", cluster.scheduler_address, "--workers", "2") == 0
    s, local = _summary(out), _summary(three)
    assert s["ensemble"]["executor"] == "dask"
    assert _comparable(s["ensemble"]) == _comparable(local["ensemble"])
    assert [c["ensemble"] for c in s["checks"]] == [c["ensemble"] for c in local["checks"]]


def test_exp2a_quick_ensemble_of_20(tmp_path):
    """The issue's ``run exp2a --ensemble 20 --quick`` (one kind, two worker processes, to keep it
    short: 39 s at load 1.9 on the 2-core machine)."""
    out = tmp_path / "twenty"
    assert _run("run", "exp2a", "--quick", "--muscle", "hill_simple", "--workers", "2", "--ensemble", "20",
                "--out", out) == 0
    s = _summary(out)
    assert s["ensemble"]["n"] == 20 and len(s["ensemble"]["holds"]) == 20
    for c in s["checks"]:
        e = c["ensemble"]
        assert e["n"] == 20 and 0 <= e["fraction"] <= 1
        assert e["ci95"] == list(ensemble.wilson(round(20 * e["fraction"]), 20))


def test_the_documented_parameter_table_is_generated_from_the_shipped_toml():
    import subprocess
    import sys

    root = Path(__file__).resolve().parent.parent
    r = subprocess.run([sys.executable, str(root / "scripts" / "ensemble_tables.py"), "--check"], capture_output=True,
                       text=True, cwd=root)
    assert r.returncode == 0, r.stderr
