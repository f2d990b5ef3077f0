"""The executor interface and the resumable task record."""

import json
import sys

import pytest

from musclesim.executor import ExecutorError, TaskRecord, get_executor


def square(x):
    return {"x": x, "y": x * x}


@pytest.mark.parametrize("workers", [1, 2])
def test_map_returns_every_result_once(workers):
    tasks = {f"t{i}": i for i in range(9)}
    with get_executor(workers=workers) as ex:
        out = dict(ex.map(square, tasks))
    assert out == {f"t{i}": {"x": i, "y": i * i} for i in range(9)}


def test_bad_executor_and_workers():
    with pytest.raises(ValueError, match="unknown executor 'slurm'; available: local, dask$"):
        get_executor("slurm")
    with pytest.raises(ValueError, match="--workers 0"):
        get_executor(workers=0)
    with pytest.raises(ExecutorError, match="--address tcp://127.0.0.1:8786: only --executor dask connects"):
        get_executor("local", address="tcp://127.0.0.1:8786")
    with pytest.raises(ExecutorError, match="--executor dask needs --address tcp://HOST:PORT"):
        get_executor("dask")


@pytest.fixture
def without_dask(monkeypatch):
    """As if the dask extra were not installed: importing distributed fails."""
    monkeypatch.setitem(sys.modules, "distributed", None)
    monkeypatch.delitem(sys.modules, "musclesim.executor.dask", raising=False)


def test_dask_without_the_extra_says_how_to_install_it(without_dask, capsys, tmp_path):
    with pytest.raises(ExecutorError) as exc:
        get_executor("dask", address="tcp://127.0.0.1:8786")
    assert str(exc.value).endswith("install it with: pip install 'musclesim[dask]'")
    # the command line, for run and fit: one line, exit 2, before anything runs or is written
    from musclesim.app.cli import main

    for argv in (["run", "exp2a", "--quick", "--out", str(tmp_path / "r")],
                 ["fit", str(tmp_path / "recordings.csv"), "--out", str(tmp_path / "f")]):
        assert main(argv + ["--executor", "dask", "--address", "tcp://127.0.0.1:8786"]) == 2
        err = capsys.readouterr().err
        assert err == ("musclesim: error: --executor dask needs Dask distributed, which is not installed here "
                       "(cannot import distributed); install it with: pip install 'musclesim[dask]'\n")
    assert list(tmp_path.iterdir()) == []


def test_executor_options_are_checked_before_anything_runs(capsys, tmp_path):
    from musclesim.app.cli import main

    assert main(["run", "exp2a", "--quick", "--executor", "dask", "--out", str(tmp_path / "r")]) == 2
    assert "--executor dask needs --address tcp://HOST:PORT" in capsys.readouterr().err
    assert main(["run", "exp2a", "--quick", "--address", "tcp://127.0.0.1:8786", "--out", str(tmp_path / "r")]) == 2
    assert "only --executor dask connects to a cluster" in capsys.readouterr().err
    assert main(["run", "exp2a", "--executor", "ray", "--out", str(tmp_path / "r")]) == 2
    assert "invalid choice: 'ray' (choose from 'local', 'dask')" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_record_resumes_and_ignores_a_torn_line(tmp_path):
    path = tmp_path / "tasks.jsonl"
    with TaskRecord(path) as rec:
        rec.add("a", 1.5)
        rec.add("b", {"x": None})
        rec.add("a", 99)  # already recorded: kept as first written
        with pytest.raises(ValueError, match="a result of None cannot be recorded"):
            rec.add("n", None)  # what the reader takes for a damaged record (test_faults.py, issue 32 row 24)
    with path.open("a") as fh:
        fh.write('{"key": "c", "resu')  # killed mid-write
    rec = TaskRecord(path)
    assert rec.done == {"a": 1.5, "b": {"x": None}}
    assert "c" not in rec and len(rec) == 2
    rec.add("c", [1, 2])
    rec.close()
    lines = [json.loads(l) for l in path.read_text().splitlines() if l.startswith('{"key":"')]
    assert [l["key"] for l in lines] == ["a", "b", "c"]
    assert TaskRecord(path).done["c"] == [1, 2]


def test_record_refuses_another_configuration(tmp_path):
    from musclesim.io import UserError
    path = tmp_path / "tasks.jsonl"
    with TaskRecord(path) as rec:
        rec.bind_config("abc", "configuration of exp2a.toml")
        rec.add("t1", 1.0)
    with TaskRecord(path) as rec:
        rec.bind_config("abc", "configuration of exp2a.toml")  # same set-up: resumes
        assert rec.done["t1"] == 1.0
    with TaskRecord(path) as rec, pytest.raises(UserError, match="another configuration of exp2a.toml "
                                                                 r"\(fingerprint abc, now xyz\)"):
        rec.bind_config("xyz", "configuration of exp2a.toml")


_FORKED_WORKER_STATE = """
from musclesim.executor import LocalExecutor
def loaded(_):
    from musclesim.muscles import kinds
    from musclesim.sim import native as N
    # every kind's own entry points (kinds.KindSpec.kernels) hold compiled code
    counts = {f"{s.name}.{e}": len(getattr(s.kernels, e).signatures) for s in kinds.TABLE
              for e in ("init", "step", "evaluate", "run")}
    counts["native callback"] = len(N._CFUNC)  # the MuJoCo callback (its callees come with it)
    return counts
with LocalExecutor(2) as ex:
    print("LOADED", sorted(dict(ex.map(loaded, {"a": 0, "b": 1})).items()))
"""


def test_forked_workers_inherit_the_loaded_kernels():
    """LocalExecutor loads (on a cold numba cache: compiles) the kernels once before it forks, so
    its workers start with them instead of each compiling the same kernels at the same time on a
    first run. In a fresh process that has run no simulation: each worker's kernel dispatchers
    already hold compiled code when its first task starts."""
    import ast
    import subprocess

    out = subprocess.run([sys.executable, "-c", _FORKED_WORKER_STATE], capture_output=True, text=True, timeout=900)
    assert out.returncode == 0, out.stderr[-3000:]
    line = [ln for ln in out.stdout.splitlines() if ln.startswith("LOADED ")][-1]
    per_worker = dict(ast.literal_eval(line[len("LOADED "):]))
    assert set(per_worker) == {"a", "b"}
    for counts in per_worker.values():
        assert all(n >= 1 for n in counts.values()), counts


_DECLARED_PATHS = """
from musclesim.executor import LocalExecutor
def loaded(_):
    from musclesim.muscles import kinds
    from musclesim.sim import native as N
    # each kind's prescribed-length run compiled once (one specialisation), the callback not at all
    return {"run": sorted({len(s.kernels.run.signatures) for s in kinds.TABLE}), "native callback": len(N._CFUNC)}
loaded.warm = ("simulate",)
with LocalExecutor(2) as ex:
    print("LOADED", sorted(dict(ex.map(loaded, {"a": 0, "b": 1})).items()))
"""


def test_a_task_that_declares_its_paths_gets_only_those_loaded():
    """A task function that says it only runs prescribed-length simulations (``warm = ("simulate",)``,
    as Exp 1's ``execute`` does) gets the simulate kernel loaded before the fork and not the MuJoCo
    callback: a first ``musclesim run exp1b`` does not compile what it never calls."""
    import ast
    import subprocess

    out = subprocess.run([sys.executable, "-c", _DECLARED_PATHS], capture_output=True, text=True, timeout=900)
    assert out.returncode == 0, out.stderr[-3000:]
    line = [ln for ln in out.stdout.splitlines() if ln.startswith("LOADED ")][-1]
    for counts in dict(ast.literal_eval(line[len("LOADED "):])).values():
        assert counts == {"run": [1], "native callback": 0}, counts


def test_warm_plan_and_paths_refuse_unknown_names():
    from musclesim.experiments.base import execute
    from musclesim.sim import warm

    assert warm.paths_of(execute) == ("simulate",)
    assert warm.paths_of(lambda x: x) == warm.PATHS
    with pytest.raises(ValueError, match="unknown muscle kind"):
        warm.plan(["huxley", "hux"])
    def bad(x):
        return x
    bad.warm = ("simulate", "gpu")
    with pytest.raises(ValueError, match="unknown path"):
        warm.paths_of(bad)
    warm.plan(None)


# ---- leaving a batch early: nothing of the pool may be left blocked -------------------------------------
def _slow_unless_first(args):
    import time

    if args["i"] > 0:
        time.sleep(30)
    return len(args["payload"])


_slow_unless_first.warm = ()  # no numba kernel to load before the workers fork


def test_leaving_a_batch_early_leaves_no_pool_thread_blocked():
    """Tasks whose arguments are larger than a pipe's buffer keep the pool's feeder thread in a write
    while both workers are busy; leaving the batch after the first result (what Ctrl-C does) must stop
    the workers and every thread of the pool within seconds. (With the futures cancelled before the
    workers were killed, the old _stop, CPython 3.11's pool thread could die on InvalidStateError and
    leave the feeder blocked for ever, which the interpreter's exit joins: 1 in 6-10 Ctrl-Cs of
    ``run exp1b --workers 2`` never returned. That race depends on thread timing; this test checks
    the property, tests/test_faults.py's Ctrl-C tests the command.)"""
    import multiprocessing
    import threading
    import time

    from musclesim.executor import LocalExecutor

    tasks = {f"t{i}": {"i": i, "payload": b"x" * 1_000_000} for i in range(6)}
    before = set(threading.enumerate())
    with pytest.raises(KeyboardInterrupt):
        with LocalExecutor(2) as ex:
            for _key, n in ex.map(_slow_unless_first, tasks):
                assert n == 1_000_000
                raise KeyboardInterrupt
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and (set(threading.enumerate()) - before or multiprocessing.active_children()):
        time.sleep(0.05)
    assert not (set(threading.enumerate()) - before), [t.name for t in set(threading.enumerate()) - before]
    assert multiprocessing.active_children() == []
