"""Scenario myoelbow_compare (MyoSuite's myoElbow: MuJoCo's muscle vs the converted kinds): a clean
stop without myo-sim, the prescribed stretch in closed form, the physics of its stiffness measures
(a rigid-tendon Hill muscle has no memory: held = relaxed; Huxley's short-range stiffness decays),
and a reduced run through analyse / figures / notes (--quick, two kinds: a few seconds)."""

from __future__ import annotations

import sys

import numpy as np
import pytest

from musclesim.experiments import registry
from musclesim.experiments.myoelbow_compare import analysis, protocol
from musclesim.io import UserError

needs_myo = pytest.mark.skipif(__import__("importlib").util.find_spec("myo_sim") is None,
                               reason="MyoSuite's models: pip install --no-deps myo-sim==0.2.4")


def quick():
    cfg = registry.load("myoelbow_compare", quick=True)
    cfg["seed"] = 0
    return cfg


def test_without_myo_sim_it_stops_with_the_install_line(monkeypatch):
    monkeypatch.setitem(sys.modules, "myo_sim", None)  # import myo_sim raises ImportError
    with pytest.raises(UserError, match=r"needs MyoSuite's models .*pip install --no-deps myo-sim==0.2.4"):
        protocol.preflight(quick(), ["huxley"])


def test_without_myo_sim_the_cli_exits_2_with_one_line_and_writes_nothing(monkeypatch, capsys, tmp_path):
    from musclesim.app.cli import main

    monkeypatch.setitem(sys.modules, "myo_sim", None)
    rc = main(["run", "myoelbow_compare", "--quick", "--no-progress", "--out", str(tmp_path / "R")])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and err[-1].endswith("needs MyoSuite's models (the myo_sim package): pip install --no-deps "
                                        "myo-sim==0.2.4")
    assert "Traceback" not in "\n".join(err) and not (tmp_path / "R").exists()


def test_the_prescribed_stretch():
    cfg = quick()
    s = cfg["stretch"]
    t = np.array([0.0, s["settle_s"], s["settle_s"] + s["ramp_s"] / 2, s["settle_s"] + s["ramp_s"], 1.0])
    q, w = protocol.stretch_angle(cfg, t)
    a0, amp, v = s["angle_rad"], s["amplitude_rad"], s["amplitude_rad"] / s["ramp_s"]
    assert q.tolist() == pytest.approx([a0, a0, a0 - amp / 2, a0 - amp, a0 - amp], abs=1e-12)
    assert w.tolist() == [0.0, 0.0, -v, 0.0, 0.0]


@needs_myo
def test_bad_muscle_names_are_refused():
    cfg = quick()
    cfg["muscles"]["flexors"] = ["BIClong", "biceps"]
    with pytest.raises(UserError, match=r"muscles.flexors' = 'biceps': not a muscle of myoelbow; its muscles: TRIlong"):
        protocol.preflight(cfg, ["huxley"])


@needs_myo
@pytest.mark.parametrize("model,tendon", [("mujoco", None), ("hill_expanded", "rigid")])
def test_a_rigid_tendon_hill_muscle_holds_only_its_force_length_slope(model, tendon):
    """No memory: once the stretch stops, the force is the isometric force at the new length at once
    (held = relaxed stiffness), while during the stretch force-velocity adds to it (peak > held)."""
    cfg = quick()
    k = analysis.stretch_numbers(cfg, protocol.run_stretch(cfg, model, tendon or "converted"))
    for n, v in k.items():
        assert v["dL_mm"] > 0.3, n  # the flexors are stretched
        assert v["k_held_N_per_mm"] == pytest.approx(v["k_static_N_per_mm"], rel=1e-3, abs=1e-3), n
        assert v["k_peak_N_per_mm"] > 5 * max(v["k_held_N_per_mm"], 0.5), n


@needs_myo
def test_huxley_short_range_stiffness_decays():
    cfg = quick()
    k = analysis.stretch_numbers(cfg, protocol.run_stretch(cfg, "huxley", "rigid"))
    for n, v in k.items():
        assert v["k_held_N_per_mm"] > 2 * v["k_static_N_per_mm"] > 0, n


@needs_myo
def test_a_reduced_run_analyses_and_reports(tmp_path):
    from musclesim.experiments.protocol import RunOptions

    cfg = quick()
    cfg["pattern"]["duration_s"] = 0.3
    cfg["stretch"]["tendons"] = ["rigid"]
    variants = ["huxley", "hill_expanded"]
    out = protocol.run(cfg, variants, RunOptions(scenario="myoelbow_compare", work=tmp_path, progress=False))
    assert [r["id"] for r in out.runs] == [
        "pattern_mujoco", "pattern_huxley", "pattern_hill_expanded", "stretch_mujoco", "stretch_huxley_rigid",
        "stretch_hill_expanded_rigid"]
    # one excitation pattern for every model
    assert all(np.array_equal(out.series[r]["u_flexor"], out.series["pattern_mujoco"]["u_flexor"])
               for r in ("pattern_huxley", "pattern_hill_expanded"))
    res, checks = analysis.analyse(cfg, out)
    assert res["pattern"]["mujoco"]["angle_rms_diff_rad"] == 0.0
    assert {c["id"] for c in checks} == set(cfg["claims"])
    assert all(c["verdict"] in ("holds", "does_not_hold") for c in checks)
    summary = {"runs": out.runs, "results": res, "models": variants,
               "parameters": {"config": {k: v for k, v in cfg.items() if k not in ("thesis", "claims")}}}
    from musclesim.experiments.myoelbow_compare import report
    (tmp_path / "figures").mkdir()
    figs = report.figures(tmp_path, summary, out.series)
    assert [f for f in figs if (tmp_path / f).stat().st_size > 10_000] == figs and len(figs) == 2
    text = report.notes(summary)
    assert "| huxley | rigid |" in text and "| mujoco | rigid (MuJoCo) |" in text
    [srs] = [c for c in checks if c["id"] == "huxley_srs"]
    assert srs["numbers"]["reference"] == "hill_expanded" and srs["numbers"]["tendon"] == "rigid"


# ---- the video (run --video, render myoelbow_compare) ---------------------------------------------
def _red(img):
    i = img.astype(int)
    return (i[..., 0] > 120) & (i[..., 0] - i[..., 1] > 80) & (i[..., 0] - i[..., 2] > 80)


@needs_myo
@pytest.mark.skipif(__import__("musclesim.render.gl", fromlist=["gl"]).available() is None, reason="no OpenGL backend")
def test_run_video_shows_mujoco_beside_the_kind_under_the_pattern(tmp_path, capsys):
    import imageio.v3 as iio

    from musclesim.app.cli import main

    argv = ["run", "myoelbow_compare", "--quick", "--muscle", "hill_expanded", "--no-progress"]
    assert main(argv + ["--video", "--out", str(tmp_path / "V")]) == 0
    assert f"video: {tmp_path / 'V' / 'video.mp4'}" in capsys.readouterr().out
    frames = iio.imread(tmp_path / "V" / "video.mp4")
    p = quick()["pattern"]
    n = int(np.floor(p["duration_s"] * 30 + 1e-9)) + 1  # 30 fps over the quick pattern (0.6 s): 19 frames
    assert frames.shape == (n, 480, 2 * 640, 3)  # MuJoCo's muscle | hill_expanded, side by side
    # the flexor pulse (quick: 0.05-0.3 s at 0.5, baseline 0.05 outside) reddens the tendons in both halves,
    # and they turn back to grey after it; the colour bars' red ends are the same in every frame
    k_on, k_off = int(round((p["flexor_off_s"] - 0.05) * 30)), n - 1
    for half in (frames[:, :, :640], frames[:, :, 640:]):
        r = _red(half).sum(axis=(1, 2))
        assert r[k_on] - r[0] > 500 and r[k_off] - r[0] < 200, r
    # without --video: no video, and the scene is never built
    from musclesim.experiments.myoelbow_compare import scene

    def refuse(*a, **k):
        raise AssertionError("the video scene was built without --video")

    orig, scene.pattern_clip = scene.pattern_clip, refuse
    try:
        assert main(argv + ["--out", str(tmp_path / "N")]) == 0
    finally:
        scene.pattern_clip = orig
    assert not list((tmp_path / "N").glob("video*"))


@needs_myo
def test_scene_clips_are_the_pattern_runs():
    from musclesim.experiments.myoelbow_compare import scene

    cfg = quick()
    cfg["pattern"]["duration_s"] = 0.1
    sc = scene.build_scene(cfg, "hill_simple")
    left, right = sc.clips
    ref = protocol.run_pattern(cfg, "hill_simple")
    assert np.array_equal(right.qpos[:, 0], ref["angle_rad"]) and np.array_equal(right.t, ref["t_s"])
    assert np.array_equal(right.values[:, 3], ref["activation_BIClong"]) and right.tendons[3] == "BIClong_tendon"
    assert sc.layout == "side" and sc.camera == "muscles" and left.label.startswith("MuJoCo")
    with pytest.raises(UserError, match="--muscle 'nope'"):
        scene.build_scene(cfg, "nope")
