"""``musclesim render`` and ``musclesim run --video``: the command-line side of :mod:`musclesim.render`.

::

    musclesim render TARGET [--muscle M] [--camera NAME] [--out FILE.mp4|.gif] [--fps N]
                            [--width W --height H] [--speed S] [--layout side|sequence]
                            [--colour activation|force] [--quality auto|fast|full]
                            [--policy random|zero|U|MODULE:FUNCTION] [--seed N] [--duration S] [--quick] [--force]
    musclesim render --model FILE.xml|MYO_SIM_NAME [--muscle M] [--out FILE] [--policy ...] [--seed N]
                            [--duration S] ...

TARGET is a scene (a :class:`musclesim.render.scenes.Targets` the caller hands over: exp2a, exp2b, exp3, wrist,
myoelbow_compare), an environment ``DOMAIN-TASK`` (``musclesim.envs``, e.g. ``arm2dof-reach``) or a recording
saved with :func:`musclesim.render.save_recording` (``.npz``; nothing is simulated). ``--model`` instead
renders an episode of the pose task of any MJCF model (``musclesim.envs.load_model``: an MJCF path, or a
``myo_sim`` name such as ``myoelbow`` when MyoSuite's models are installed), its MuJoCo muscles converted to
``--muscle``, the spatial tendons coloured by activation, seen by the camera ``muscles`` (framing them)
unless ``--camera`` names another. Every input is checked before anything is simulated; mistakes are
:class:`~musclesim.io.UserError` s (one line, exit 2).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from typing import TYPE_CHECKING

from musclesim.io import UserError
from musclesim.muscles import KINDS

if TYPE_CHECKING:
    from .scenes import Targets

__all__ = ["add_parser", "run", "add_video_option", "check_video", "video_after_run"]


def add_parser(sub) -> argparse.ArgumentParser:
    """Add the ``render`` sub-command to an argparse ``sub`` (from ``add_subparsers``)."""
    r = sub.add_parser("render", help="render a video of a scene, an environment or a saved recording (MP4/GIF)")
    r.add_argument("target", metavar="TARGET", nargs="?", default=None,
                   help="a scene (exp2a, exp2b, exp3, wrist, myoelbow_compare), an environment DOMAIN-TASK "
                        "(e.g. arm2dof-reach) or a saved recording FILE.npz; or leave it out and give --model")
    r.add_argument("--model", default=None, metavar="FILE.xml|MYO_SIM_NAME",
                   help="instead of TARGET: an episode of the pose task (musclesim.envs.load_model) on any MJCF model "
                        "or MyoSuite model name (myoelbow, myoarm, ...; needs myo-sim), its MuJoCo muscles "
                        "converted to --muscle, tendons coloured by activation; camera 'muscles' by default")
    r.add_argument("--muscle", default="huxley", metavar="|".join(KINDS), help="muscle model (default huxley)")
    r.add_argument("--camera", default=None, metavar="NAME",
                   help="camera of the model (default: the scene's; with --model: 'muscles', a view framing them)")
    r.add_argument("--out", type=Path, default=None, metavar="FILE",
                   help="output .mp4 (H.264) or .gif (default: TARGET-MUSCLE.mp4 in the current folder)")
    r.add_argument("--fps", type=float, default=30.0, metavar="N", help="video frame rate (default 30)")
    r.add_argument("--width", type=int, default=640, metavar="W", help="frame width in pixels per clip (default 640)")
    r.add_argument("--height", type=int, default=480, metavar="H", help="frame height in pixels (default 480)")
    r.add_argument("--speed", type=float, default=None, metavar="S",
                   help="playback speed (0.1 = 1/10 slow motion; default the scene's, 1 otherwise)")
    r.add_argument("--layout", choices=("side", "sequence"), default=None,
                   help="several clips side by side or one after the other (default: the scene's)")
    r.add_argument("--colour", choices=("activation", "force"), default=None,
                   help="colour muscles by activation or by force (saved recordings; default activation)")
    r.add_argument("--quality", choices=("auto", "fast", "full"), default="auto",
                   help="shadows/reflections: auto = off on software OpenGL (default), full = on")
    r.add_argument("--policy", default="random", metavar="random|zero|U|MODULE:FUNCTION",
                   help="environments and --model: random excitations (uniform in [0, 1], drawn anew each "
                        "control step from --seed), zero, a constant U in [0, 1], or a trained policy "
                        "MODULE:FUNCTION, a function of the dm_control time step returning the action "
                        "(imported from the current folder or the installed packages; default random)")
    r.add_argument("--seed", type=int, default=0, metavar="N",
                   help="environments and --model: task and policy seed (default 0)")
    r.add_argument("--duration", type=float, default=None, metavar="S",
                   help="environments: seconds (default 3); --model: seconds (default 2)")
    r.add_argument("--quick", action="store_true", help="short runs (tests)")
    r.add_argument("--force", action="store_true", help="replace an existing output file")
    r.add_argument("--no-progress", action="store_true", help="no progress bar")
    return r


def _check_numbers(a) -> None:
    for name in ("fps", "speed", "duration"):  # NaN passes every comparison below: refuse it first
        v = getattr(a, name, None)
        if v is not None and not math.isfinite(v):
            raise UserError(f"--{name} {v}: must be a finite number")
    if a.seed < 0 or a.seed > 2**32 - 1:
        raise UserError(f"--seed {a.seed}: must be between 0 and 2**32 - 1 (the environments' seed range)")
    if a.fps <= 0 or a.fps > 240:
        raise UserError(f"--fps {a.fps:g}: must be in (0, 240]")
    for name in ("width", "height"):
        v = getattr(a, name)
        if not 16 <= v <= 4096:
            raise UserError(f"--{name} {v}: must be between 16 and 4096 pixels")
    if a.speed is not None and not 1e-3 <= a.speed <= 1e3:
        raise UserError(f"--speed {a.speed:g}: must be in [0.001, 1000] (0.1 = 1/10 slow motion)")
    if a.duration is not None and a.duration <= 0:
        raise UserError(f"--duration {a.duration:g}: must be positive")
    if a.muscle not in KINDS:
        raise UserError(f"--muscle {a.muscle!r}: use one of {', '.join(KINDS)}")


def _check_camera(model, camera) -> None:
    if camera is not None:
        from .renderer import camera_id
        camera_id(model, camera)


def _scene_model(model):
    """A scene's ``MjModel``, from its shipped model name or the function that makes it."""
    if callable(model):
        return model()
    from musclesim.sim.binding import load_model
    return load_model(model)[0]


def _require_gl() -> None:
    """Fail before simulating when no OpenGL backend works (GLBackendError lists what was tried)."""
    from . import gl

    gl.check_platform()
    ctx, _ = gl.open_context(8, 8)
    ctx.free()


def run(a: argparse.Namespace, targets: "Targets | None" = None) -> int:
    """Execute ``musclesim render`` on ``targets`` (default: :mod:`musclesim.render.scenes`' own scenes, no
    environments); returns the exit status (0)."""
    from . import scenes as _scenes
    from .video import check_output, load_recording, write_clips, write_video

    _check_numbers(a)
    scenes = targets if targets is not None else _scenes.targets()
    target, model = a.target, getattr(a, "model", None)
    if (target is None) == (model is None):
        raise UserError("give one thing to render: TARGET (a scene, DOMAIN-TASK or FILE.npz) or --model "
                        "FILE.xml|MYO_SIM_NAME" + (", not both" if model is not None else ""))
    stem = (f"{Path(model).stem}-pose" if model is not None else
            Path(target).stem if target.endswith(".npz") else target)
    out = a.out if a.out is not None else Path(f"{stem}-{a.muscle}.mp4")
    check_output(out, force=a.force)
    if model is not None and a.colour == "force":
        raise UserError("--colour force applies to saved recordings; --model colours the muscles by activation")
    _require_gl()
    progress = not a.no_progress
    common = dict(fps=a.fps, width=a.width, height=a.height, quality=a.quality, force=a.force, progress=progress)
    if model is not None:
        scene = scenes.build_model(model, kind=a.muscle, policy=a.policy, seed=a.seed, duration=a.duration,
                                   quick=a.quick, camera=a.camera)
        res = write_clips(scene.clips, out, layout=scene.layout, speed=a.speed or scene.speed, camera=scene.camera,
                          **common)
    elif target.endswith(".npz"):
        rec = load_recording(target)
        from musclesim.sim.binding import load_model
        try:
            model = load_model(rec.model)[0]
        except Exception as exc:
            raise UserError(f"{target}: its model {rec.model!r}: {exc}") from None
        _check_camera(model, a.camera)
        res = write_video(rec, out, model=model, tendons=rec.tendons, camera=a.camera, speed=a.speed or 1.0,
                          colour_by=a.colour or "activation", label=Path(target).name, **common)
    else:
        if a.colour == "force":
            raise UserError("--colour force applies to saved recordings; scenes choose their own colouring")
        if target in scenes.scenes:
            if a.camera is not None:
                _check_camera(_scene_model(scenes.models[target]), a.camera)
            scene = scenes.build(target, kind=a.muscle, quick=a.quick)
        elif target in scenes.env_names():
            scene = scenes.build_env(target, kind=a.muscle, policy=a.policy, seed=a.seed, duration=a.duration,
                                     quick=a.quick)
        else:
            envs = scenes.env_names()
            raise UserError(f"nothing to render called {target!r}; scenes: {', '.join(scenes.names())}; "
                            f"environments: {', '.join(envs) if envs else '(none handed over)'}; "
                            f"or a saved recording FILE.npz")
        from .video import _model_of
        _check_camera(_model_of(scene.clips[0]), a.camera)
        res = write_clips(scene.clips, out, layout=a.layout or scene.layout, speed=a.speed or scene.speed,
                          camera=a.camera or scene.camera, **common)
    print(f"{res.path}: {res.frames} frames {res.width}x{res.height} at {res.fps:g} fps "
          f"({res.backend}, {res.total_seconds:.1f} s)")
    return 0


# ---- musclesim run --video ----------------------------------------------------------------------
def add_video_option(run_parser: argparse.ArgumentParser) -> None:
    """Add ``--video`` to the ``run`` parser."""
    run_parser.add_argument("--video", action="store_true",
                            help="also render a representative run of the scenario to DIR/video.mp4 "
                                 "(scenarios with a MuJoCo model: see 'musclesim render')")


def check_video(a: argparse.Namespace, scenario_names: list[str], targets: "Targets | None" = None) -> None:
    """Before a run: refuse ``--video`` for scenarios that have nothing to render in ``targets``
    (default: :mod:`musclesim.render.scenes`' own)."""
    if not getattr(a, "video", False):
        return
    from . import scenes as _scenes

    scenes = targets if targets is not None else _scenes.targets()
    missing = [n for n in scenario_names if n not in scenes.scenes]
    if missing:
        raise UserError(f"--video: {', '.join(missing)} has no MuJoCo model to render (an isolated muscle); "
                        f"scenarios with videos: {', '.join(scenes.names())}")
    _require_gl()


def video_after_run(a: argparse.Namespace, out: Path, scenario_names: list[str],
                    targets: "Targets | None" = None) -> list[Path]:
    """After a run: render each scenario's representative run (looked up in ``targets``, default
    :mod:`musclesim.render.scenes`' own) into the results folder."""
    if not getattr(a, "video", False):
        return []
    from . import scenes as _scenes
    from .video import write_clips

    scenes = targets if targets is not None else _scenes.targets()
    kind = a.muscle if a.muscle in KINDS else "huxley"
    paths = []
    for name in scenario_names:
        scene = scenes.build(name, kind=kind, quick=a.quick)
        target = out / ("video.mp4" if len(scenario_names) == 1 else f"video-{name}.mp4")
        res = write_clips(scene.clips, target, layout=scene.layout, speed=scene.speed, camera=scene.camera,
                          force=True, progress=not a.no_progress)
        paths.append(res.path)
    return paths
