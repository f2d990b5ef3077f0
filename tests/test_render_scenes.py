"""The rendered scenes carry what they claim: exp2a's levels come from the scenario's own search and
its "falls" clip falls; the wrist's colours span its force range; titles read on any background;
a trained policy (MODULE:FUNCTION) drives an environment video.

Quick scenes (the scenario's [quick] search) and tiny frames keep this file to about a minute.
"""

from __future__ import annotations

import numpy as np
import pytest

from musclesim.app import cli
from musclesim.experiments import exp2, registry
from musclesim.experiments import registry
from musclesim.experiments.exp2 import scene as exp_scenes
from musclesim.experiments.stability import SearchSpec, find_threshold
from musclesim.muscles import KINDS as ALL_KINDS
from musclesim.render import gl, scenes
from musclesim.render.overlay import annotate
from musclesim.render.paths import HIGH, LOW, MARKER_RGBA

KINDS = tuple(k for k in ALL_KINDS if k != "huxley_thesis")  # the control kind: 15 000 bins, too slow here

needs_gl = pytest.mark.skipif(gl.available() is None, reason="no OpenGL backend on this machine")


@pytest.fixture(scope="module")
def exp2a_quick():
    return {k: registry.render_targets().build("exp2a", kind=k, quick=True) for k in KINDS}


@pytest.mark.parametrize("kind", KINDS)
def test_exp2a_scene_holds_and_falls_for_every_kind(exp2a_quick, kind):
    sc = exp2a_quick[kind]
    hold, fall = sc.clips
    u = sc.info["min_excitation"]
    assert u is not None and 0 < u <= 1 and sc.info["region"] == "high_positive"
    # hill_srs's SRS (De Groote's spring about the kick's posture) holds the arm at 0.5 u
    # below the clip's threshold; the scene then goes on to a lower level
    ff = sc.info["fall_fraction"]
    assert (ff == 0.5 or kind == "hill_srs" and ff in exp_scenes.FALL_FRACTIONS)
    assert sc.info["fall_excitation"] == pytest.approx(ff * u)
    assert hold.duration == pytest.approx(exp_scenes.CLIP_SECONDS) and fall.duration == pytest.approx(hold.duration)
    angle = [c.qpos[:, 0] - c.qpos[0, 0] for c in (hold, fall)]
    assert np.max(np.abs(angle[0])) < 0.01                 # holds: within 10 mrad (3 mm at the ball)
    assert abs(angle[1][-1]) > 0.5                          # falls: more than 29 degrees by the clip's end


def test_exp2b_scene_falls_visibly_for_a_hill_arm():
    """At 0.5 u the 2-DoF Hill arm leans 0.08 rad in 3 s; the scene goes on to 0.25 u, which falls."""
    sc = registry.render_targets().build("exp2b", kind="hill_simple", quick=True)
    hold, fall = sc.clips
    limb = [c.qpos[:, 0] + c.qpos[:, 1] - c.qpos[0, 0] - c.qpos[0, 1] for c in (hold, fall)]
    assert np.max(np.abs(limb[0])) < 0.01
    assert np.max(np.abs(limb[1])) > exp_scenes.FALLEN and sc.info["fall_fraction"] in exp_scenes.FALL_FRACTIONS


def test_exp2a_scene_level_is_the_scenarios_threshold(exp2a_quick):
    """Same search, same oracle as ``musclesim run exp2a`` (without its probes): the levels agree."""
    cfg = registry.load("exp2a", quick=True)
    spec = exp2.search_spec(cfg)
    spec = SearchSpec(coarse=spec.coarse, tolerance=spec.tolerance, probes_above=(), probes_below=())
    res = find_threshold(lambda e: exp2.simulate_task(exp2.task_args(cfg, "hill_simple", "high_positive", e))
                         ["stable"], spec)
    assert exp2a_quick["hill_simple"].info["min_excitation"] == res["min_excitation"]
    assert res["bracket"][1] - res["bracket"][0] <= spec.tolerance


def test_wrist_force_colours_span_the_run():
    sc = scenes.build("wrist", kind="hill_simple", quick=True)
    c = sc.clips[0]
    assert c.legend == "force (N)"
    assert np.nanmin(c.values) == pytest.approx(0.0) and np.nanmax(c.values) == pytest.approx(1.0)
    lo, hi = (float(x) for x in c.legend_ends)
    assert 50 < lo < hi < 200  # N: the flexor holds ~100 N, the stretch adds to it


@pytest.mark.parametrize("background", [0, 255])
def test_titles_read_on_any_background(background):
    frame = np.full((240, 320, 3), background, dtype=np.uint8)
    annotate(frame, lines=("arm2dof/reach  huxley", "t = 0.100 s"), legend="activation")
    box = frame[4:40, 4:200].astype(int).sum(-1) / 3
    assert box.min() < 90 and box.max() > 200  # dark panel and white text, whatever is behind them
    bar = frame[200:235, 200:316]
    assert np.any((bar[..., 0].astype(int) - bar[..., 1]) > 100)  # the red end of the colour bar


def test_reach_target_colour_is_not_a_muscle_colour():
    from musclesim import envs

    env = envs.load("arm2dof", "reach", muscle="hill_simple", task_kwargs={"random": 0})
    rgb = np.asarray(env.physics.named.model.site_rgba["target"][:3])
    ramp = LOW + np.linspace(0, 1, 101)[:, None] * (HIGH - LOW)
    assert np.min(np.linalg.norm(ramp - rgb, axis=1)) > 0.4
    assert np.allclose(rgb, MARKER_RGBA[:3])


POLICY = '''
import numpy as np
calls = []
def act(time_step):
    calls.append(time_step.step_type)
    return np.array([1.0, 0.0])
'''


@needs_gl
def test_render_env_with_a_policy_module(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "mypolicy.py").write_text(POLICY)
    from musclesim import envs

    targets = registry.render_targets(envs.ALL_TASKS, envs.load)
    sc = targets.build_env("arm1dof-stabilise", kind="hill_simple", policy="mypolicy:act", quick=True)
    c = sc.clips[0]
    import mypolicy

    # one call per control step of 10 ms until 0.2 s, or until the pulled-over ball ends the episode
    assert len(mypolicy.calls) == len(c.t) - 1 >= 5 and c.t[-1] <= 0.2 + 1e-9
    assert np.allclose(np.diff(c.t), 0.01)
    assert c.values[-1, 0] > c.values[0, 0] + 0.3 and c.values[-1, 1] < c.values[0, 1]
    out = tmp_path / "p.mp4"
    assert cli.main(["render", "arm1dof-stabilise", "--muscle", "hill_simple", "--policy", "mypolicy:act",
                     "--quick", "--width", "64", "--height", "48", "--out", str(out), "--no-progress"]) == 0
    assert out.stat().st_size > 0


@pytest.mark.parametrize("policy", ["nosuchmodule_xyz:act", "mypolicy:nothere", "mypolicy"])
def test_bad_policy_is_one_line(tmp_path, monkeypatch, capsys, policy):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "mypolicy.py").write_text(POLICY)
    rc = cli.main(["render", "arm1dof-stabilise", "--policy", policy, "--quick", "--out", str(tmp_path / "x.mp4")])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "--policy" in err[0]
    assert not (tmp_path / "x.mp4").exists()


@needs_gl
def test_record_episode_helper(tmp_path):
    import imageio.v3 as iio
    from musclesim import envs
    from musclesim.render import record_episode

    env = envs.load("wrist", "hold", muscle="hill_simple", task_kwargs={"random": 0, "time_limit": 0.05})
    res = record_episode(env, tmp_path / "w.mp4", policy=lambda ts: np.array([0.3]), width=64, height=48)
    frames = iio.imread(res.path, plugin="FFMPEG")
    # fps = min(60, 1 / 2 ms): 0.05 s -> 4 frames (frame k at k/60 s) after the first
    assert res.fps == 60 and len(frames) == res.frames == 4
