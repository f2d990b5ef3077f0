import os

# headless rendering for any test that imports mujoco; must be set before mujoco is imported
os.environ.setdefault("MUJOCO_GL", "egl")
