"""The one-line notice before numba compiles musclesim's kernels (cache misses only)."""

from __future__ import annotations

import numba
import pytest
from numba.core import event

from musclesim.muscles import compile_notice


def _jitted(module: str, offset: float):
    def f(x):
        return x + offset
    f.__module__ = module
    return numba.njit(f)  # no cache: every new function is a compile, i.e. a "numba:compile" event


@pytest.fixture
def notice(monkeypatch):
    monkeypatch.setattr(compile_notice._listener, "shown", True)  # the package's own: silent here
    listener = compile_notice._Notice()
    event.register("numba:compile", listener)
    yield listener
    event.unregister("numba:compile", listener)


def test_notice_once_for_musclesim_compiles(notice, capsys):
    assert _jitted("musclesim.muscles.fake", 1.0)(1.0) == 2.0
    assert _jitted("musclesim.sim.fake", 2.0)(1.0) == 3.0
    err = capsys.readouterr().err
    assert err.count(compile_notice.MESSAGE) == 1
    assert err.strip() == compile_notice.MESSAGE


def test_no_notice_for_other_code(notice, capsys):
    assert _jitted("somebody_else", 1.0)(1.0) == 2.0
    assert capsys.readouterr().err == ""
    assert not notice.shown


# ---- a second run compiles nothing -----------------------------------------------------------------
_WRIST_PIECE = """
import sys
from numba.core import event
compiled = []
class Count(event.Listener):
    def on_start(self, ev):
        f = getattr((ev.data or {}).get("dispatcher"), "py_func", None)
        if (getattr(f, "__module__", "") or "").startswith("musclesim."):
            compiled.append(f"{f.__module__}.{f.__qualname__}")
    def on_end(self, ev):
        pass
event.register("numba:compile", Count())
import numpy as np
from musclesim.wrist.fitting import nominal_huxley
from musclesim.wrist.model import load_setup, mjcf_hand, ramp_reference, simulate_reduced
t = np.arange(0.0, 0.005, 1e-4)
qh = ramp_reference(t, 0.001, 3.25, 0.15)
tau, F = simulate_reduced(load_setup(n_bins=60), nominal_huxley(), mjcf_hand(), qh, 1e-4, 1.5)
assert np.all(np.isfinite(tau))
print("COMPILED", sorted(set(compiled)))
"""


def _compiled_in_child(code: str, env: dict) -> list[str]:
    import ast
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=900)
    assert out.returncode == 0, out.stderr[-3000:]
    line = [ln for ln in out.stdout.splitlines() if ln.startswith("COMPILED ")][-1]
    return ast.literal_eval(line[len("COMPILED "):])


def test_the_wrist_model_compiles_nothing_on_its_second_run():
    """The reduced wrist model (the wrist fit's inner loop, ``musclesim.wrist.model._run``) is found
    in numba's disk cache by the next process: it used to be ``cache=False`` and was compiled (and
    the compile notice printed) on every ``musclesim run wrist``. Two processes in turn on the
    project's own cache (warm after the first test run: this test stays cheap); the second may
    compile no musclesim function."""
    import os

    env = dict(os.environ)
    _compiled_in_child(_WRIST_PIECE, env)              # fills the cache where it was cold
    assert _compiled_in_child(_WRIST_PIECE, env) == []


def test_long_compiles_say_how_far_they_have_come(notice, capsys, monkeypatch):
    """After the notice, a compile that starts EVERY seconds after the last line says what it is
    for (compile_notice.doing), which function it has reached, for how long and how many functions
    the compiles have taken so far."""
    monkeypatch.setattr(compile_notice._listener, "on_start", lambda ev: None)  # the package's own: silent
    monkeypatch.setattr(compile_notice, "_listener", notice)  # doing() names this one's block
    monkeypatch.setattr(compile_notice, "EVERY", 0.0)  # every compile after the first is "late"
    monkeypatch.delenv("MUSCLESIM_NO_PROGRESS", raising=False)
    with compile_notice.doing("1/2 simulate (huxley)"):
        assert _jitted("musclesim.muscles.fake", 3.0)(1.0) == 4.0
        assert _jitted("musclesim.muscles.fake", 4.0)(1.0) == 5.0
    assert notice.what == ""
    lines = capsys.readouterr().err.strip().splitlines()
    assert lines[0] == compile_notice.MESSAGE and len(lines) == 2, lines
    assert lines[1].startswith("musclesim: still compiling the numba kernels (1/2 simulate (huxley)): _jitted.<locals>.f (")
    assert " s so far, " in lines[1] and lines[1].endswith(" functions)")
    monkeypatch.setenv("MUSCLESIM_NO_PROGRESS", "1")  # silenced; the one notice is not
    assert _jitted("musclesim.muscles.fake", 5.0)(1.0) == 6.0
    assert capsys.readouterr().err == ""
