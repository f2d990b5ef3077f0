"""``musclesim render --model``: a video of the pose task on any MJCF model (musclesim.envs.load_model),
the muscles being MuJoCo's spatial tendons coloured by activation. MyoSuite's myoElbow where myo-sim
is installed (short episodes, tiny frames); the mistakes (bad model, kind, output; no myo-sim) are one
line, exit 2, and leave the output untouched."""

from __future__ import annotations

import importlib.util
import sys

import imageio.v3 as iio
import mujoco
import numpy as np
import pytest

from musclesim.app import cli
from musclesim.render import gl
from musclesim.render.paths import colour, split_tendons
from musclesim.render.renderer import Renderer

needs_gl = pytest.mark.skipif(gl.available() is None, reason="no OpenGL backend on this machine")
needs_myo = pytest.mark.skipif(importlib.util.find_spec("myo_sim") is None,
                               reason="MyoSuite's models: pip install --no-deps myo-sim==0.2.4")
W, H = 160, 120


def red(img: np.ndarray) -> np.ndarray:
    """Pixels near the red (activation 1) end of the colour map: nothing of myoElbow's bones is red."""
    i = img.astype(int)
    return (i[..., 0] > 120) & (i[..., 0] - i[..., 1] > 80) & (i[..., 0] - i[..., 2] > 80)


def render(tmp_path, *extra, out="elbow.mp4"):
    return cli.main(["render", "--model", "myoelbow", "--muscle", "hill_expanded", "--duration", "0.2", "--fps", "20",
                     "--width", str(W), "--height", str(H), "--out", str(tmp_path / out), "--no-progress", *extra])


@needs_gl
@needs_myo
def test_myoelbow_video_frames_and_colours(tmp_path, capsys):
    assert render(tmp_path, "--policy", "1", out="on.mp4") == 0
    assert "on.mp4: 5 frames 160x120 at 20 fps" in capsys.readouterr().out  # t = 0, 0.05, ..., 0.2 s
    assert render(tmp_path, "--policy", "zero", out="off.mp4") == 0
    on, off = iio.imread(tmp_path / "on.mp4"), iio.imread(tmp_path / "off.mp4")
    assert on.shape == off.shape == (5, H, W, 3)
    assert all(f.reshape(-1, 3).std(axis=0).mean() > 20 for f in on)  # a picture, not one colour
    # the episode starts at activation 0 (grey tendons; the legend bar's red end is red in every frame):
    # fully excited, the six tendons turn red within 50 ms; unexcited, they stay grey
    r_on, r_off = red(on).sum(axis=(1, 2)), red(off).sum(axis=(1, 2))
    assert abs(int(r_on[0]) - int(r_off[0])) < 10
    assert r_on[-1] - r_on[0] > 100 and abs(int(r_off[-1]) - int(r_off[0])) < 10
    assert not list(tmp_path.glob(".*partial*"))


@needs_gl
@needs_myo
def test_spatial_tendons_coloured_by_value_on_a_copy(tmp_path):
    """The renderer colours MuJoCo's spatial tendons through tendon_rgba: only tendon pixels change
    between activation 0 and 1, and they turn red; write_clips colours a copy of the caller's model."""
    from musclesim import envs
    from musclesim.render.video import Clip, write_clips

    env = envs.load_model("myoelbow", muscle="hill_expanded", task_kwargs={"random": 0})
    env.reset()
    m = env.physics.model.ptr
    tendons = env.physics.muscle_tendons
    fixed, spatial, ids = split_tendons(m, tendons)
    assert fixed == [] and spatial == list(range(6)) and len(set(ids)) == 6
    before = m.tendon_rgba.copy()
    copy = mujoco.MjModel.__copy__(m)
    with Renderer(copy, width=W, height=H, camera="muscles") as r:
        q = env.physics.data.qpos.copy()
        grey = r.frame(q, tendons=ids, tendon_values=np.zeros(6)).astype(int)
        assert np.array_equal(copy.tendon_rgba[ids], np.tile(colour(0.0), (6, 1)))
        full = r.frame(q, tendons=ids, tendon_values=np.ones(6)).astype(int)
    changed = np.abs(full - grey).sum(-1) > 30
    assert 30 < changed.sum() < 0.2 * W * H  # the tendons, not the scene
    assert red(full)[changed].mean() > 0.5 and red(grey).sum() == 0
    clip = Clip(model=m, t=np.array([0.0, 0.1]), qpos=np.tile(q, (2, 1)), values=np.ones((2, 6)), tendons=tendons)
    write_clips([clip], tmp_path / "c.gif", width=32, height=24, progress=False)
    assert np.array_equal(m.tendon_rgba, before)


# ---- mistakes: one line, exit 2, nothing written ------------------------------------------------
def _one_line_error(capsys, argv, why):
    rc = cli.main(["render", *argv, "--no-progress"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and why in err[0] and "Traceback" not in err[0], err
    return err[0]


@needs_myo
@pytest.mark.parametrize("argv, why", [
    (["--model", "no/such/model.xml"], "no/such/model.xml: no such file"),
    (["--model", "myonothing"], "myonothing: no such file, and Unknown model 'myonothing'"),
    (["--model", "myoelbow", "--muscle", "hill"], "--muscle 'hill': use one of huxley"),
    (["--model", "myoelbow", "--camera", "top"], "unknown camera 'top'"),
    (["--model", "myoelbow", "exp3"], "TARGET (a scene, DOMAIN-TASK or FILE.npz) or --model"),
    ([], "give one thing to render"),
])
def test_bad_model_input(capsys, tmp_path, argv, why):
    if "--camera" in argv and gl.available() is None:
        pytest.skip("no OpenGL backend")
    out = tmp_path / "v.mp4"
    _one_line_error(capsys, [*argv, "--out", str(out), "--duration", "0.02"], why)
    assert not out.exists() and not list(tmp_path.iterdir())


def test_without_myo_sim_prints_the_install_line(capsys, tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "myo_sim", None)  # import myo_sim -> ImportError
    out = tmp_path / "v.mp4"
    line = _one_line_error(capsys, ["--model", "myoelbow", "--out", str(out)], "myoelbow: no such file")
    assert "pip install --no-deps myo-sim==0.2.4" in line and not out.exists()


def test_existing_output_is_kept_without_force(capsys, tmp_path):
    out = tmp_path / "v.mp4"
    out.write_bytes(b"mine")
    _one_line_error(capsys, ["--model", "myoelbow", "--out", str(out)], "exists; pass --force")
    assert out.read_bytes() == b"mine" and list(tmp_path.iterdir()) == [out]
