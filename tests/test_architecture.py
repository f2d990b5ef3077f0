"""The import structure: the layers contract of pyproject.toml ([tool.importlinter]) holds, and no
module of musclesim imports itself through a chain of others (imports inside functions count too:
grimp reads every import statement)."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import grimp
import pytest

ROOT = Path(__file__).resolve().parents[1]


def _import_cycles(graph: grimp.ImportGraph) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), each sorted."""
    modules = sorted(graph.modules)
    succ = {m: sorted(graph.find_modules_directly_imported_by(m)) for m in modules}
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []
    counter = 0
    for root in modules:
        if root in index:
            continue
        # iterative DFS: (node, iterator position)
        work = [(root, 0)]
        while work:
            node, i = work.pop()
            if i == 0:
                index[node] = low[node] = counter
                counter += 1
                stack.append(node)
                on_stack.add(node)
            children = succ.get(node, [])
            if i < len(children):
                work.append((node, i + 1))
                child = children[i]
                if child not in index:
                    work.append((child, 0))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            if low[node] == index[node]:
                comp = []
                while True:
                    w = stack.pop()
                    on_stack.discard(w)
                    comp.append(w)
                    if w == node:
                        break
                if len(comp) > 1:
                    found.append(sorted(comp))
            if work:
                parent = work[-1][0]
                low[parent] = min(low[parent], low[node])
    return found


def test_cycle_finder_finds_a_planted_cycle():
    """The check below would see a cycle: a graph with a -> b -> c -> a and d -> a has one, of three."""
    g = grimp.ImportGraph()
    for m in ("p", "p.a", "p.b", "p.c", "p.d"):
        g.add_module(m)
    for x, y in (("p.a", "p.b"), ("p.b", "p.c"), ("p.c", "p.a"), ("p.d", "p.a")):
        g.add_import(importer=x, imported=y)
    assert _import_cycles(g) == [["p.a", "p.b", "p.c"]]


def test_no_import_cycle_in_musclesim():
    graph = grimp.build_graph("musclesim")
    assert len(graph.modules) > 50  # the whole package was read
    assert _import_cycles(graph) == []


def test_import_contract_holds():
    """``lint-imports`` (import-linter) with the contracts in pyproject.toml: the layers
    app -> experiments -> {wrist, envs, render, executor} -> sim -> muscles -> {io, progress, resources}."""
    exe = shutil.which("lint-imports") or str(Path(sys.executable).parent / "lint-imports")
    if not Path(exe).exists():
        pytest.fail("lint-imports not found: install the test extra (pip install -e '.[test]')")
    r = subprocess.run([exe, "--no-cache"], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-2000:]
    assert "0 broken" in r.stdout


def test_import_contract_rejects_an_upward_import(tmp_path):
    """The contract is not vacuous: a copy of the package in which musclesim.sim imports the app
    layer breaks it."""
    exe = shutil.which("lint-imports") or str(Path(sys.executable).parent / "lint-imports")
    pkg = tmp_path / "musclesim"
    shutil.copytree(ROOT / "musclesim", pkg, ignore=shutil.ignore_patterns("__pycache__"))
    (pkg / "sim" / "upward.py").write_text("from musclesim.app import runner\n")
    shutil.copy(ROOT / "pyproject.toml", tmp_path / "pyproject.toml")
    env = {"PATH": str(Path(sys.executable).parent), "PYTHONPATH": str(tmp_path)}
    r = subprocess.run([exe, "--no-cache"], cwd=tmp_path, capture_output=True, text=True, timeout=300, env=env)
    assert r.returncode != 0
    assert "musclesim.sim.upward -> musclesim.app.runner" in r.stdout


def test_every_registered_protocol_has_the_one_shape():
    """The runner calls run(cfg, variants, opts), analyse(cfg, outcome) and causes(cid, summary,
    check, summaries) for every scenario, the report figures/notes, the docs tables, the render
    command scenes: every registered experiment package has exactly these hooks."""
    import inspect

    from musclesim.experiments import registry
    from musclesim.experiments.protocol import Protocol

    shapes = {"run": ["cfg", "variants", "opts"], "analyse": ["cfg", "outcome"],
              "figures": ["folder", "summary", "series"], "notes": ["summary"], "tables": ["summary"], "scenes": []}
    assert len(set(map(id, registry.EXPERIMENTS))) == len(registry.EXPERIMENTS)
    for name, mod in registry.PROTOCOLS.items():
        assert isinstance(mod, Protocol), name
        assert mod.__name__ == f"musclesim.experiments.{mod.__name__.rsplit('.', 1)[1]}" and hasattr(mod, "__path__"), name
        assert name in mod.SCENARIOS, name
        assert not hasattr(mod, "run_protocol"), name
        for fn, params in shapes.items():
            assert list(inspect.signature(getattr(mod, fn)).parameters) == params, (name, fn)
        assert len(inspect.signature(mod.causes).parameters) == 4, name


def test_every_experiment_package_is_in_the_independence_contract():
    """Each package of musclesim/experiments/ is an experiment of the registry and is listed in the
    pyproject contract that keeps experiments from importing each other (and in the wheel's packages)."""
    import tomllib

    from musclesim.experiments import registry

    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text())
    independent = next(c for c in cfg["tool"]["importlinter"]["contracts"] if c["type"] == "independence")
    pkgs = sorted(p.parent.name for p in (ROOT / "musclesim" / "experiments").glob("*/__init__.py"))
    assert sorted(m.__name__.rsplit(".", 1)[1] for m in registry.EXPERIMENTS) == pkgs
    assert sorted(m.rsplit(".", 1)[1] for m in independent["modules"]) == pkgs
    assert {f"musclesim.experiments.{p}" for p in pkgs} <= set(cfg["tool"]["setuptools"]["packages"])


def test_import_contract_rejects_one_experiment_importing_another(tmp_path):
    """The independence contract is not vacuous: a copy in which kirsch1994's analysis imports
    herzog_leonard2002's package breaks it."""
    exe = shutil.which("lint-imports") or str(Path(sys.executable).parent / "lint-imports")
    pkg = tmp_path / "musclesim"
    shutil.copytree(ROOT / "musclesim", pkg, ignore=shutil.ignore_patterns("__pycache__"))
    with open(pkg / "experiments" / "kirsch1994" / "analysis.py", "a") as f:
        f.write("\nfrom musclesim.experiments.herzog_leonard2002 import report as _other  # noqa: E402\n")
    shutil.copy(ROOT / "pyproject.toml", tmp_path / "pyproject.toml")
    env = {"PATH": str(Path(sys.executable).parent), "PYTHONPATH": str(tmp_path)}
    r = subprocess.run([exe, "--no-cache"], cwd=tmp_path, capture_output=True, text=True, timeout=300, env=env)
    assert r.returncode != 0
    out = " ".join(r.stdout.split())  # lint-imports wraps long lines
    assert "musclesim.experiments.kirsch1994.analysis -> musclesim.experiments.herzog_leonard2002.report" in out


def test_the_native_slot_layout_has_one_owner():
    """Only musclesim/sim/native.py (the dispatcher and native.Slot) touches the words of a registry
    row or of its bookkeeping: no other module names W_*/B_* or indexes REG."""
    import re

    pattern = re.compile(r"\b(?:N|native)\.(?:W_|B_)\w+|\bREG\s*\[")
    offenders = []
    for path in sorted((ROOT / "musclesim").rglob("*.py")):
        if path.name == "native.py" and path.parent.name == "sim":
            continue
        for no, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            if pattern.search(line):
                offenders.append(f"{path.relative_to(ROOT)}:{no}: {line.strip()}")
    assert offenders == []
