"""The installed wheel works where a pip user runs it: a clean virtual environment, run from a folder
outside the source tree.

The test builds the wheel from this checkout, installs it (with its dependencies, pinned by the
tested lock ``constraints.txt`` that the test command installed, so that pip takes them from its cache) into a fresh
``venv`` without system site-packages, and then, from an empty folder with no ``PYTHONPATH``:
``musclesim --version``, ``musclesim list``, ``musclesim run exp1a --quick``, one environment
episode and the README's Python quick start. An editable install cannot see a missing package-data
entry or a lookup that only works in the source tree; this can.

It takes 2-3 minutes (the install and numba's first compilation in the new environment), so it is
marked ``wheel``: ``bash scripts/test.sh -m "not wheel"`` leaves it out while developing; CI runs it.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import musclesim
from musclesim import resources

ROOT = Path(__file__).resolve().parent.parent

pytestmark = pytest.mark.wheel


def _run(cmd: list[str], *, cwd: Path, env: dict[str, str], timeout: float = 600) -> subprocess.CompletedProcess:
    done = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    if done.returncode != 0:
        pytest.fail(f"{' '.join(cmd)} (in {cwd}) exited {done.returncode}\n--- stdout\n{done.stdout[-3000:]}"
                    f"\n--- stderr\n{done.stderr[-3000:]}")
    return done


def _readme_quick_start() -> str:
    """The first ```python block of README.md (the muscles' quick start)."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    m = re.search(r"^```python\n(.*?)^```", text, flags=re.S | re.M)
    assert m, "README.md has no ```python block"
    return m.group(1)


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> tuple[Path, dict[str, str], Path]:
    """(venv python, environment for commands, an empty working folder outside the tree)."""
    base = tmp_path_factory.mktemp("wheel")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV", "PYTHONHOME")}
    env["MUJOCO_GL"] = "egl"
    env["MUSCLESIM_NO_PROGRESS"] = "1"
    dist = base / "dist"
    # built from a copy of the tracked sources: the build writes build/ and *.egg-info beside them, which
    # must not land in the checkout that the other test workers are importing from
    src = base / "src"
    shutil.copytree(ROOT, src, ignore=shutil.ignore_patterns(".git", ".venv", "__pycache__", "*.egg-info", "build",
                                                             "dist", "_build", "_generated", "results", ".pytest_cache"))
    _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(dist), str(src)], cwd=base, env=env)
    wheels = sorted(dist.glob("musclesim-*.whl"))
    assert len(wheels) == 1, wheels
    venv = base / "venv"
    _run([sys.executable, "-m", "venv", str(venv)], cwd=base, env=env)
    py = venv / "bin" / "python"
    # the tested lock the test command installed (scripts/_env.sh): pip takes every pin from its cache
    pins = ROOT / "constraints.txt"
    _run([str(py), "-m", "pip", "install", "-q", "-c", str(pins), str(wheels[0])], cwd=base, env=env, timeout=900)
    env["PATH"] = f"{venv / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    work = base / "elsewhere"
    work.mkdir()
    return py, env, work


def test_wheel_imports_from_the_venv_not_the_tree(installed):
    py, env, work = installed
    code = ("import json, musclesim, musclesim.resources as r; print(json.dumps({'pkg': musclesim.__file__, "
            "'version': musclesim.__version__, 'models': str(r.models_dir()), 'scenarios': str(r.scenarios_dir()), "
            "'card': str(r.doc_path('models')), 'n_models': len(r.list_models()), "
            "'n_scenarios': len(r.list_scenarios())}))")
    got = json.loads(_run([str(py), "-c", code], cwd=work, env=env).stdout)
    venv = py.parent.parent.resolve()
    for key in ("pkg", "models", "scenarios", "card"):
        assert Path(got[key]).resolve().is_relative_to(venv), (key, got[key])
    assert got["version"] == musclesim.__version__
    assert got["n_models"] == len(resources.list_models())
    assert got["n_scenarios"] == len(resources.list_scenarios())
    # the shipped docs are self-contained: every page docs/index.md lists is in the wheel (the two
    # references the site generates, CLI and API, are named as such on that page)
    docs = Path(got["card"]).parent
    index = (docs / "index.md").read_text(encoding="utf-8")
    listed = [ln.strip() for ln in index.splitlines() if re.fullmatch(r"guide/[\w-]+", ln.strip())]
    assert listed and all((docs / f"{page}.md").is_file() for page in listed), listed
    typed = _run([str(py), "-c", "import musclesim, pathlib; print((pathlib.Path(musclesim.__file__).parent "
                  "/ 'py.typed').is_file())"], cwd=work, env=env).stdout.strip()
    assert typed == "True"


def test_wheel_command_line(installed):
    py, env, work = installed
    assert _run(["musclesim", "--version"], cwd=work, env=env).stdout.strip() == f"musclesim {musclesim.__version__}"
    listed = _run(["musclesim", "list"], cwd=work, env=env).stdout
    names = [line.split()[0] for line in listed.splitlines() if line.strip()]
    assert set(resources.list_scenarios()) <= set(names), names
    _run(["musclesim", "run", "exp1a", "--quick", "--out", "res"], cwd=work, env=env)
    summary = json.loads((work / "res" / "summary.json").read_text())
    assert summary["scenario"] == "exp1a" and summary["checks"]
    report = (work / "res" / "report.md").read_text()
    link = re.search(r"\[docs/models\.md\]\((docs/models\.md)\)", report)
    assert link and (work / "res" / link.group(1)).is_file()  # the model card travels with the results


def test_wheel_environment_episode(installed):
    py, env, work = installed
    code = ("import numpy as np\nfrom musclesim import envs\n"
            "e = envs.load('arm1dof', 'stabilise', muscle='hill_simple', task_kwargs={'random': 0, 'time_limit': 0.2})\n"
            "ts = e.reset(); n = 0\n"
            "while not ts.last():\n    ts = e.step(np.full(e.action_spec().shape, 0.3)); n += 1\n"
            "print(n, float(ts.reward))\n")
    steps, reward = _run([str(py), "-c", code], cwd=work, env=env).stdout.split()
    assert int(steps) == 20  # 0.2 s at the 10 ms control step
    assert 0.0 <= float(reward) <= 1.0


def test_wheel_readme_quick_start(installed):
    py, env, work = installed
    code = _readme_quick_start() + "\nprint(float(r.force[-1]), len(r.force))\n"
    force, n = _run([str(py), "-c", code], cwd=work, env=env).stdout.splitlines()[-1].split()  # the example prints too
    assert int(n) > 0 and float(force) > 0.0
