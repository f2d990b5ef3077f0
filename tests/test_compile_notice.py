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
