"""On a cold numba cache, musclesim.sim.warm compiles in a child process and loads from the cache
(so that a first run computes with the same machine code as every later one)."""

from __future__ import annotations

import ast
import os
import subprocess
import sys

import numba
import pytest

from musclesim.muscles import compile_notice
from musclesim.sim import warm


def _jitted(offset: float):
    def f(x):
        return x + offset
    f.__module__ = "musclesim.muscles.fake_warm"
    return numba.njit(f)  # no cache: its first call is a compile


@pytest.fixture
def fake_step(monkeypatch):
    """A warm-up path 'fake' whose step needs a compile; the done set and the listener left clean."""
    calls = []
    fn = _jitted(1.0)

    def step(kind):
        calls.append(kind)
        assert fn(1.0) == 2.0

    monkeypatch.setattr(warm, "PATHS", warm.PATHS + ("fake",))
    monkeypatch.setitem(warm._STEPS, "fake", step)
    monkeypatch.setattr(warm, "_done", set())
    monkeypatch.setattr(compile_notice._listener, "shown", False)
    monkeypatch.delenv(warm.CHILD_ENV, raising=False)
    return fn, calls


def test_a_cache_miss_is_refused_silently_and_leaves_nothing_half_done(fake_step, capsys):
    fn, calls = fake_step
    assert warm._load_cached([("fake", "hill_simple")]) == "musclesim.muscles.fake_warm._jitted.<locals>.f"
    assert not fn.overloads  # nothing compiled
    assert ("fake", "hill_simple") not in warm._done
    assert capsys.readouterr().err == ""  # the notice is the child's to print
    assert fn(2.0) == 3.0  # compiling still works afterwards


def test_the_child_compiles_then_this_process_loads(fake_step, monkeypatch):
    fn, calls = fake_step
    asked = []

    def child(paths, kinds, extra=()):  # stands in for python -c: "writes the cache" by compiling fn here
        asked.append((paths, kinds))
        fn(0.0)
        return True

    monkeypatch.setattr(warm, "_compile_in_child", child)
    assert warm.warm_up(("fake",), ("hill_simple",)) is True
    assert asked == [(("fake",), ("hill_simple",))]
    assert calls == ["hill_simple", "hill_simple"]  # refused once, then run on the loaded code
    assert ("fake", "hill_simple") in warm._done
    assert warm.warm_up(("fake",), ("hill_simple",)) is False  # once per process


def test_a_failed_child_falls_back_to_compiling_here_with_a_line(fake_step, monkeypatch, capsys):
    fn, calls = fake_step
    monkeypatch.setattr(warm, "_compile_in_child", lambda *args: False)
    assert warm.warm_up(("fake",), ("hill_simple",)) is True
    assert fn.overloads and ("fake", "hill_simple") in warm._done
    err = capsys.readouterr().err
    assert "compiling the kernels in a separate process failed; compiling them here" in err
    assert "fake_warm" in err  # names the first miss
    assert compile_notice.MESSAGE in err


def test_the_child_itself_compiles_in_place(fake_step, monkeypatch):
    fn, calls = fake_step
    monkeypatch.setenv(warm.CHILD_ENV, "1")
    monkeypatch.setattr(warm, "_compile_in_child", lambda *args: pytest.fail("a child started a child"))
    assert warm.warm_up(("fake",), ("hill_simple",)) is True
    assert calls == ["hill_simple"] and fn.overloads


_COLD = """
import sys
from numba.core import event
import musclesim.sim.warm as w
here = []
class Count(event.Listener):
    def on_start(self, ev):
        f = w.musclesim_function(ev)
        if f is not None:
            here.append(f.__qualname__)
    def on_end(self, ev):
        pass
run_here = w._compile_here
def counted(todo):
    c = Count()
    event.register("numba:compile", c)
    try:
        run_here(todo)
    finally:
        event.unregister("numba:compile", c)
w._compile_here = counted
children = []
start_child = w._compile_in_child
w._compile_in_child = lambda p, k, e=(): children.append((p, k)) or start_child(p, k, e)
w.warm_up(("simulate",), ("hill_simple",))
print("RESULT", repr((children, here)))
"""


def test_a_cold_cache_is_compiled_by_a_child_and_loaded_here(tmp_path):
    """A real cold cache (an empty NUMBA_CACHE_DIR): the first process starts one child, which compiles
    (its progress lines on stderr), and compiles nothing itself; the second finds the cache."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba")}
    env.pop(warm.CHILD_ENV, None)
    env.pop("MUSCLESIM_NO_PROGRESS", None)
    got = []
    for _ in range(2):
        out = subprocess.run([sys.executable, "-c", _COLD], env=env, capture_output=True, text=True, timeout=600)
        assert out.returncode == 0, out.stderr[-3000:]
        line = [ln for ln in out.stdout.splitlines() if ln.startswith("RESULT ")][-1]
        got.append((ast.literal_eval(line[len("RESULT "):]), out.stderr))
    (children, here), err = got[0]
    assert children == [(("simulate",), ("hill_simple",))] and here == []
    assert "compiling the numba kernels 1/1: simulate (hill_simple)" in err
    assert err.count(compile_notice.MESSAGE) == 1  # the child's; the refusing parent stays quiet
    (children, here), err = got[1]
    assert children == [] and here == [] and "compiling" not in err


def test_extra_functions_are_called_and_named_for_the_child(fake_step, monkeypatch):
    """``extra`` ("module:function" of a layer above sim) goes through the same refuse/child/load steps."""
    fn, calls = fake_step
    import types

    mod = types.ModuleType("musclesim_fake_extra")
    mod.warm = lambda: calls.append("extra") or fn(3.0)
    monkeypatch.setitem(sys.modules, "musclesim_fake_extra", mod)
    asked = []

    def child(paths, kinds, extra=()):
        asked.append((paths, kinds, extra))
        fn(0.0)
        return True

    monkeypatch.setattr(warm, "_compile_in_child", child)
    assert warm.warm_up((), ("hill_simple",), extra=["musclesim_fake_extra:warm"]) is True
    assert asked == [((), (), ("musclesim_fake_extra:warm",))]
    assert calls == ["extra", "extra"] and (warm.CALL, "musclesim_fake_extra:warm") in warm._done


def test_the_wrist_experiments_name_the_wrist_models_warm_up():
    from musclesim.experiments import registry
    from musclesim.wrist import model

    for name in ("wrist", "wrist_validation"):
        assert registry.protocol(name).WARM == ("musclesim.wrist.model:warm",)
    model.warm()  # runs (loads or compiles _run)
    assert model._run.signatures
