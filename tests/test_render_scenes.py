"""The rendered scenes carry what they claim: exp2a's levels come from the scenario's own search and
its "falls" clip falls; the wrist's colours span its force range; titles read on any background.

Quick scenes (the scenario's [quick] search) and tiny frames keep this file to about a minute.
"""

from __future__ import annotations

import numpy as np
import pytest

from musclesim.experiments import exp2, registry
from musclesim.experiments import scenes as exp_scenes
from musclesim.experiments.stability import SearchSpec, find_threshold
from musclesim.muscles import KINDS
from musclesim.render import scenes
from musclesim.render.overlay import annotate
from musclesim.render.paths import HIGH, LOW, MARKER_RGBA

@pytest.fixture(scope="module")
def exp2a_quick():
    return {k: scenes.build("exp2a", kind=k, quick=True) for k in KINDS}


@pytest.mark.parametrize("kind", KINDS)
def test_exp2a_scene_holds_and_falls_for_every_kind(exp2a_quick, kind):
    sc = exp2a_quick[kind]
    hold, fall = sc.clips
    u = sc.info["min_excitation"]
    assert u is not None and 0 < u <= 1 and sc.info["region"] == "high_positive"
    assert sc.info["fall_excitation"] == pytest.approx(exp_scenes.FALL_FRACTION * u)
    assert hold.duration == pytest.approx(exp_scenes.CLIP_SECONDS) and fall.duration == pytest.approx(hold.duration)
    angle = [c.qpos[:, 0] - c.qpos[0, 0] for c in (hold, fall)]
    assert np.max(np.abs(angle[0])) < 0.01                 # holds: within 10 mrad (3 mm at the ball)
    assert abs(angle[1][-1]) > 0.5                          # falls: more than 29 degrees by the clip's end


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
