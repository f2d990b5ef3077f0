"""Offscreen rendering and videos (musclesim.render), headless through EGL.

Tiny frames and few of them: the whole file runs in well under a minute on two CPU cores with
Mesa's software EGL. Every test but the backend-selection ones skips, with the reason, when this
machine has no OpenGL backend at all.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import imageio.v3 as iio
import mujoco
import numpy as np
import pytest

from musclesim.app import cli
from musclesim.io import UserError
from musclesim.render import gl
from musclesim.render.paths import HIGH, LOW, colour, muscle_paths
from musclesim.render.renderer import Renderer
from musclesim.render.video import (check_output, frame_indices, load_recording, save_recording, write_clips,
                                    write_video, clip_from_recording)
from musclesim.sim import Event, Simulation, load_model, rollout

BACKEND = gl.available()
needs_gl = pytest.mark.skipif(BACKEND is None, reason="no OpenGL backend on this machine (tried "
                              f"{', '.join(gl.candidates())}); install Mesa EGL (libegl1 libgl1-mesa-dri) or OSMesa")
W, H = 64, 48
TENDONS_1DOF = ("m1_flexor", "m2_extensor")


def read_video(path: Path) -> np.ndarray:
    return iio.imread(path, plugin="FFMPEG")


@pytest.fixture(scope="module")
def model():
    return load_model("arm_1dof_ball")[0]


@pytest.fixture(scope="module")
def rec():
    """0.3 s of the 1-DoF arm: flexor switched fully on at 0.1 s, so the arm rotates and m1's
    activation rises from 0.05 towards 1 while m2 stays at 0.05."""
    with Simulation.load("arm_1dof_ball", kind="hill_expanded", activation=0.05) as sim:
        return rollout(sim, 0.3, excitation=lambda t: np.array([0.05 + 0.95 * (t >= 0.1), 0.05]),
                       events=[Event(0.05, dqvel={"shoulder": 0.5})])


def muscle_mask(r: Renderer, qpos, paths, values) -> tuple[np.ndarray, np.ndarray]:
    plain = r.frame(qpos).astype(int)
    drawn = r.frame(qpos, paths=paths, values=values).astype(int)
    return np.abs(drawn - plain).sum(-1) > 30, drawn


# ---- backend selection (no GL needed) ------------------------------------------------------------
def test_candidates_follow_display_and_user_choice():
    assert gl.candidates({}) == ["egl", "osmesa"]
    assert gl.candidates({"DISPLAY": ":0"}) == ["glfw", "egl", "osmesa"]
    assert gl.candidates({"MUJOCO_GL": "osmesa", "DISPLAY": ":0"}) == ["osmesa"]  # the user's choice only
    assert gl.candidates({"MUJOCO_GL": "off"}) == []


def test_configure_never_overrides_the_user_and_does_nothing_once_mujoco_is_imported():
    # import musclesim registers the engine plugins, which imports mujoco: configure() then changes
    # nothing (musclesim's renderer picks its backend when it is made: gl.open_context)
    code = ("from musclesim.render import gl; import os, sys; "
            "print(gl.configure(), os.environ.get('MUJOCO_GL'), 'mujoco' in sys.modules)")
    drop = ("MUJOCO_GL", "DISPLAY", "WAYLAND_DISPLAY", "PYOPENGL_PLATFORM")
    env = {k: v for k, v in os.environ.items() if k not in drop}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True).stdout.split()
    assert out == ["None", "None", "True"]
    out = subprocess.run([sys.executable, "-c", code], env={**env, "MUJOCO_GL": "osmesa"}, capture_output=True,
                         text=True, check=True).stdout.split()
    assert out == ["None", "osmesa", "True"]  # never overrides the user
    # an invalid value does not stop import musclesim: it leaves the environment (dm_control would refuse
    # it too) and stays the renderer's one candidate, which then reports it (test_faults' test_32_23)
    out = subprocess.run([sys.executable, "-c", code + "; print(gl.candidates())"], env={**env, "MUJOCO_GL": "bogus"},
                         capture_output=True, text=True, check=True).stdout.split()
    assert out == ["None", "None", "True", "['bogus']"]


def test_no_backend_error_lists_what_was_tried_and_what_to_install(monkeypatch):
    def broken(name, w, h):
        raise ImportError(f"lib{name} not found")

    monkeypatch.setattr(gl, "_create", broken)
    monkeypatch.delenv("MUJOCO_GL", raising=False)
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(gl.GLBackendError) as exc:
        gl.open_context(8, 8)
    msg = str(exc.value)
    assert "tried egl (ImportError: libegl not found); osmesa (ImportError: libosmesa not found)" in msg
    assert "apt-get install libegl1 libgl1-mesa-dri" in msg and "libosmesa6" in msg


def test_no_backend_from_the_command_line_is_one_line_and_leaves_no_file(monkeypatch, tmp_path, capsys):
    monkeypatch.setattr(gl, "_create", lambda name, w, h: (_ for _ in ()).throw(OSError("no device")))
    out = tmp_path / "v.mp4"
    rc = cli.main(["render", "exp2a", "--quick", "--muscle", "hill_simple", "--width", "32", "--height", "24",
                   "--out", str(out), "--no-progress"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "no usable OpenGL backend" in err[0] and "OSError: no device" in err[0]
    assert list(tmp_path.iterdir()) == []  # neither the video nor its partial file


# ---- frames ---------------------------------------------------------------------------------------
@needs_gl
def test_frame_is_not_blank_and_shows_the_muscles(model):
    paths = muscle_paths(model, TENDONS_1DOF)
    with Renderer(model, width=W, height=H, camera="side") as r:
        mask, img = muscle_mask(r, model.qpos0, paths, [0.5, 0.5])
    assert img.shape == (H, W, 3)
    assert img.std() > 20  # not one flat colour
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 20
    assert mask.sum() >= 20  # the two drawn muscles cover pixels the bare model does not


@needs_gl
def test_tendon_colour_follows_activation(model):
    paths = muscle_paths(model, TENDONS_1DOF)
    with Renderer(model, width=W, height=H, camera="side") as r:
        m0, low = muscle_mask(r, model.qpos0, paths, [0.0, 0.0])
        m1, high = muscle_mask(r, model.qpos0, paths, [1.0, 1.0])
    red_minus_green = lambda img, m: float((img[..., 0] - img[..., 1])[m].mean())  # noqa: E731
    assert red_minus_green(low, m0) < 25  # grey at activation 0 (LOW = 0.75, 0.75, 0.78)
    assert red_minus_green(high, m1) > 100  # red at activation 1 (HIGH = 0.85, 0.05, 0.05)
    np.testing.assert_allclose(colour(0.0)[:3], LOW)
    np.testing.assert_allclose(colour(2.0)[:3], HIGH)  # clipped
    np.testing.assert_allclose(colour(0.5)[:3], (LOW + HIGH) / 2, rtol=1e-6)


@needs_gl
def test_tendon_rgba_does_not_draw_fixed_tendons(model):
    """Why the muscles are drawn as extra scene geoms: MuJoCo draws no <fixed> tendon."""
    m = load_model("arm_1dof_ball")[0]
    with Renderer(m, width=W, height=H, camera="side") as r:
        a = r.frame(m.qpos0)
        m.tendon_rgba[:] = [1, 0, 0, 1]
        r.option.flags[mujoco.mjtVisFlag.mjVIS_TENDON] = 1
        b = r.frame(m.qpos0)
    assert np.array_equal(a, b)


@needs_gl
def test_rendering_never_touches_the_simulation():
    with Simulation.load("arm_1dof_ball", kind="huxley", activation=0.3) as sim:
        sim.step(40)
        sim.sync()
        before, calls, adv = sim.get_state(), sim.callback_calls, sim.advances
        qpos = sim.data.qpos.copy()
        with Renderer(sim.model, width=W, height=H) as r:
            for _ in range(3):
                r.frame(sim.data.qpos, paths=muscle_paths(sim.model, TENDONS_1DOF), values=sim.output("activation"))
        after = sim.get_state()
        assert sim.callback_calls == calls and sim.advances == adv
        assert np.array_equal(sim.data.qpos, qpos)
        assert np.array_equal(after.physics, before.physics) and np.array_equal(after.muscle, before.muscle)


@needs_gl
def test_unknown_camera_lists_the_cameras(model):
    with pytest.raises(UserError, match=r"unknown camera 'top'; cameras of this model: side, oblique"):
        Renderer(model, width=W, height=H, camera="top")


@needs_gl
def test_frame_larger_than_the_offscreen_buffer(model):
    m = load_model("arm_1dof_ball")[0]
    with pytest.raises(UserError, match=r'offwidth="700" offheight="480"'):
        Renderer(m, width=700, height=48, resize_buffer=False)
    with Renderer(m, width=700, height=48) as r:  # default: the buffer is enlarged
        assert r.frame(m.qpos0).shape == (48, 700, 3)
    assert m.vis.global_.offwidth == 700


# ---- videos ---------------------------------------------------------------------------------------
def test_frames_are_taken_at_the_video_rate():
    t = np.arange(8001) * 0.00025  # 2 s at 0.25 ms
    i = frame_indices(t, 30)
    assert len(i) == 61 and i[0] == 0 and i[1] == 133 and i[-1] == 8000  # 1/30 s = 133.3 steps
    assert len(frame_indices(t, 30, speed=0.1)) == 601
    assert len(frame_indices(t, 30, duration=3.0)) == 91


@needs_gl
def test_mp4_reads_back_with_the_right_frames(rec, tmp_path):
    out = tmp_path / "arm.mp4"
    res = write_video(rec, out, model="arm_1dof_ball", camera="side", fps=20, width=W, height=H, progress=False)
    frames = read_video(out)
    n = int(np.floor(0.3 * 20 + 1e-9)) + 1  # 7 frames: t = 0, 0.05, ..., 0.30 s
    assert res.frames == n and frames.shape == (n, H, W, 3)
    assert iio.immeta(out, plugin="FFMPEG")["codec"] == "h264"
    assert all(f.std() > 20 for f in frames)  # none blank
    diffs = [np.abs(frames[k + 1].astype(int) - frames[k]).sum(-1) for k in range(n - 1)]
    assert all((d > 40).sum() >= 5 for d in diffs[1:])  # the arm moves between consecutive frames
    assert not list(tmp_path.glob(".*partial*"))


@needs_gl
def test_gif_and_side_by_side(rec, tmp_path):
    a = clip_from_recording(rec, model="arm_1dof_ball", label="a")
    b = clip_from_recording(rec, model="arm_1dof_ball", colour_by="force", force_scale=600.0, label="b")
    out = tmp_path / "two.gif"
    res = write_clips([a, b], out, layout="side", fps=10, width=32, height=24, progress=False)
    frames = iio.imread(out, index=None)
    assert res.frames == 4 and frames.shape[:3] == (4, 24, 64)


@needs_gl
def test_saved_recording_renders_without_simulating(rec, tmp_path, capsys, monkeypatch):
    npz = save_recording(rec, tmp_path / "run.npz", model="arm_1dof_ball")
    saved = load_recording(npz)
    assert saved.tendons == TENDONS_1DOF and np.array_equal(saved.qpos, rec.qpos)
    monkeypatch.setattr(Simulation, "load", classmethod(lambda *a, **k: pytest.fail("simulated")))
    out = tmp_path / "run.mp4"
    rc = cli.main(["render", str(npz), "--fps", "10", "--width", "32", "--height", "24", "--out", str(out),
                   "--no-progress"])
    assert rc == 0 and read_video(out).shape == (4, 24, 32, 3)


@needs_gl
def test_render_scene_from_the_command_line(tmp_path, capsys):
    out = tmp_path / "exp2a.mp4"
    argv = ["render", "exp2a", "--quick", "--muscle", "hill_expanded", "--fps", "10", "--width", "32",
            "--height", "24", "--out", str(out), "--no-progress"]
    assert cli.main(argv) == 0
    assert read_video(out).shape == (31, 24, 64, 3)  # 3 s at 10 fps, two clips side by side
    assert "31 frames 64x24 at 10 fps" in capsys.readouterr().out
    rc = cli.main(argv)  # exists, no --force
    err = capsys.readouterr().err
    assert rc == 2 and f"video file {out} exists; pass --force" in err
    assert cli.main(argv + ["--force"]) == 0


@needs_gl
def test_render_environment(tmp_path):
    pytest.importorskip("musclesim.envs")
    out = tmp_path / "env.mp4"
    assert cli.main(["render", "arm1dof-stabilise", "--quick", "--muscle", "hill_simple", "--fps", "20",
                     "--width", "32", "--height", "24", "--out", str(out), "--no-progress"]) == 0
    assert read_video(out).shape == (5, 24, 32, 3)  # 0.2 s at 20 fps


@pytest.mark.parametrize("target, why", [
    ("{tmp}/x.avi", "unknown format '.avi'; use .mp4 (H.264) or .gif"),
    ("{tmp}/missing/x.mp4", "does not exist"),
    ("{tmp}", "is a folder"),
    ("/sys/musclesim-render-test.mp4", "cannot write in /sys"),
])
def test_bad_output_paths(tmp_path, capsys, target, why):
    target = target.format(tmp=tmp_path)
    rc = cli.main(["render", "exp2a", "--quick", "--out", target, "--no-progress"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and why in err[0]


@pytest.mark.skipif(hasattr(os, "geteuid") and os.geteuid() == 0, reason="root may write anywhere")
def test_read_only_folder(tmp_path):
    d = tmp_path / "ro"
    d.mkdir()
    d.chmod(0o500)
    try:
        with pytest.raises(UserError, match="cannot write in"):
            check_output(d / "v.mp4")
    finally:
        d.chmod(0o700)


def test_bad_render_options(capsys, tmp_path):
    for argv, why in [(["exp2a", "--fps", "0"], "--fps 0: must be in (0, 240]"),
                      (["exp2a", "--muscle", "all"], "--muscle 'all': use one of huxley"),
                      (["nothing"], "nothing to render called 'nothing'; scenes: exp2a, exp2b, exp3, myoelbow_compare, wrist"),
                      (["arm1dof-stabilise", "--policy", "2"], None),
                      (["exp2a", "--camera", "top"], "unknown camera 'top'; cameras of this model: side, oblique")]:
        rc = cli.main(["render", *argv, "--out", str(tmp_path / "v.mp4"), "--quick", "--no-progress"])
        err = capsys.readouterr().err
        if why is None:
            why = "--policy '2': use random, zero, a constant excitation in [0, 1] or MODULE:FUNCTION" if BACKEND else "error"
        assert rc == 2 and why in err, err
    assert not (tmp_path / "v.mp4").exists()


def test_run_video_refused_for_an_isolated_muscle(capsys, tmp_path):
    rc = cli.main(["run", "exp1a", "--quick", "--video", "--out", str(tmp_path / "r")])
    err = capsys.readouterr().err
    assert rc == 2 and "--video: exp1a has no MuJoCo model to render" in err
    assert not (tmp_path / "r").exists()
