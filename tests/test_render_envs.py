"""Muscles drawn wherever an RL user renders (``physics.render()``, Gymnasium ``rgb_array``), the
Gymnasium ids, and a quiet ``import musclesim.envs`` (no GLFW warning, no Gymnasium needed)."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from musclesim import envs
from musclesim.render import gl

needs_gl = pytest.mark.skipif(gl.available() is None, reason="no OpenGL backend on this machine")
H, W = 120, 160


def red(img: np.ndarray) -> np.ndarray:
    """Pixels of a strongly activated muscle (the red end of the map; nothing else in the arm
    scenes is red: the arm is tan, the ball blue, the floor grey, the target green)."""
    i = img.astype(int)
    return (i[..., 0] > 120) & (i[..., 0] - i[..., 1] > 80) & (i[..., 0] - i[..., 2] > 80)


def pulled_arm():
    """arm1dof with the flexor fully excited for 50 ms: m1 activation ~0.9, m2 ~0."""
    env = envs.load("arm1dof", "stabilise", muscle="hill_simple", task_kwargs={"random": 0})
    env.reset()
    for _ in range(5):
        env.step(np.array([1.0, 0.0]))
    return env


@needs_gl
def test_physics_render_draws_the_muscles():
    env = pulled_arm()
    act = env.physics.muscle_activations()
    assert act[0] > 0.6 and act[1] < 0.1
    plain = env.physics.render(H, W, camera_id="side", muscles=False)
    drawn = env.physics.render(H, W, camera_id="side")
    changed = np.abs(drawn.astype(int) - plain).sum(-1) > 30
    assert changed.sum() > 40                      # both muscles' capsules
    assert red(drawn).sum() > 15 and red(plain).sum() == 0  # the active flexor is red, only when drawn
    # rendering does not move anything: the same frame again
    assert np.array_equal(drawn, env.physics.render(H, W, camera_id="side"))


@needs_gl
def test_user_scene_callback_still_runs():
    env = pulled_arm()
    seen = []
    for muscles in (False, True):
        env.physics.render(H, W, muscles=muscles, scene_callback=lambda physics, scene: seen.append(scene.ngeom))
    assert seen[1] - seen[0] == 4  # two muscles of one joint: two capsules each, added before the user's hook


# ---- Gymnasium ------------------------------------------------------------------------------------
gymnasium = pytest.importorskip("gymnasium")
from gymnasium.utils.env_checker import check_env  # noqa: E402

from musclesim.envs import gym as msgym  # noqa: E402

EXPECTED = ["musclesim/Arm1dofStabilise-v0", "musclesim/Arm2dofStabilise-v0", "musclesim/Arm2dofReach-v0",
            "musclesim/Arm2dofReachFh-v0", "musclesim/WristHold-v0"]


def test_ids_registered_on_import_once_per_task():
    assert list(msgym.ids()) == EXPECTED and len(EXPECTED) == len(envs.ALL_TASKS)
    assert all(i in gymnasium.registry for i in EXPECTED)
    assert msgym.register_all() == []  # idempotent


@pytest.mark.filterwarnings("ignore:.*Box observation space m:UserWarning")  # observations are unbounded
@pytest.mark.parametrize("env_id", EXPECTED)
def test_gymnasium_check_env(env_id):
    env = gymnasium.make(env_id, muscle="hill_simple", task_kwargs={"time_limit": 0.05},
                         render_mode="rgb_array", render_width=64, render_height=48)
    try:
        check_env(env.unwrapped, skip_render_check=False)
        u = env.unwrapped
        assert u.physics.muscle_kinds == ("hill_simple",) * u.action_space.shape[0]
        obs, _ = env.reset(seed=3)
        again, _ = u.reset(seed=3)
        assert all(np.array_equal(obs[k], again[k]) for k in obs)  # the seed fixes the episode
        frame = env.render()
        assert frame.shape == (48, 64, 3) and frame.dtype == np.uint8
    finally:
        env.close()


@needs_gl
def test_gymnasium_rgb_array_draws_the_muscles():
    env = gymnasium.make("musclesim/Arm1dofStabilise-v0", muscle="huxley", render_mode="rgb_array",
                         render_width=W, render_height=H, camera_id="side",
                         muscle_overrides={"*": {"n_bins": 150}})
    env.reset(seed=0)
    for _ in range(5):
        _, reward, terminated, truncated, info = env.step(np.array([1.0, 0.0]))
    assert set(info["reward_terms"]) == {"upright", "effort"}
    assert reward == pytest.approx(sum(info["reward_terms"].values()))
    frame = env.render()
    plain = env.unwrapped.physics.render(H, W, camera_id="side", muscles=False)
    assert red(frame).sum() > 15 and red(plain).sum() == 0
    env.close()


@needs_gl
def test_shimmy_rgb_array_draws_the_muscles():
    shimmy = pytest.importorskip("shimmy")
    env = pulled_arm()
    g = shimmy.DmControlCompatibilityV0(env, render_mode="rgb_array",
                                        render_kwargs={"height": H, "width": W, "camera_id": "side"})
    assert red(g.render()).sum() > 15


def test_termination_and_truncation():
    env = gymnasium.make("musclesim/Arm1dofStabilise-v0", muscle="hill_simple", task_kwargs={"time_limit": 0.05})
    env.reset(seed=0)
    ends = [env.step(np.array([0.2, 0.2]))[2:4] for _ in range(5)]
    assert ends[-1] == (False, True) and all(e == (False, False) for e in ends[:-1])  # time limit: truncated
    env = gymnasium.make("musclesim/Arm1dofStabilise-v0", muscle="hill_simple")
    env.reset(seed=0)
    for _ in range(100):
        _, _, terminated, truncated, _ = env.step(np.array([1.0, 0.0]))  # pulls the ball over
        if terminated or truncated:
            break
    assert terminated and not truncated


# ---- import hygiene -------------------------------------------------------------------------------
def _python(code: str, **env) -> subprocess.CompletedProcess:
    base = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "DISPLAY", "WAYLAND_DISPLAY",
                                                              "PYOPENGL_PLATFORM")}
    return subprocess.run([sys.executable, "-c", code], env={**base, **env}, capture_output=True, text=True,
                          timeout=300)


def _unexpected(stderr: str) -> list[str]:
    """stderr lines other than musclesim's one-time "compiling the numba kernels" notice."""
    return [line for line in stderr.splitlines() if not line.startswith("musclesim: compiling")]


def test_headless_import_prints_nothing():
    r = _python("from musclesim import envs; import os; print(os.environ.get('MUJOCO_GL'))")
    assert r.returncode == 0 and _unexpected(r.stderr) == []
    assert r.stdout.strip() in ("egl", "osmesa", "None")


def test_import_without_gymnasium_is_quiet():
    r = _python("import sys; sys.modules['gymnasium'] = None\n"
                "from musclesim import envs\n"
                "print(len(envs.ALL_TASKS), 'musclesim.envs.gym' in sys.modules)")
    assert r.returncode == 0 and _unexpected(r.stderr) == [] and r.stdout.split() == ["5", "False"]


@needs_gl
def test_physics_render_then_a_video_exits_cleanly(tmp_path):
    """dm_control's EGL context and musclesim's renderer in one process: no EGL_BAD_DISPLAY
    tracebacks at interpreter exit (render.gl shares dm_control's display)."""
    r = _python("from musclesim import envs\n"
                "from musclesim.render import record_episode\n"
                "e = envs.load('wrist', 'hold', muscle='hill_simple', task_kwargs={'time_limit': 0.01})\n"
                "e.reset(); e.physics.render(24, 32)\n"
                f"record_episode(e, {str(tmp_path / 'w.mp4')!r}, policy='zero', width=32, height=24)\n"
                "e.physics.render(24, 32); print('done')")
    assert r.returncode == 0 and r.stdout.split() == ["done"] and _unexpected(r.stderr) == [], r.stderr[-2000:]
