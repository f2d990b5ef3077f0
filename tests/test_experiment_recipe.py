"""docs/guide/experiments.md, "copy a package, register it in one list", followed as written for
kirsch1994: a copy of its package under another name, pointed at a copy of its scenario file and
added to the registry's one list, is a working experiment whose results, checks and causes are
those of kirsch1994 itself."""

from __future__ import annotations

import importlib.util
import json
import shutil
import sys
from pathlib import Path
from types import SimpleNamespace

import pytest

from musclesim import resources
from musclesim.app import runner
from musclesim.experiments import registry

ROOT = Path(__file__).resolve().parents[1]
NAME = "kirsch1994_copy"


def _copied_package(tmp_path: Path):
    """Step 1 and 3 of the recipe: copy the package, point its SCENARIOS at the new name."""
    dst = tmp_path / NAME
    shutil.copytree(ROOT / "musclesim" / "experiments" / "kirsch1994", dst,
                    ignore=shutil.ignore_patterns("__pycache__"))
    init = dst / "__init__.py"
    text = init.read_text()
    assert "SCENARIOS = ('kirsch1994',)" in text
    init.write_text(text.replace("SCENARIOS = ('kirsch1994',)", f"SCENARIOS = ({NAME!r},)"))
    full = f"musclesim.experiments.{NAME}"
    spec = importlib.util.spec_from_file_location(full, init, submodule_search_locations=[str(dst)])
    mod = importlib.util.module_from_spec(spec)
    sys.modules[full] = mod
    try:
        spec.loader.exec_module(mod)
    except BaseException:
        sys.modules.pop(full, None)
        raise
    return mod


@pytest.fixture
def registered(tmp_path, monkeypatch):
    """Steps 2 and 5: the scenario file copied, the package added to EXPERIMENTS (nothing else)."""
    mod = _copied_package(tmp_path)
    scen = tmp_path / "scenarios"
    scen.mkdir()
    shutil.copyfile(resources.scenario_path("kirsch1994"), scen / f"{NAME}.toml")
    monkeypatch.setattr(registry, "list_scenarios", lambda: [*resources.list_scenarios(), NAME])
    monkeypatch.setattr(registry, "scenario_path",
                        lambda n: scen / f"{n}.toml" if n == NAME else resources.scenario_path(n))
    monkeypatch.setattr(registry, "EXPERIMENTS", (*registry.EXPERIMENTS, mod))
    monkeypatch.setattr(registry, "PROTOCOLS", registry.index(registry.EXPERIMENTS))
    yield mod
    for m in [m for m in sys.modules if m == mod.__name__ or m.startswith(mod.__name__ + ".")]:
        del sys.modules[m]


def test_a_copied_package_registered_in_the_one_list_runs_like_the_original(registered, tmp_path):
    assert NAME in registry.names()
    assert registry.describe(NAME) == registry.describe("kirsch1994")
    assert registry.protocol(NAME) is registered and not registered.TAKES_SPEC
    req = dict(quick=True, muscle="hill_simple", progress=False)
    a = runner.run(runner.RunRequest("kirsch1994", out=tmp_path / "a", **req))
    b = runner.run(runner.RunRequest(NAME, out=tmp_path / "b", **req))
    sa, sb = (json.loads((d / "summary.json").read_text()) for d in (a, b))
    assert sb["scenario"] == NAME and sb["models"] == sa["models"] == ["hill_simple"]
    wall = lambda r: {k: v for k, v in r.items() if k != "wall_seconds"}  # noqa: E731
    assert wall(sb["results"]) == wall(sa["results"]) and set(sb["results"]) == set(sa["results"])
    assert sb["checks"] == sa["checks"]   # verdicts, numbers and the causes of the failing ones
    assert any(not c["holds"] and c["cause"] for c in sb["checks"])  # the copy's own causes hook ran
    assert sorted(p.name for p in (b / "series").iterdir()) == sorted(p.name for p in (a / "series").iterdir())


def test_two_packages_cannot_claim_one_scenario():
    from musclesim.experiments import herzog_leonard2002, kirsch1994

    twin = SimpleNamespace(__name__="twin", SCENARIOS=("kirsch1994",))
    assert list(registry.index((kirsch1994, herzog_leonard2002))) == ["kirsch1994", "herzog_leonard2002"]
    with pytest.raises(ValueError, match="scenario 'kirsch1994' is claimed by musclesim.experiments.kirsch1994 and twin"):
        registry.index((kirsch1994, twin))
