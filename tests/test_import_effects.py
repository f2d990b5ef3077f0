"""Nothing happens at import that a user did not ask for: importing musclesim.muscles or
musclesim.envs writes no file (numba's cache maintenance waits for the first compile or cache load)
and leaves os.environ as it was (MUJOCO_GL is set only while dm_control picks its backend); scenes
and Gymnasium ids are not registered as a side effect of importing the package."""

from __future__ import annotations

import importlib.util

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _files(*roots: Path) -> dict[str, tuple[int, int]]:
    out = {}
    for root in roots:
        for p in root.rglob("*"):
            if p.is_file():
                st = p.stat()
                out[str(p)] = (st.st_size, st.st_mtime_ns)
    return out


def _run(code: str, tmp_path: Path) -> dict:
    """Run ``code`` in a fresh headless interpreter (no display, no MUJOCO_GL, an empty numba cache
    folder, a fresh HOME) and return the JSON it prints last."""
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "MUJOCO_GL")}
    home, cache, cwd = tmp_path / "home", tmp_path / "numba-cache", tmp_path / "cwd"
    for d in (home, cache, cwd):
        d.mkdir()
    env.update(HOME=str(home), NUMBA_CACHE_DIR=str(cache), PYTHONDONTWRITEBYTECODE="1")
    r = subprocess.run([sys.executable, "-c", code], cwd=cwd, env=env, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    return json.loads(r.stdout.strip().splitlines()[-1])


_PROBE = """
import json, os
before = dict(os.environ)
import {module}
after = dict(os.environ)
changed = sorted(k for k in set(before) | set(after) if before.get(k) != after.get(k))
extra = {extra}
print(json.dumps({{"changed": changed, **extra}}))
"""


@pytest.mark.parametrize("module", ["musclesim.muscles", "musclesim.envs"])
def test_import_writes_no_file_and_sets_no_variable(module, tmp_path):
    trees = (ROOT / "musclesim", tmp_path)
    before = _files(*trees)
    extra = ("{'backend': __import__('dm_control._render', fromlist=['x']).BACKEND}" if module == "musclesim.envs"
             else "{}")
    res = _run(_PROBE.format(module=module, extra=extra), tmp_path)
    assert res["changed"] == []
    assert _files(*trees) == before  # not the numba cache folder's stamp, not a bytecode file, nothing
    if module == "musclesim.envs":
        import ctypes.util
        if ctypes.util.find_library("EGL"):  # the scoped MUJOCO_GL still chose EGL for dm_control
            assert res["backend"] == "egl"


def test_cache_maintenance_runs_before_the_first_compile(tmp_path):
    """The stale-entry drop (jitcache) is deferred, not lost: the first numba compilation of the
    process (any function) runs it, before anything can be loaded from the cache."""
    code = """
import json, os
from pathlib import Path
import musclesim.muscles
from musclesim.muscles import jitcache
cache = Path(os.environ["NUMBA_CACHE_DIR"])
before = sorted(str(p.name) for p in cache.rglob("*") if p.is_file())  # numba makes the folders
from numba import njit
njit(lambda x: x + 1)(1)
after = sorted(str(p.name) for p in cache.rglob("*") if p.is_file())
print(json.dumps({"changed": [], "before": before, "after": after, "pending": jitcache.run_pending()}))
"""
    res = _run(code, tmp_path)
    assert res["before"] == []
    assert "kernels.sources-digest" in res["after"] and res["pending"] == 0


def test_importing_the_experiments_registers_no_scene(tmp_path):
    code = """
import json
from musclesim.render import scenes
own = sorted(scenes.SCENES)
from musclesim.experiments import registry
t = registry.render_targets()
print(json.dumps({"changed": [], "own": own, "after": sorted(scenes.SCENES), "targets": t.names(),
                  "globals": [k for k in vars(scenes) if k.startswith("_ENV")]}))
"""
    res = _run(code, tmp_path)
    assert res["own"] == res["after"] == ["exp3", "wrist"]
    assert res["targets"] == ["exp2a", "exp2b", "exp3", "myoelbow_compare", "wrist"] and res["globals"] == []


def test_gymnasium_ids_come_with_the_adapter_module(tmp_path):
    pytest.importorskip("gymnasium")
    code = """
import json
import gymnasium
import musclesim.envs
plain = [i for i in gymnasium.registry if i.startswith("musclesim/")]
import musclesim.envs.gym
print(json.dumps({"changed": [], "plain": plain, "adapter": sorted(i for i in gymnasium.registry if i.startswith("musclesim/"))}))
"""
    res = _run(code, tmp_path)
    assert res["plain"] == []
    # the five bundled tasks, and myoElbow's pose task where myo-sim is installed (envs.gym.MODEL_IDS)
    myo = importlib.util.find_spec("myo_sim") is not None
    assert "musclesim/Arm2dofReach-v0" in res["adapter"] and len(res["adapter"]) == 5 + myo
    assert ("musclesim/MyoElbowPose-v0" in res["adapter"]) == myo
