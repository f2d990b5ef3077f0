import os

# headless rendering for any test that imports mujoco; must be set before mujoco is imported
os.environ.setdefault("MUJOCO_GL", "egl")


def pytest_collection_modifyitems(config, items):
    """Tests marked ``slow`` (MyoSuite's large models) run only with MUSCLESIM_SLOW=1."""
    import pytest

    if os.environ.get("MUSCLESIM_SLOW") == "1":
        return
    skip = pytest.mark.skip(reason="slow: set MUSCLESIM_SLOW=1 to run MyoSuite's large models")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)
