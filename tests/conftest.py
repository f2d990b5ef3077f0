"""Session set-up shared by every test file.

The suite runs on every core (``bash scripts/test.sh`` passes ``-n auto --dist loadfile`` to
pytest-xdist): each test file runs whole in one worker process, so a module-scoped fixture (one
experiment run, one built wheel) is made once, and the files known to be slow are handed out first
(:data:`SLOW_FIRST`) so that no worker is left with a long one at the end.

The workers share numba's on-disk cache (``__pycache__`` beside the kernels, or
``NUMBA_CACHE_DIR``). numba writes each entry atomically (a temporary file renamed into place), so
two processes that compile the same kernel at once do not corrupt it, but they do pay the compile
twice, and the cache's stale-kernel check (:mod:`musclesim.muscles.jitcache`) would run in both at
once. So before the workers start, :func:`pytest_sessionstart` loads -- on a cold cache: compiles
-- every kernel entry point once, in one child process (:func:`musclesim.sim.warm.warm_up`); the
workers then find them all on disk.
"""

import os
import subprocess
import sys
import time

import pytest

# headless rendering for any test that imports mujoco; must be set before mujoco is imported
os.environ.setdefault("MUJOCO_GL", "egl")

#: test files that take a minute or more (``--durations`` of a full run), in the order they are handed out
SLOW_FIRST = ("test_wheel.py", "test_docs.py", "test_readme.py", "test_faults.py", "test_executor_dask.py",
              "test_ensemble.py", "test_exp2_search.py", "test_wrist_fit.py")

_WARM = "from musclesim.sim.warm import warm_up; warm_up()"


def _xdist_controller(config) -> bool:
    """Whether this process hands tests to xdist workers (not a worker, not a plain run)."""
    if hasattr(config, "workerinput"):
        return False
    n = getattr(config.option, "numprocesses", None)
    return bool(n) and getattr(config.option, "dist", "no") != "no"


@pytest.hookimpl(tryfirst=True)  # before xdist starts its workers (its hook is trylast)
def pytest_sessionstart(session):
    if not _xdist_controller(session.config):
        return
    t0 = time.perf_counter()
    print("tests: loading the numba kernels once before the workers start "
          "(on a cold cache this compiles them: 1-3 minutes)", file=sys.stderr, flush=True)
    done = subprocess.run([sys.executable, "-c", _WARM])  # its progress lines go to our stderr
    if done.returncode != 0:  # the tests that need the kernels report it; the others still run
        print(f"tests: the kernel warm-up exited {done.returncode}", file=sys.stderr, flush=True)
    print(f"tests: kernels ready in {time.perf_counter() - t0:.0f} s", file=sys.stderr, flush=True)


def pytest_collection_modifyitems(session, config, items):
    """The slow files first (a stable sort: the order within a file and among the rest is kept);
    tests marked ``slow`` (MyoSuite's large models) run only with MUSCLESIM_SLOW=1."""
    def rank(item) -> int:
        name = os.path.basename(str(item.fspath))
        return SLOW_FIRST.index(name) if name in SLOW_FIRST else len(SLOW_FIRST)
    items.sort(key=rank)
    if os.environ.get("MUSCLESIM_SLOW") == "1":
        return
    skip = pytest.mark.skip(reason="slow: set MUSCLESIM_SLOW=1 to run MyoSuite's large models")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)
